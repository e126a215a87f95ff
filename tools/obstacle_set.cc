#include "obstacle_set.h"

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

namespace ikinqp::tools {

std::vector<Primitive> parse_primitive_file(const std::string& text, const std::string& source) {
  std::vector<Primitive> out;
  std::istringstream lines(text);
  std::string line;
  for (int n = 1; std::getline(lines, line); ++n) {
    const auto fail = [&](const std::string& why) {
      return std::runtime_error(source + ":" + std::to_string(n) + ": " + why);
    };
    line = line.substr(0, line.find('#'));
    std::istringstream words(line);
    std::string shape;
    if (!(words >> shape)) continue;
    Primitive p;
    int sizes = 0;
    if (shape == "sphere") {
      p.shape = ikinqp::obstacle_t::SPHERE, sizes = 1;
    } else if (shape == "capsule") {
      p.shape = ikinqp::obstacle_t::CAPSULE, sizes = 2;
    } else if (shape == "cylinder") {
      p.shape = ikinqp::obstacle_t::CYLINDER, sizes = 2;
    } else if (shape == "box") {
      p.shape = ikinqp::obstacle_t::BOX, sizes = 3;
    } else {
      throw fail("unknown shape '" + shape + "' (sphere, capsule, cylinder, box)");
    }
    std::vector<double> v;
    for (double x = 0.0; words >> x;) v.push_back(x);
    if (!words.eof()) throw fail("expected numbers");
    const std::size_t need = static_cast<std::size_t>(sizes) + 3;
    if (v.size() != need && v.size() != need + 4) {
      throw fail(shape + ": expected " + std::to_string(sizes) +
                 " sizes, x y z and an optional quaternion");
    }
    for (std::size_t k = 0; k < static_cast<std::size_t>(sizes); ++k) p.size[k] = v[k];
    for (std::size_t k = 0; k < 3; ++k) p.position[k] = v[static_cast<std::size_t>(sizes) + k];
    if (v.size() == need + 4) {
      for (std::size_t k = 0; k < 4; ++k) p.orientation[k] = v[need + k];
    }
    out.push_back(p);
  }
  return out;
}

std::vector<Primitive> random_spheres(const SetSource& src) {
  std::mt19937_64 rng(src.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Primitive> out(static_cast<std::size_t>(src.random));
  for (Primitive& p : out) {
    p.size = {src.radius, 0.0, 0.0};
    for (std::size_t k = 0; k < 3; ++k) {
      p.position[k] = src.centre[k] + src.half_extents[k] * unit(rng);
    }
  }
  return out;
}

void fill_set(ikinqp::obstacle_t& m, const std::vector<Primitive>& primitives,
              const std::array<double, 3>& offset) {
  const std::size_t n = primitives.size();
  m.num_primitives = static_cast<std::int32_t>(n);
  m.num_position_values = static_cast<std::int32_t>(3 * n);
  m.num_orientation_values = static_cast<std::int32_t>(4 * n);
  m.num_size_values = static_cast<std::int32_t>(3 * n);
  m.shapes.resize(n);
  m.positions.resize(3 * n);
  m.orientations.resize(4 * n);
  m.sizes.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Primitive& p = primitives[i];
    m.shapes[i] = p.shape;
    for (std::size_t k = 0; k < 3; ++k) {
      m.positions[3 * i + k] = p.position[k] + offset[k];
      m.sizes[3 * i + k] = p.size[k];
    }
    for (std::size_t k = 0; k < 4; ++k) m.orientations[4 * i + k] = p.orientation[k];
  }
}

Drift drift_at(const SetStream& s, double t) {
  const double w = 2.0 * std::numbers::pi / s.period;  // [rad/s]
  Drift d;
  for (std::size_t k = 0; k < 3; ++k) {
    d.offset[k] = s.drift[k] * std::sin(w * t);
    d.velocity[k] = s.drift[k] * w * std::cos(w * t);
  }
  return d;
}

}  // namespace ikinqp::tools
