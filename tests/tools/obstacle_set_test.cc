// ikinqp-obstacles set / stream: the command line, the primitives file, the random cloud, the
// message's arrays (decoded by the receivers' own Decoder) and the stream's drift.
#include "obstacle_set.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "ikinqp_protocol/decoder.h"
#include "tool_options.h"

namespace ikinqp::tools {
namespace {

std::optional<ObstacleOptions> parse(std::vector<const char*> args, std::string& error) {
  args.insert(args.begin(), {"ikinqp-obstacles", "--config", "s.yaml"});
  return parse_obstacle_options(static_cast<int>(args.size()), args.data(), error);
}

TEST(ObstacleSetOptions, SetAndStreamParse) {
  std::string error;
  auto o =
      parse({"set", "2", "--random", "5", "--seed", "9", "--velocity", "0", "0.1", "0"}, error);
  ASSERT_TRUE(o) << error;
  EXPECT_EQ(o->message.action, +ikinqp::obstacle_t::SET);
  EXPECT_EQ(o->message.id, 2);
  ASSERT_TRUE(o->set);
  EXPECT_FALSE(o->stream);
  EXPECT_EQ(o->set->random, 5);
  EXPECT_EQ(o->set->seed, 9u);
  EXPECT_DOUBLE_EQ(o->message.velocity[1], 0.1);
  o = parse({"stream",         "0",   "--random", "300", "--rate",   "30",
             "--frames",       "12",  "--drift",  "0.1", "0",        "0",
             "--period",       "2",   "--centre", "1",   "2",        "3",
             "--half-extents", "0.1", "0.2",      "0.3", "--radius", "0.01"},
            error);
  ASSERT_TRUE(o) << error;
  ASSERT_TRUE(o->stream);
  EXPECT_EQ(o->stream->frames, 12);
  EXPECT_DOUBLE_EQ(o->stream->rate, 30.0);
  EXPECT_DOUBLE_EQ(o->stream->drift[0], 0.1);
  EXPECT_DOUBLE_EQ(o->stream->period, 2.0);
  EXPECT_DOUBLE_EQ(o->set->centre[2], 3.0);
  EXPECT_DOUBLE_EQ(o->set->half_extents[1], 0.2);
  EXPECT_DOUBLE_EQ(o->set->radius, 0.01);
  o = parse({"set", "0", "--file", "cloud.txt"}, error);
  ASSERT_TRUE(o) << error;
  EXPECT_EQ(o->set->file, "cloud.txt");
}

TEST(ObstacleSetOptions, RefusesMissingOrConflictingSources) {
  std::string error;
  EXPECT_FALSE(parse({"set", "0"}, error));
  EXPECT_NE(error.find("--file and --random"), std::string::npos) << error;
  EXPECT_FALSE(parse({"set", "0", "--file", "f", "--random", "3"}, error));
  EXPECT_FALSE(parse({"stream", "0", "--random", "0"}, error));
  EXPECT_FALSE(parse({"stream", "0", "--file", "f"}, error));                 // a stream is random
  EXPECT_FALSE(parse({"set", "0", "--random", "3", "--rate", "30"}, error));  // stream only
  EXPECT_FALSE(parse({"stream", "0", "--random", "3", "--rate", "0"}, error));
  EXPECT_FALSE(parse({"set", "-1", "--random", "3"}, error));
}

TEST(PrimitiveFile, EveryShapeWithAndWithoutItsOrientation) {
  const std::vector<Primitive> p = parse_primitive_file(
      "# a cloud\n"
      "sphere 0.1  1 2 3\n"
      "\n"
      "capsule 0.05 0.2  0 0 1  0.7071 0.7071 0 0  # tilted\n"
      "cylinder 0.05 0.1  0.5 0.5 0.5\n"
      "box 0.1 0.2 0.3  -1 0 0.5\n",
      "cloud.txt");
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[0].shape, +ikinqp::obstacle_t::SPHERE);
  EXPECT_DOUBLE_EQ(p[0].size[0], 0.1);
  EXPECT_DOUBLE_EQ(p[0].position[2], 3.0);
  EXPECT_DOUBLE_EQ(p[0].orientation[0], 1.0);
  EXPECT_EQ(p[1].shape, +ikinqp::obstacle_t::CAPSULE);
  EXPECT_DOUBLE_EQ(p[1].size[1], 0.2);
  EXPECT_DOUBLE_EQ(p[1].orientation[1], 0.7071);
  EXPECT_EQ(p[2].shape, +ikinqp::obstacle_t::CYLINDER);
  EXPECT_EQ(p[3].shape, +ikinqp::obstacle_t::BOX);
  EXPECT_DOUBLE_EQ(p[3].size[2], 0.3);
  EXPECT_DOUBLE_EQ(p[3].position[0], -1.0);
}

TEST(PrimitiveFile, ErrorsNameTheLine) {
  const auto error = [](const std::string& text) {
    try {
      parse_primitive_file(text, "f.txt");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("sphere 0.1 0 0 0\ncone 1 0 0 0\n").rfind("f.txt:2: unknown shape", 0), 0u);
  EXPECT_EQ(error("box 0.1 0.1 0 0 0\n").rfind("f.txt:1: box: expected 3 sizes", 0), 0u);
  EXPECT_EQ(error("sphere 0.1 0 0 x\n").rfind("f.txt:1: expected numbers", 0), 0u);
}

TEST(RandomSpheres, TheSameForASeedAndInsideTheBox) {
  SetSource src;
  src.random = 200;
  src.seed = 3;
  src.radius = 0.01;
  src.centre = {1.0, -1.0, 0.5};
  src.half_extents = {0.1, 0.2, 0.3};
  const std::vector<Primitive> a = random_spheres(src);
  ASSERT_EQ(a.size(), 200u);
  for (const Primitive& p : a) {
    EXPECT_EQ(p.shape, +ikinqp::obstacle_t::SPHERE);
    EXPECT_DOUBLE_EQ(p.size[0], 0.01);
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_LE(std::abs(p.position[k] - src.centre[k]), src.half_extents[k]);
    }
  }
  const std::vector<Primitive> b = random_spheres(src);
  EXPECT_EQ(a.back().position, b.back().position);
  src.seed = 4;
  EXPECT_NE(random_spheres(src).back().position, a.back().position);
}

TEST(FillSet, TheReceiversDecodeWhatTheToolFills) {
  std::vector<Primitive> p = parse_primitive_file(
      "sphere 0.1 1 2 3\ncapsule 0.05 0.2 0 0 1 0.7071068 0.7071068 0 0\nbox 0.1 0.2 0.3 -1 0 "
      "0.5\n",
      "t");
  ikinqp::obstacle_t m{};
  m.action = ikinqp::obstacle_t::SET;
  m.orientation[0] = 1.0;
  fill_set(m, p, {0.5, 0.0, 0.0});
  protocol::Decoder rules({}, 1, 4);
  std::vector<Shape> shapes(4);
  protocol::ObstacleInput in;
  protocol::Rejection why;
  ASSERT_TRUE(rules.check_obstacle(m, in, why, shapes)) << why.view();
  ASSERT_EQ(in.set_size, 3);
  EXPECT_TRUE(shapes[0].pose.translation().isApprox(Eigen::Vector3d(1.5, 2, 3)));
  EXPECT_TRUE(shapes[2].pose.translation().isApprox(Eigen::Vector3d(-0.5, 0, 0.5)));
  // Refilled with fewer: the counts follow, and the bytes decode.
  p.resize(1);
  fill_set(m, p);
  ikinqp::obstacle_t decoded{};
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  ASSERT_TRUE(rules.decode_obstacle(bytes.data(), static_cast<int>(bytes.size()), in, why))
      << why.view();
  EXPECT_EQ(in.set_size, 1);
  EXPECT_TRUE(rules.set_shapes(1)[0].pose.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
}

TEST(Drift, SineOffsetAndItsDerivative) {
  SetStream s;
  s.drift = {0.1, 0.0, -0.2};
  s.period = 4.0;
  const double w = 2.0 * std::numbers::pi / 4.0;
  Drift d = drift_at(s, 0.0);
  EXPECT_DOUBLE_EQ(d.offset[0], 0.0);
  EXPECT_DOUBLE_EQ(d.velocity[0], 0.1 * w);
  EXPECT_DOUBLE_EQ(d.velocity[2], -0.2 * w);
  d = drift_at(s, 1.0);  // a quarter period: the far end, at rest
  EXPECT_NEAR(d.offset[0], 0.1, 1e-12);
  EXPECT_NEAR(d.offset[2], -0.2, 1e-12);
  EXPECT_NEAR(d.velocity[0], 0.0, 1e-12);
}

}  // namespace
}  // namespace ikinqp::tools
