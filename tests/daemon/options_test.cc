#include <gtest/gtest.h>

#include <vector>

#include "options.h"
#include "tool_options.h"

namespace {

template <typename Parse>
auto parse(Parse parse_fn, std::vector<const char*> args, std::string& error) {
  args.insert(args.begin(), "prog");
  return parse_fn(static_cast<int>(args.size()), args.data(), error);
}

TEST(DaemonOptions, AllOptions) {
  std::string e;
  const auto o = parse(ikinqp::daemon::parse_options,
                       {"--config", "s.yaml", "--lockstep", "--lcm-url", "memq://", "--cycles",
                        "100", "--dump-qp", "qp.txt", "--paper-mode"},
                       e);
  ASSERT_TRUE(o) << e;
  EXPECT_EQ(o->config, "s.yaml");
  EXPECT_TRUE(o->lockstep);
  EXPECT_EQ(o->lcm_url, "memq://");
  EXPECT_EQ(o->cycles, 100);
  EXPECT_EQ(o->dump_qp, "qp.txt");
  EXPECT_TRUE(o->paper_mode);
}

TEST(DaemonOptions, Errors) {
  std::string e;
  EXPECT_FALSE(parse(ikinqp::daemon::parse_options, {"--lockstep"}, e));
  EXPECT_EQ(e, "--config is required");
  EXPECT_FALSE(parse(ikinqp::daemon::parse_options, {"--config"}, e));
  EXPECT_EQ(e, "--config: missing value");
  EXPECT_FALSE(parse(ikinqp::daemon::parse_options, {"--config", "a", "--cycles", "1x"}, e));
  EXPECT_NE(e.find("--cycles"), std::string::npos);
  EXPECT_FALSE(parse(ikinqp::daemon::parse_options, {"--config", "a", "--cycles", "-3"}, e));
  EXPECT_FALSE(parse(ikinqp::daemon::parse_options, {"--config", "a", "--fast"}, e));
  EXPECT_EQ(e, "unknown argument '--fast'");
  EXPECT_FALSE(parse(ikinqp::daemon::parse_options, {"--help"}, e));
  EXPECT_TRUE(e.empty());
}

TEST(WaypointOptions, RandomAndPose) {
  std::string e;
  auto o = parse(ikinqp::tools::parse_waypoint_options,
                 {"--config", "s.yaml", "--duration", "5", "--count", "3", "--seed", "9", "--arm",
                  "left", "--append-all"},
                 e);
  ASSERT_TRUE(o) << e;
  EXPECT_EQ(*o->duration, 5.0);
  EXPECT_EQ(o->count, 3);
  EXPECT_EQ(*o->seed, 9u);
  EXPECT_EQ(o->arm, "left");
  EXPECT_TRUE(o->append_all);
  EXPECT_FALSE(o->pose);

  o = parse(ikinqp::tools::parse_waypoint_options,
            {"--config", "s.yaml", "--pose", "0.5", "0", "0.4", "0", "1", "0", "0"}, e);
  ASSERT_TRUE(o) << e;
  EXPECT_EQ((*o->pose)[0], 0.5);
  EXPECT_EQ((*o->pose)[4], 1.0);
}

TEST(WaypointOptions, Errors) {
  std::string e;
  const auto p = ikinqp::tools::parse_waypoint_options;
  EXPECT_FALSE(parse(p, {"--config", "s", "--pose", "1", "2", "3", "1", "0", "0"}, e));
  EXPECT_NE(e.find("expected 7 numbers"), std::string::npos) << e;
  EXPECT_FALSE(parse(p, {"--config", "s", "--pose", "1", "2", "3", "2", "0", "0", "0"}, e));
  EXPECT_NE(e.find("unit"), std::string::npos) << e;
  EXPECT_FALSE(parse(p, {"--config", "s", "--duration", "0"}, e));
  EXPECT_FALSE(parse(p, {"--config", "s", "--duration", "nan"}, e));
  EXPECT_FALSE(parse(p, {"--config", "s", "--count", "-1"}, e));
  EXPECT_FALSE(parse(p, {"--config", "s", "--seed", "abc"}, e));
  EXPECT_FALSE(
      parse(p, {"--config", "s", "--file", "f", "--pose", "0", "0", "0", "1", "0", "0", "0"}, e));
  EXPECT_FALSE(parse(p, {"--count", "1"}, e));
}

TEST(WaypointFile, ParsesAndLocatesErrors) {
  const auto w = ikinqp::tools::parse_waypoint_file(
      "# arm x y z qw qx qy qz T\n"
      "left 0.5 0 0.4  1 0 0 0  2.5\n"
      "\n"
      "right 0.5 0 0.4 0 1 0 0 1 replace  # trailing comment\n",
      "w.txt");
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0].arm, "left");
  EXPECT_EQ(w[0].duration, 2.5);
  EXPECT_FALSE(w[0].replace);
  EXPECT_TRUE(w[1].replace);
  EXPECT_EQ(w[1].orientation[1], 1.0);
  try {
    ikinqp::tools::parse_waypoint_file("left 0 0 0 1 0 0 0 1\nleft 0 0 0 1 0 0 0 -1\n", "w.txt");
    FAIL() << "a negative duration was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "w.txt:2: duration must be > 0");
  }
  EXPECT_THROW(ikinqp::tools::parse_waypoint_file("left 0 0 0 1 0 0\n", "w"), std::runtime_error);
  EXPECT_THROW(ikinqp::tools::parse_waypoint_file("left 0 0 x 1 0 0 0 1\n", "w"),
               std::runtime_error);
}

