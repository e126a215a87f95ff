// daemon/lcm_io.cc over udpm (ctest runs it in a private network namespace, netns-run, with the
// URL in IKINQP_TEST_LCM_URL): what LCM itself does before the daemon's handler sees a packet.
#include "lcm_io.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <ikinqp/waypoint_t.hpp>
#include <string>
#include <thread>

#include "daemon_test_util.h"
#include "ikinqp_common/scenario.h"

namespace ikinqp::daemon {
namespace {

// A burst that arrives while the receive thread is not running (as when it waits for a core):
// LCM's own thread keeps 30 messages per subscription unless told otherwise and drops the rest
// unseen, so all 200 arriving (the last popped is packet 200) shows the queue was raised.
TEST(LcmIo, BurstWhileTheReceiveThreadWaitsIsKeptWhole) {
  const char* url = std::getenv("IKINQP_TEST_LCM_URL");
  if (url == nullptr) GTEST_SKIP() << "needs IKINQP_TEST_LCM_URL (a udpm URL in a private netns)";
  const config::Scenario sc =
      config::load_scenario(std::string(IKINQP_SOURCE_DIR) + "/config/scenario1_floor.yaml");
  LcmIo io(url, sc);
  constexpr int kBurst = 200;  // within the waypoint ring (256)
  for (int i = 0; i < kBurst; ++i) {
    ikinqp::waypoint_t w{};
    w.id = i + 1;
    w.arm = sc.arms[0].name;
    w.position[0] = 0.5;
    w.position[2] = 0.6;
    w.orientation[0] = 1.0;
    w.duration = 1.0;
    w.mode = ikinqp::waypoint_t::APPEND;
    const auto bytes = testing::encode(w);
    ASSERT_TRUE(io.publish(sc.lcm.waypoint_channel, bytes.data(), static_cast<int>(bytes.size())));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // LCM's thread reads them all
  io.start();
  int popped = 0;
  WaypointInput in;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (popped < kBurst && std::chrono::steady_clock::now() < deadline) {
    if (io.pop_waypoint(in)) {
      ++popped;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  io.stop();
  EXPECT_EQ(popped, kBurst);
  EXPECT_EQ(io.popped(LcmIo::Channel::kWaypoint).seq, kBurst);
  Rejection why;
  EXPECT_FALSE(io.pop_rejection(why)) << why.view();
}

}  // namespace
}  // namespace ikinqp::daemon
