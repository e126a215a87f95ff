#include "state_clock.h"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <exception>
#include <ikinqp/state_t.hpp>
#include <stdexcept>
#include <utility>

#include "ikinqp_protocol/limits.h"
#include "ikinqp_protocol/wire_scan.h"

namespace ikinqp::tools {

namespace {

constexpr auto kSilence = std::chrono::seconds(5);  // STATE gap worth a note
constexpr int kHandleMs = 50;    // longest LCM wait between checks of the stop flag [ms]
constexpr int kMaxDrain = 1000;  // queued messages handled at once, at most

std::int64_t clock_us(clockid_t id) {
  timespec t{};
  clock_gettime(id, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000 + t.tv_nsec / 1000;
}

double seconds(std::int64_t us) {
  return 1e-6 * static_cast<double>(us);
}

}  // namespace

StateClock::StateClock(lcm::LCM& lcm, const std::string& channel, const std::atomic<bool>& stop,
                       std::string tool, bool wall_clock)
    : lcm_(lcm), channel_(channel), stop_(stop), tool_(std::move(tool)), wall_clock_(wall_clock) {
  // Raw: lcm-gen's decoders can throw on a malformed packet; on_state catches it.
  if (!wall_clock_) subscription_ = lcm_.subscribeFunction(channel_, &StateClock::on_state, this);
}

StateClock::~StateClock() {
  if (subscription_ != nullptr) lcm_.unsubscribe(subscription_);
}

bool StateClock::start(double timeout) {
  if (wall_clock_) return !stop_;
  const auto end = Wall::now() + std::chrono::duration<double>(timeout);
  while (!started_) {
    if (stop_) return false;
    if (Wall::now() > end) {
      char why[256];
      std::snprintf(why, sizeof(why),
                    "no STATE on %s within %g s: is the sim or the robot publishing? "
                    "(--wall-clock goes without it)",
                    channel_.c_str(), timeout);
      throw std::runtime_error(why);
    }
    handle(kHandleMs);
  }
  drain();
  return true;
}

bool StateClock::wait_until(std::int64_t t) {
  while (!stop_) {
    const std::int64_t left = t - now();
    if (left <= 0) {
      drain();
      return true;
    }
    if (wall_clock_) {
      const std::int64_t step = std::min<std::int64_t>(left, 1000 * kHandleMs);  // [us]
      const timespec d{static_cast<time_t>(step / 1000000),
                       static_cast<long>(step % 1000000) * 1000};
      nanosleep(&d, nullptr);
    } else {
      handle(kHandleMs);
      note_silence();
    }
  }
  return false;
}

std::int64_t StateClock::utime() const {
  return wall_clock_ ? clock_us(CLOCK_REALTIME) : utime_;
}

std::int64_t StateClock::now() const {
  return wall_clock_ ? clock_us(CLOCK_MONOTONIC) : utime_ + offset_;
}

void StateClock::on_state(const lcm::ReceiveBuffer* rbuf, const std::string&, StateClock* self) {
  // Only the time is read, but the whole packet is scanned first: lcm-gen's decoder would size
  // arrays from counts the packet does not hold.
  constexpr protocol::WireLimits kAny{protocol::kMaxArms, protocol::kMaxArmDof,
                                      protocol::kMaxContacts, protocol::kMaxNameLength};
  const int size = static_cast<int>(rbuf->data_size);
  protocol::Rejection why;
  ikinqp::state_t msg;
  bool ok = false;
  try {
    ok = protocol::scan_state(rbuf->data, size, kAny, why) && msg.decode(rbuf->data, 0, size) >= 0;
  } catch (const std::exception&) {
    ok = false;
  }
  if (ok) return self->take(msg.utime);
  if (self->ignored_++ == 0) {
    std::fprintf(stderr, "%s: ignoring an undecodable STATE packet (further ones silently)\n",
                 self->tool_.c_str());
  }
}

void StateClock::take(std::int64_t utime) {
  if (started_ && utime < utime_) {
    // The sim restarted: follow its clock, keep now() where it was.
    offset_ += utime_ - utime;
    if (restarts_++ == 0) {
      std::fprintf(stderr,
                   "%s: the STATE clock went back from %.6f s to %.6f s (restarted?): following "
                   "it (further ones silently)\n",
                   tool_.c_str(), seconds(utime_), seconds(utime));
    }
  }
  utime_ = utime;
  started_ = true;
  last_state_ = Wall::now();
  if (silent_) std::fprintf(stderr, "%s: STATE is back\n", tool_.c_str());
  silent_ = false;
}

void StateClock::handle(int timeout_ms) {
  // A stop signal interrupts the wait (EINTR): not a failure.
  if (lcm_.handleTimeout(timeout_ms) < 0 && errno != EINTR) {
    throw std::runtime_error("LCM receive failed");
  }
}

void StateClock::drain() {
  // STATE queued behind the one that ended a wait: stamp with the newest, not a stale one.
  if (wall_clock_) return;
  for (int k = 0; k < kMaxDrain && lcm_.handleTimeout(0) > 0; ++k) {
  }
}

void StateClock::note_silence() {
  if (silent_ || Wall::now() - last_state_ < kSilence) return;
  silent_ = true;
  std::fprintf(stderr, "%s: no STATE on %s for 5 s: its clock stands still, waiting\n",
               tool_.c_str(), channel_.c_str());
}

}  // namespace ikinqp::tools
