#include "log_recorder.h"

#include <cstdio>
#include <stdexcept>

namespace ikinqp::tools {

LogRecorder::LogRecorder(lcm::LCM& lcm, const std::string& path)
    : lcm_(lcm), file_(std::make_unique<lcm::LogFile>(path, "w")) {
  if (!file_->good()) throw std::runtime_error("cannot open the log file " + path + " for writing");
  subscription_ = lcm_.subscribe(".*", &LogRecorder::on_message, this);
  if (subscription_ == nullptr) throw std::runtime_error("cannot subscribe to every channel");
  subscription_->setQueueCapacity(kRecorderQueueCapacity);
}

LogRecorder::~LogRecorder() {
  lcm_.unsubscribe(subscription_);
  flush();
}

void LogRecorder::flush() noexcept {
  std::fflush(file_->getFilePtr());
}

void LogRecorder::on_message(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  lcm::LogEvent e{};
  e.timestamp = rbuf->recv_utime;
  e.channel = channel;
  e.datalen = static_cast<int32_t>(rbuf->data_size);
  e.data = rbuf->data;
  if (file_->writeEvent(&e) == 0) {
    ++events_;
  } else {
    ++failures_;
  }
}

}  // namespace ikinqp::tools