TEST(ObstacleOptions, Commands) {
  using O = ikinqp::obstacle_t;
  const auto p = ikinqp::tools::parse_obstacle_options;
  std::string e;
  auto o = parse(p,
                 {"--config", "s", "add", "4", "box", "0.1", "0.2", "0.3", "--at", "1", "2", "3",
                  "--velocity", "0", "0", "-0.1"},
                 e);
  ASSERT_TRUE(o) << e;
  EXPECT_EQ(o->message.action, +O::ADD);
  EXPECT_EQ(o->message.shape, +O::BOX);
  EXPECT_EQ(o->message.id, 4);
  EXPECT_EQ(o->message.size[2], 0.3);
  EXPECT_EQ(o->message.position[1], 2.0);
  EXPECT_EQ(o->message.velocity[2], -0.1);
  EXPECT_EQ(o->message.orientation[0], 1.0);

  o = parse(p, {"--config", "s", "attach", "4", "left", "EndEffector_Link"}, e);
  ASSERT_TRUE(o) << e;
  EXPECT_EQ(o->message.action, +O::ATTACH);
  EXPECT_EQ(o->message.arm, "left");
  EXPECT_EQ(o->message.link, "EndEffector_Link");

  o = parse(p, {"--config", "s", "clear"}, e);
  ASSERT_TRUE(o) << e;
  EXPECT_EQ(o->message.action, +O::CLEAR);

  o = parse(p,
            {"--config", "s", "sweep", "1", "0.1", "--from", "0.6", "-0.6", "0.5", "--to", "0.6",
             "0.6", "0.5", "--speed", "0.2", "--passes", "2"},
            e);
  ASSERT_TRUE(o) << e;
  ASSERT_TRUE(o->sweep);
  EXPECT_EQ(o->message.action, +O::ADD);
  EXPECT_EQ(o->message.size[0], 0.1);
  EXPECT_EQ(o->message.position[1], -0.6);  // starts at --from
  EXPECT_EQ(o->sweep->to[1], 0.6);
  EXPECT_EQ(o->sweep->speed, 0.2);
  EXPECT_EQ(o->sweep->passes, 2);
}

TEST(ObstacleOptions, Errors) {
  const auto p = ikinqp::tools::parse_obstacle_options;
  std::string e;
  EXPECT_FALSE(parse(p, {"--config", "s"}, e));
  EXPECT_NE(e.find("no command"), std::string::npos);
  EXPECT_FALSE(parse(p, {"--config", "s", "add", "1", "torus", "1"}, e));
  EXPECT_NE(e.find("unknown shape 'torus'"), std::string::npos);
  EXPECT_FALSE(parse(p, {"--config", "s", "add", "1", "sphere", "-0.1", "--at", "0", "0", "0"}, e));
  EXPECT_FALSE(parse(p, {"--config", "s", "add", "1", "sphere", "0.1"}, e));
  EXPECT_EQ(e, "add: --at is required");
  EXPECT_FALSE(parse(p, {"--config", "s", "move", "-2", "--at", "0", "0", "0"}, e));
  EXPECT_FALSE(parse(
      p, {"--config", "s", "move", "2", "--at", "0", "0", "0", "--quat", "2", "0", "0", "0"}, e));
  EXPECT_FALSE(parse(p, {"--config", "s", "sweep", "1", "0.1", "--from", "0", "0", "0"}, e));
  EXPECT_FALSE(parse(p, {"--config", "s", "remove", "1", "extra"}, e));
  EXPECT_FALSE(parse(p, {"--config", "s", "explode", "1"}, e));
}

}  // namespace
