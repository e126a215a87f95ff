// Why an input was refused. The wire value of each code is the status_t constant it is defined
// from (lcmtypes/status_t.lcm documents them), so a log keeps its meaning when this enum changes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <ikinqp/status_t.hpp>
#include <string_view>

namespace ikinqp::protocol {

enum class Refusal : std::int8_t {
  kNone = 0,
  kUndecodable = ikinqp::status_t::REFUSED_UNDECODABLE,
  kTooLarge = ikinqp::status_t::REFUSED_TOO_LARGE,
  kUnknownArm = ikinqp::status_t::REFUSED_UNKNOWN_ARM,
  kArmCount = ikinqp::status_t::REFUSED_ARM_COUNT,
  kWrongDof = ikinqp::status_t::REFUSED_WRONG_DOF,
  kNonFinite = ikinqp::status_t::REFUSED_NON_FINITE,
  kOutOfRange = ikinqp::status_t::REFUSED_OUT_OF_RANGE,
  kNonUnitQuaternion = ikinqp::status_t::REFUSED_NON_UNIT_QUATERNION,
  kBadSize = ikinqp::status_t::REFUSED_BAD_SIZE,
  kBadDuration = ikinqp::status_t::REFUSED_BAD_DURATION,
  kUnknownEnum = ikinqp::status_t::REFUSED_UNKNOWN_ENUM,
  kUnknownLink = ikinqp::status_t::REFUSED_UNKNOWN_LINK,
  kUnknownId = ikinqp::status_t::REFUSED_UNKNOWN_ID,
  kFull = ikinqp::status_t::REFUSED_FULL,
  kOtherSender = ikinqp::status_t::REFUSED_OTHER_SENDER,
  kJointLimit = ikinqp::status_t::REFUSED_JOINT_LIMIT,
  kVelocityLimit = ikinqp::status_t::REFUSED_VELOCITY_LIMIT,
  kAttachment = ikinqp::status_t::REFUSED_ATTACHMENT,
};

inline constexpr int kNumRefusals = ikinqp::status_t::NUM_REFUSAL_CODES;

constexpr int wire(Refusal r) noexcept {
  return static_cast<int>(r);
}
const char* refusal_name(Refusal r) noexcept;  // "undecodable", ...

// Counts by code, as STATUS carries them.
using RefusalCounts = std::array<std::int64_t, kNumRefusals>;

// kReasonSize bytes of text, NUL-terminated and truncated to fit: crosses threads by value.
inline constexpr std::size_t kReasonSize = 160;

struct Rejection {
  Refusal code = Refusal::kNone;
  std::array<char, kReasonSize> text{};
  std::string_view view() const noexcept { return text.data(); }
};

// printf-style into `out` with its code (truncating); never allocates.
void refuse(Rejection& out, Refusal code, const char* format, ...) noexcept
    __attribute__((format(printf, 3, 4)));

}  // namespace ikinqp::protocol
