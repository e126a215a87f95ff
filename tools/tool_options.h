// Command lines of ikinqp-waypoints and ikinqp-obstacles. Parsing only: no files read, no LCM.
#pragma once

#include <array>
#include <cstdint>
#include <ikinqp/obstacle_t.hpp>
#include <optional>
#include <string>
#include <vector>

namespace ikinqp::tools {

struct WaypointOptions {
  std::string config;
  std::string lcm_url;                // empty: the scenario's
  std::optional<double> duration;     // segment duration [s]; default the scenario's
  std::int64_t count = 0;             // random waypoints per arm; 0 = until signalled
  std::optional<std::uint64_t> seed;  // default the scenario's waypoints.seed
  std::string arm;                    // only this arm; empty = every arm (pose: the only one)
  std::optional<std::array<double, 7>> pose;  // x y z [m], qw qx qy qz
  std::string file;                           // waypoints file instead of random ones
  bool append_all = false;                    // queue everything at once instead of pacing
  bool replace = false;                       // the first waypoint of each arm replaces its queue
  bool wall_clock = false;  // stamp and pace by the wall clock, not STATE's (no STATE publisher)
  bool outcomes = false;    // after the last waypoint, wait for every sent one's outcome
};

std::optional<WaypointOptions> parse_waypoint_options(int argc, const char* const* argv,
                                                      std::string& error);
const char* waypoint_usage() noexcept;

// One line of a waypoints file: "ARM x y z qw qx qy qz DURATION [replace]" ('#' comments).
struct FileWaypoint {
  std::string arm;
  std::array<double, 3> position{};     // [m]
  std::array<double, 4> orientation{};  // (w, x, y, z)
  double duration = 0.0;                // [s]
  bool replace = false;
};
// Throws std::runtime_error naming `source` and the line.
std::vector<FileWaypoint> parse_waypoint_file(const std::string& text, const std::string& source);

struct Sweep {
  std::array<double, 3> from{};  // [m]
  std::array<double, 3> to{};    // [m]
  double speed = 0.1;            // [m/s]
  double rate = 50.0;            // MOVE messages per second [Hz]
  int passes = 1;                // 2 = there and back, ...
};

// set / stream: the primitives of an obstacle set, from a file or random spheres.
struct SetSource {
  std::string file;        // primitives file (obstacle_set.h), instead of random spheres
  int random = 0;          // random spheres
  std::uint64_t seed = 1;  // of the random spheres
  double radius = 0.02;    // of each random sphere [m]
  std::array<double, 3> centre{0.0, 0.0, 0.5};        // of the box they are drawn in [m]
  std::array<double, 3> half_extents{0.2, 0.2, 0.2};  // of that box [m]
};

// stream: the set sent again at a rate, the whole cloud drifting back and forth.
struct SetStream {
  double rate = 30.0;             // frames per second of STATE time [Hz]
  std::int64_t frames = 0;        // frames to send; 0 = until SIGINT
  std::array<double, 3> drift{};  // amplitude of the back and forth along x, y, z [m]
  double period = 4.0;            // of one back and forth [s]
};

struct ObstacleOptions {
  std::string config;
  std::string lcm_url;
  ikinqp::obstacle_t message{};  // the message to send (sweep: its ADD)
  std::optional<Sweep> sweep;
  std::optional<SetSource> set;     // set, stream (message.id: the set)
  std::optional<SetStream> stream;  // stream
  bool wall_clock = false;  // stamp and pace by the wall clock, not STATE's (no STATE publisher)
};

std::optional<ObstacleOptions> parse_obstacle_options(int argc, const char* const* argv,
                                                      std::string& error);
const char* obstacle_usage() noexcept;

}  // namespace ikinqp::tools
