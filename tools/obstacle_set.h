// The primitives of an OBSTACLE SET as ikinqp-obstacles sends them: read from a file or drawn at
// random, and written into the message's flat arrays. No LCM, no clock.
#pragma once

#include <array>
#include <cstdint>
#include <ikinqp/obstacle_t.hpp>
#include <string>
#include <vector>

#include "tool_options.h"

namespace ikinqp::tools {

struct Primitive {
  std::int8_t shape = ikinqp::obstacle_t::SPHERE;
  std::array<double, 3> size{};                           // as obstacle_t.size [m]
  std::array<double, 3> position{};                       // world [m]
  std::array<double, 4> orientation{1.0, 0.0, 0.0, 0.0};  // world, (w, x, y, z)
};

// Lines "sphere R | capsule R HL | cylinder R HL | box HX HY HZ, then x y z [qw qx qy qz]";
// '#' starts a comment. Throws std::runtime_error naming `source` and the line.
std::vector<Primitive> parse_primitive_file(const std::string& text, const std::string& source);

// src.random spheres of src.radius, centres uniform in the box of src (the same for a seed).
std::vector<Primitive> random_spheres(const SetSource& src);

// The primitives into m (SET's arrays and counts), each moved by offset [m].
void fill_set(ikinqp::obstacle_t& m, const std::vector<Primitive>& primitives,
              const std::array<double, 3>& offset = {});

// A stream's drift at time t [s] since its start: the cloud's offset [m] and velocity [m/s].
struct Drift {
  std::array<double, 3> offset{};
  std::array<double, 3> velocity{};
};
Drift drift_at(const SetStream& s, double t);

}  // namespace ikinqp::tools
