#include "ikinqp_protocol/refusal.h"

#include <cstdarg>
#include <cstdio>

namespace ikinqp::protocol {

const char* refusal_name(Refusal r) noexcept {
  switch (r) {
    case Refusal::kNone:
      return "none";
    case Refusal::kUndecodable:
      return "undecodable";
    case Refusal::kTooLarge:
      return "too large";
    case Refusal::kUnknownArm:
      return "unknown arm";
    case Refusal::kArmCount:
      return "arm missing or twice";
    case Refusal::kWrongDof:
      return "wrong joint count";
    case Refusal::kNonFinite:
      return "non-finite";
    case Refusal::kOutOfRange:
      return "out of range";
    case Refusal::kNonUnitQuaternion:
      return "non-unit quaternion";
    case Refusal::kBadSize:
      return "bad size";
    case Refusal::kBadDuration:
      return "bad duration";
    case Refusal::kUnknownEnum:
      return "unknown mode, action or shape";
    case Refusal::kUnknownLink:
      return "unknown link";
    case Refusal::kUnknownId:
      return "unknown obstacle id";
    case Refusal::kFull:
      return "full";
    case Refusal::kOtherSender:
      return "other STATE sender";
    case Refusal::kJointLimit:
      return "beyond joint limits";
    case Refusal::kVelocityLimit:
      return "beyond velocity limits";
    case Refusal::kAttachment:
      return "attached / not attached";
  }
  return "?";
}

void refuse(Rejection& out, Refusal code, const char* format, ...) noexcept {
  out.code = code;
  va_list args;
  va_start(args, format);
  // va_start above initialises args (clang-analyzer's valist check misses it through the macro).
  // NOLINTNEXTLINE(clang-analyzer-valist.Uninitialized)
  std::vsnprintf(out.text.data(), out.text.size(), format, args);
  va_end(args);
}

}  // namespace ikinqp::protocol
