// LogRecorder: what it writes is what was published, in order, and a burst that arrives before
// its thread handles anything is kept whole. ctest runs it twice: on memq:// (LCM in process), and
// over udpm in a private network namespace (netns-run, the URL in IKINQP_TEST_LCM_URL), where
// LCM's receive thread keeps 30 messages per subscription unless told otherwise.
#include "log_recorder.h"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

namespace ikinqp::tools {
namespace {

struct Published {
  std::string channel;
  std::vector<std::uint8_t> data;
};

std::vector<Published> read_log(const std::string& path) {
  lcm::LogFile log(path, "r");
  std::vector<Published> out;
  EXPECT_TRUE(log.good()) << path;
  if (!log.good()) return out;
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent()) {
    const auto* bytes = static_cast<const std::uint8_t*>(e->data);
    out.push_back({e->channel, std::vector<std::uint8_t>(bytes, bytes + e->datalen)});
  }
  return out;
}

std::string test_url() {
  const char* url = std::getenv("IKINQP_TEST_LCM_URL");
  return url == nullptr ? "memq://" : url;
}

// Per process: ctest runs the memq and the udpm run of this test at once.
std::string temp_log(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(LogRecorder, ABurstQueuedBeforeItsThreadRunsIsWrittenWholeAndInOrder) {
  const std::string path = temp_log("ikinqp_log_recorder_burst.lcmlog");
  lcm::LCM lcm(test_url());
  ASSERT_TRUE(lcm.good()) << test_url();
  std::vector<Published> sent;
  {
    LogRecorder recorder(lcm, path);
    constexpr int kBurst = 1000;  // 33 times LCM's default queue
    for (int i = 0; i < kBurst; ++i) {
      Published p{i % 3 == 0 ? "IKINQP_STATUS" : "IKINQP_COMMAND",
                  std::vector<std::uint8_t>(static_cast<std::size_t>(1 + i % 200))};
      for (std::size_t k = 0; k < p.data.size(); ++k)
        p.data[k] = static_cast<std::uint8_t>(i + static_cast<int>(k));
      ASSERT_EQ(lcm.publish(p.channel, p.data.data(), static_cast<unsigned>(p.data.size())), 0);
      sent.push_back(std::move(p));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // LCM's thread reads them all
    while (lcm.handleTimeout(100) > 0) {
    }
    EXPECT_EQ(recorder.events(), kBurst);
    EXPECT_EQ(recorder.write_failures(), 0);
  }
  const std::vector<Published> logged = read_log(path);
  ASSERT_EQ(logged.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(logged[i].channel, sent[i].channel) << "event " << i;
    EXPECT_EQ(logged[i].data, sent[i].data) << "event " << i;
  }
  std::filesystem::remove(path);
}

TEST(LogRecorder, AFileThatCannotBeOpenedIsNamed) {
  lcm::LCM lcm("memq://");
  const std::string path = "/nonexistent-ikinqp-dir/run.lcmlog";
  try {
    LogRecorder recorder(lcm, path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ikinqp::tools
