#include "ikinqp_protocol/wire_scan.h"

#include <ikinqp/command_t.hpp>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/waypoint_t.hpp>

namespace ikinqp::protocol {
namespace {

constexpr long long kWord = 8;  // bytes of an int64 or a double on the wire

// Cursor over a packet; the first failure sticks and says what and where.
class Cursor {
 public:
  Cursor(const void* data, int size, const char* what, Rejection& why) noexcept
      : p_(static_cast<const std::uint8_t*>(data)),
        size_(data == nullptr ? 0 : size),
        what_(what),
        why_(why) {}

  bool ok() const noexcept { return ok_; }

  void hash(std::int64_t expected) noexcept {
    std::uint64_t h = 0;
    if (!take(8)) return;
    for (int i = 0; i < 8; ++i) h = (h << 8) | p_[pos_ - 8 + i];
    if (static_cast<std::int64_t>(h) != expected) {
      fail(Refusal::kUndecodable, "wrong fingerprint (another type or version)");
    }
  }
  void skip(long long bytes) noexcept {
    if (ok_ && !take(bytes)) truncated();
  }
  // An int32 count in [lo, hi]; 0 on failure.
  int count(int lo, int hi, const char* field) noexcept {
    const std::int32_t v = int32();
    if (!ok_) return 0;
    if (v < lo || v > hi) {
      refuse(why_, Refusal::kTooLarge, "%s: %s = %d, expected %d..%d", what_, field, v, lo, hi);
      ok_ = false;
      return 0;
    }
    return v;
  }
  // An int32 count that must equal `expected` (a second count of the same array of primitives).
  void count_exact(int expected, const char* field) noexcept {
    const std::int32_t v = int32();
    if (ok_ && v != expected) {
      refuse(why_, Refusal::kUndecodable, "%s: %s = %d, expected %d (per num_primitives)", what_,
             field, v, expected);
      ok_ = false;
    }
  }
  // LCM string: int32 length (NUL included, so at least 1), the bytes, a NUL last. A length below
  // 1 is no LCM string at all (malformed), one above max_name + 1 a name too large.
  void string(int max_name, const char* field) noexcept {
    const std::int32_t n = int32();
    if (!ok_) return;
    if (n < 1) {
      refuse(why_, Refusal::kUndecodable, "%s: %s length %d (a string holds at least its NUL)",
             what_, field, n);
      ok_ = false;
      return;
    }
    if (n > max_name + 1) {
      refuse(why_, Refusal::kTooLarge, "%s: %s length %d, at most %d", what_, field, n,
             max_name + 1);
      ok_ = false;
      return;
    }
    if (!take(n)) return truncated();
    if (p_[pos_ - 1] != 0) fail(Refusal::kUndecodable, "string without its NUL");
  }

 private:
  // A big-endian int32; 0 (and the failure) when the packet ends first.
  std::int32_t int32() noexcept {
    if (!ok_ || !take(4)) return truncated(), 0;
    return static_cast<std::int32_t>(
        (std::uint32_t{p_[pos_ - 4]} << 24) | (std::uint32_t{p_[pos_ - 3]} << 16) |
        (std::uint32_t{p_[pos_ - 2]} << 8) | std::uint32_t{p_[pos_ - 1]});
  }
  bool take(long long bytes) noexcept {
    if (bytes < 0 || bytes > size_ - pos_) return false;
    pos_ += bytes;
    return true;
  }
  void truncated() noexcept {
    if (ok_) fail(Refusal::kUndecodable, "truncated");
  }
  void fail(Refusal code, const char* text) noexcept {
    refuse(why_, code, "%s: %s (%lld bytes)", what_, text, size_);
    ok_ = false;
  }

  const std::uint8_t* p_;
  long long size_;
  long long pos_ = 0;
  const char* what_;
  Rejection& why_;
  bool ok_ = true;
};

}  // namespace

bool scan_state(const void* data, int size, const WireLimits& l, Rejection& why) noexcept {
  Cursor c(data, size, "STATE", why);
  c.hash(ikinqp::state_t::getHash());
  c.skip(4 * kWord);  // utime, sender, step, command_cycle
  // Fewer arms than the scenario's is a well-formed packet missing one: the check says so.
  const int arms = c.count(0, l.arms, "num_arms");
  for (int a = 0; a < arms && c.ok(); ++a) {
    c.string(l.max_name, "arm name");
    const int dof = c.count(0, l.max_dof, "dof");
    c.skip(3LL * 8 * dof);  // q, qd, tau
  }
  const int contacts = c.count(0, l.max_contacts, "num_contacts");
  for (int k = 0; k < contacts && c.ok(); ++k) {
    c.string(l.max_name, "geom_a");
    c.string(l.max_name, "geom_b");
    c.skip(4 * kWord);  // distance, position
  }
  c.skip(kWord + 1);  // contact_steps, holding
  const int codes = c.count(0, kNumRefusals, "num_refusal_codes");
  c.skip(8LL * codes);  // refusals
  return c.ok();
}

bool scan_command(const void* data, int size, const WireLimits& l, Rejection& why) noexcept {
  Cursor c(data, size, "COMMAND", why);
  c.hash(ikinqp::command_t::getHash());
  c.skip(3 * kWord);  // utime, cycle, state_step
  const int arms = c.count(0, l.arms, "num_arms");
  for (int a = 0; a < arms && c.ok(); ++a) {
    c.string(l.max_name, "arm name");
    const int dof = c.count(0, l.max_dof, "dof");
    c.skip(3LL * 8 * dof);  // q_ref, qd_ref, qdd_ref
  }
  return c.ok();
}

bool scan_waypoint(const void* data, int size, const WireLimits& l, Rejection& why) noexcept {
  Cursor c(data, size, "WAYPOINT", why);
  c.hash(ikinqp::waypoint_t::getHash());
  c.skip(2 * kWord);  // utime, id
  c.string(l.max_name, "arm");
  c.skip(8 * kWord + 1);  // position, orientation, duration, mode
  return c.ok();
}

bool scan_obstacle(const void* data, int size, const WireLimits& l, Rejection& why) noexcept {
  Cursor c(data, size, "OBSTACLE", why);
  c.hash(ikinqp::obstacle_t::getHash());
  c.skip(kWord + 4 + 1 + 1 + 13 * kWord);  // utime, id, action, shape, position .. size
  c.string(l.max_name, "arm");
  c.string(l.max_name, "link");
  const int n = c.count(0, l.max_set_size, "num_primitives");
  c.skip(n);  // shapes
  c.count_exact(3 * n, "num_position_values");
  c.skip(3 * kWord * n);
  c.count_exact(4 * n, "num_orientation_values");
  c.skip(4 * kWord * n);
  c.count_exact(3 * n, "num_size_values");
  c.skip(3 * kWord * n);
  return c.ok();
}

}  // namespace ikinqp::protocol
