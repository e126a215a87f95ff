// Which STATE publisher the daemon follows. The first sender is adopted; a step counter going back
// is a restart of its stream. Another sender is refused while the followed one is alive (heard
// within `alive`) and then never adopted: it is a second publisher, not a restart. A sender first
// heard while the followed one is silent is a candidate, adopted once the followed one has been
// silent for `handover` (a restarted sim or robot comes back with a new id).
#pragma once

#include <array>
#include <cstdint>

namespace ikinqp::daemon {

class StateStream {
 public:
  enum class Verdict : std::uint8_t {
    kFollow,   // the followed stream goes on
    kRestart,  // a new stream (the first, a restart, or an adopted sender): resync to it
    kRefuse,   // another sender
  };

  // alive, handover [s]; handover >= alive.
  StateStream(double alive, double handover) noexcept
      : alive_ns_(static_cast<std::int64_t>(alive * 1e9)),
        handover_ns_(static_cast<std::int64_t>(handover * 1e9)) {}

  // A STATE from `sender` with `step`, received at now_ns (CLOCK_MONOTONIC [ns]).
  Verdict accept(std::int64_t sender, std::int64_t step, std::int64_t now_ns) noexcept;

  bool started() const noexcept { return started_; }
  std::int64_t sender() const noexcept { return sender_; }  // 0 before the first STATE

 private:
  static constexpr int kRemembered = 16;  // second publishers remembered (oldest forgotten)
  bool refused_before(std::int64_t sender) const noexcept;
  void remember(std::int64_t sender) noexcept;

  std::int64_t alive_ns_;
  std::int64_t handover_ns_;
  bool started_ = false;
  std::int64_t sender_ = 0;
  std::int64_t step_ = 0;
  std::int64_t heard_ns_ = 0;  // last STATE of the followed sender
  std::array<std::int64_t, kRemembered> others_{};
  int next_other_ = 0;
};

}  // namespace ikinqp::daemon
