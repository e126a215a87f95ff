#include "state_stream.h"

namespace ikinqp::daemon {

bool StateStream::refused_before(std::int64_t sender) const noexcept {
  for (std::int64_t s : others_) {
    if (s == sender && s != 0) return true;
  }
  return false;
}

void StateStream::remember(std::int64_t sender) noexcept {
  if (refused_before(sender)) return;
  others_[static_cast<std::size_t>(next_other_)] = sender;
  next_other_ = (next_other_ + 1) % kRemembered;
}

StateStream::Verdict StateStream::accept(std::int64_t sender, std::int64_t step,
                                         std::int64_t now_ns) noexcept {
  const std::int64_t silent = now_ns - heard_ns_;
  if (started_ && sender != sender_) {
    if (silent <= alive_ns_) remember(sender);
    if (refused_before(sender) || silent <= handover_ns_) return Verdict::kRefuse;
  }
  const bool restart = !started_ || sender != sender_ || step < step_;
  started_ = true;
  sender_ = sender;
  step_ = step;
  heard_ns_ = now_ns;
  return restart ? Verdict::kRestart : Verdict::kFollow;
}

}  // namespace ikinqp::daemon
