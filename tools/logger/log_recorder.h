// Records every message of an LCM instance into an LCM log file, in the order received, stamped
// with LCM's receive time (the format of lcm-logger, read by ikinqp-report and ikinqp-replay).
// Unlike lcm-logger 1.3.1 it raises its subscription's queue from LCM's 30 messages, which
// otherwise drop without a trace when the writing thread is kept from a core for ~10 ms.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <memory>
#include <string>

namespace ikinqp::tools {

// Messages LCM holds for the recorder until its thread takes them: 1.2 s of a two-arm lockstep
// run at full speed (8,500 messages/s). Bounded so that a flood cannot take the memory.
inline constexpr int kRecorderQueueCapacity = 10000;

class LogRecorder {
 public:
  // Opens `path` for writing (replacing it) and subscribes to every channel of `lcm`. Throws
  // std::runtime_error naming the file when it cannot be opened.
  LogRecorder(lcm::LCM& lcm, const std::string& path);
  ~LogRecorder();
  LogRecorder(const LogRecorder&) = delete;
  LogRecorder& operator=(const LogRecorder&) = delete;

  // Pushes what is written to the file (a reader of the live file, a crash after it).
  void flush() noexcept;

  std::int64_t events() const noexcept { return events_; }            // written
  std::int64_t write_failures() const noexcept { return failures_; }  // not written

 private:
  void on_message(const lcm::ReceiveBuffer* rbuf, const std::string& channel);

  lcm::LCM& lcm_;
  std::unique_ptr<lcm::LogFile> file_;
  lcm::Subscription* subscription_ = nullptr;
  std::int64_t events_ = 0, failures_ = 0;
};

}  // namespace ikinqp::tools
