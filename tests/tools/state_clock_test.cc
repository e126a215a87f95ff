// StateClock over LCM's in-process provider (memq://): no network, no timing.
#include "state_clock.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <ikinqp/state_t.hpp>
#include <stdexcept>
#include <vector>

namespace {

constexpr const char* kChannel = "IKINQP_STATE";

class StateClockTest : public ::testing::Test {
 protected:
  void publish(std::int64_t utime) {
    ikinqp::state_t s{};
    s.utime = utime;
    s.step = step_++;
    s.command_cycle = -1;
    s.num_arms = 0;
    s.num_contacts = 0;
    s.contact_steps = 0;
    s.holding = false;
    ASSERT_EQ(lcm_.publish(kChannel, &s), 0);
  }
  std::vector<std::uint8_t> encoded(std::int64_t utime, std::int32_t num_arms = 0) {
    ikinqp::state_t s{};
    s.utime = utime;
    s.num_arms = num_arms;  // encoded as is: a negative count makes decode throw
    s.num_contacts = 0;
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(s.getEncodedSize()));
    s.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    return bytes;
  }
  void publish_raw(const std::vector<std::uint8_t>& bytes) {
    ASSERT_EQ(lcm_.publish(kChannel, bytes.data(), static_cast<unsigned>(bytes.size())), 0);
  }

  lcm::LCM lcm_{"memq://"};
  std::atomic<bool> stop_{false};
  ikinqp::tools::StateClock clock_{lcm_, kChannel, stop_, "state_clock_test", false};
  std::int64_t step_ = 0;
};

TEST_F(StateClockTest, NoStateWithinTheTimeoutThrows) {
  ASSERT_TRUE(lcm_.good());
  EXPECT_THROW(clock_.start(0.1), std::runtime_error);
}

TEST_F(StateClockTest, WaitsForItsClockAndKeepsTheNewestQueuedState) {
  publish(1000);
  ASSERT_TRUE(clock_.start(5.0));
  EXPECT_EQ(clock_.utime(), 1000);
  publish(2000);
  publish(3000);
  ASSERT_TRUE(clock_.wait_until(1500));
  EXPECT_EQ(clock_.utime(), 3000);  // 2000 ended the wait; 3000 was queued behind it
  EXPECT_EQ(clock_.now(), 3000);
  EXPECT_EQ(clock_.restarts(), 0);
}

TEST_F(StateClockTest, StopEndsAWait) {
  publish(1000);
  ASSERT_TRUE(clock_.start(5.0));
  stop_ = true;
  EXPECT_FALSE(clock_.wait_until(2000));
}

TEST_F(StateClockTest, FollowsAClockThatGoesBackWithoutSettingNowBack) {
  publish(5000);
  publish(1000);  // the sim restarted
  publish(1500);
  ASSERT_TRUE(clock_.start(5.0));
  ASSERT_TRUE(clock_.wait_until(5500));
  EXPECT_EQ(clock_.utime(), 1500);  // stamps follow the new clock
  EXPECT_EQ(clock_.now(), 5500);    // schedules go on from where they were
  EXPECT_EQ(clock_.restarts(), 1);
}

TEST_F(StateClockTest, IgnoresMalformedPackets) {
  publish(1000);
  ASSERT_TRUE(clock_.start(5.0));
  std::vector<std::uint8_t> truncated = encoded(9000);
  truncated.resize(truncated.size() / 2);
  const std::vector<std::uint8_t> negative_count = encoded(9000, -1);
  std::vector<std::uint8_t> wrong_fingerprint = encoded(9000);
  wrong_fingerprint[0] ^= 0xff;
  publish_raw(truncated);
  publish_raw(negative_count);
  publish_raw(wrong_fingerprint);
  publish(2000);
  ASSERT_TRUE(clock_.wait_until(2000));
  EXPECT_EQ(clock_.utime(), 2000);
  EXPECT_EQ(clock_.ignored(), 3);
}

TEST(StateClockWall, NeedsNoStateAndSleeps) {
  lcm::LCM lcm("memq://");
  std::atomic<bool> stop{false};
  ikinqp::tools::StateClock clock(lcm, kChannel, stop, "state_clock_test", true);
  ASSERT_TRUE(clock.start(0.1));
  EXPECT_GT(clock.utime(), 1'500'000'000'000'000);  // CLOCK_REALTIME [us], after 2017
  const std::int64_t t = clock.now() + 2000;
  ASSERT_TRUE(clock.wait_until(t));
  EXPECT_GE(clock.now(), t);
}

}  // namespace
