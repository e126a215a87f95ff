// --wall-clock on both tools' command lines: the STATE clock is the default.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tool_options.h"

namespace {

template <typename Parse>
auto parse(Parse parse_fn, std::vector<const char*> args, std::string& error) {
  args.insert(args.begin(), "prog");
  return parse_fn(static_cast<int>(args.size()), args.data(), error);
}

TEST(ClockOptions, WaypointsDefaultToTheStateClock) {
  std::string e;
  const auto state = parse(ikinqp::tools::parse_waypoint_options, {"--config", "s.yaml"}, e);
  ASSERT_TRUE(state) << e;
  EXPECT_FALSE(state->wall_clock);
  const auto wall =
      parse(ikinqp::tools::parse_waypoint_options, {"--config", "s.yaml", "--wall-clock"}, e);
  ASSERT_TRUE(wall) << e;
  EXPECT_TRUE(wall->wall_clock);
}

TEST(ClockOptions, ObstaclesTakeWallClockBeforeOrAfterTheCommand) {
  std::string e;
  const auto state = parse(ikinqp::tools::parse_obstacle_options, {"--config", "s", "clear"}, e);
  ASSERT_TRUE(state) << e;
  EXPECT_FALSE(state->wall_clock);
  const auto before = parse(ikinqp::tools::parse_obstacle_options,
                            {"--config", "s", "--wall-clock", "remove", "3"}, e);
  ASSERT_TRUE(before) << e;
  EXPECT_TRUE(before->wall_clock);
  const auto after = parse(ikinqp::tools::parse_obstacle_options,
                           {"--config", "s", "sweep", "1", "0.05", "--from", "0", "0", "1", "--to",
                            "1", "0", "1", "--wall-clock"},
                           e);
  ASSERT_TRUE(after) << e;
  EXPECT_TRUE(after->wall_clock);
  ASSERT_TRUE(after->sweep);
}

}  // namespace
