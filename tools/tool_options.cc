#include "tool_options.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "ikinqp_protocol/rules.h"

namespace ikinqp::tools {

namespace {

bool to_double(std::string_view text, double& out) {
  const std::string s(text);  // strtod needs a terminated string
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(out);
}

template <typename Int>
bool to_int(std::string_view text, Int& out) {
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && ptr == text.data() + text.size();
}

// A cursor over argv that reports the first problem and stops.
class Args {
 public:
  Args(int argc, const char* const* argv, std::string& error)
      : argc_(argc), argv_(argv), error_(error) {}

  bool done() const { return i_ >= argc_ || failed_; }
  bool failed() const { return failed_; }
  std::string_view peek() const { return argv_[i_]; }
  std::string_view take() { return argv_[i_++]; }
  bool fail(const std::string& why) {
    if (!failed_) error_ = why;
    failed_ = true;
    return false;
  }
  bool word(std::string_view what, std::string& out) {
    if (done()) return fail(std::string(what) + ": missing value");
    out = take();
    return true;
  }
  template <std::size_t N>
  bool numbers(std::string_view what, std::array<double, N>& out) {
    for (std::size_t k = 0; k < N; ++k) {
      if (done()) return fail(std::string(what) + ": expected " + std::to_string(N) + " numbers");
      const std::string_view t = take();
      if (!to_double(t, out[k])) {
        return fail(std::string(what) + ": '" + std::string(t) + "' is not a finite number");
      }
    }
    return true;
  }
  bool number(std::string_view what, double& out) {
    std::array<double, 1> v{};
    if (!numbers(what, v)) return false;
    out = v[0];
    return true;
  }
  template <typename Int>
  bool integer(std::string_view what, Int& out) {
    if (done()) return fail(std::string(what) + ": missing value");
    const std::string_view t = take();
    if (!to_int(t, out))
      return fail(std::string(what) + ": '" + std::string(t) + "' is not an integer");
    return true;
  }

 private:
  int argc_;
  const char* const* argv_;
  std::string& error_;
  int i_ = 1;
  bool failed_ = false;
};

}  // namespace

const char* waypoint_usage() noexcept {
  return "usage: ikinqp-waypoints --config SCENARIO.yaml [--lcm-url URL] [--arm NAME]\n"
         "         [--duration T] [--count N] [--seed S]        random poses on the sphere\n"
         "         [--pose x y z qw qx qy qz]                    one pose (one arm)\n"
         "         [--file FILE]                                 ARM x y z qw qx qy qz T "
         "[replace]\n"
         "         [--append-all] [--replace] [--wall-clock] [--outcomes]\n"
         "  Random: one stream per arm (or --arm), N per arm (0 = until SIGINT), each sent when\n"
         "  the previous segment is due to finish; --append-all queues them all at once.\n"
         "  Orientation: the end-effector z axis along the outward sphere normal.\n"
         "  Time: the clock of STATE (sim time in lockstep): waits up to 5 s for the first STATE,\n"
         "  paces and stamps by it; --wall-clock paces and stamps by the wall clock instead.\n"
         "  Outcomes (STATUS): each waypoint's REACHED / UNREACHABLE / BLOCKED is printed as it\n"
         "  arrives; --outcomes waits after the last waypoint until every one sent has its own.\n";
}

std::optional<WaypointOptions> parse_waypoint_options(int argc, const char* const* argv,
                                                      std::string& error) {
  WaypointOptions o;
  Args args(argc, argv, error);
  while (!args.done()) {
    const std::string_view a = args.take();
    if (a == "--help" || a == "-h") {
      error.clear();
      return std::nullopt;
    } else if (a == "--config") {
      args.word(a, o.config);
    } else if (a == "--lcm-url") {
      args.word(a, o.lcm_url);
    } else if (a == "--arm") {
      args.word(a, o.arm);
    } else if (a == "--duration") {
      double t = 0.0;
      if (args.number(a, t) && !(t > 0.0)) args.fail("--duration: expected > 0");
      o.duration = t;
    } else if (a == "--count") {
      if (args.integer(a, o.count) && o.count < 0) args.fail("--count: expected >= 0");
    } else if (a == "--seed") {
      std::uint64_t s = 0;
      if (args.integer(a, s)) o.seed = s;
    } else if (a == "--pose") {
      std::array<double, 7> p{};
      if (args.numbers(a, p)) o.pose = p;
    } else if (a == "--file") {
      args.word(a, o.file);
    } else if (a == "--append-all") {
      o.append_all = true;
    } else if (a == "--replace") {
      o.replace = true;
    } else if (a == "--wall-clock") {
      o.wall_clock = true;
    } else if (a == "--outcomes") {
      o.outcomes = true;
    } else {
      args.fail("unknown argument '" + std::string(a) + "'");
    }
  }
  if (args.failed()) return std::nullopt;
  if (o.config.empty()) {
    error = "--config is required";
    return std::nullopt;
  }
  if (o.pose && !o.file.empty()) {
    error = "--pose and --file exclude each other";
    return std::nullopt;
  }
  if (o.pose) {
    const auto& p = *o.pose;
    const double norm = std::sqrt(p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]);
    if (std::abs(norm - 1.0) > ikinqp::protocol::kUnitQuaternionTolerance) {
      error = "--pose: the quaternion qw qx qy qz must be unit";
      return std::nullopt;
    }
  }
  return o;
}

std::vector<FileWaypoint> parse_waypoint_file(const std::string& text, const std::string& source) {
  std::vector<FileWaypoint> out;
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string w; fields >> w;) f.push_back(w);
    if (f.empty()) continue;
    const auto fail = [&](const std::string& why) {
      return std::runtime_error(source + ":" + std::to_string(number) + ": " + why);
    };
    if (f.size() != 9 && f.size() != 10) {
      throw fail("expected 'ARM x y z qw qx qy qz DURATION [replace]', got " +
                 std::to_string(f.size()) + " fields");
    }
    FileWaypoint w;
    w.arm = f[0];
    std::array<double, 8> v{};
    for (std::size_t k = 0; k < 8; ++k) {
      if (!to_double(f[k + 1], v[k])) throw fail("'" + f[k + 1] + "' is not a finite number");
    }
    w.position = {v[0], v[1], v[2]};
    w.orientation = {v[3], v[4], v[5], v[6]};
    w.duration = v[7];
    if (!(w.duration > 0.0)) throw fail("duration must be > 0");
    const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
    if (std::abs(norm - 1.0) > ikinqp::protocol::kUnitQuaternionTolerance)
      throw fail("the quaternion must be unit");
    if (f.size() == 10) {
      if (f[9] != "replace" && f[9] != "append")
        throw fail("'" + f[9] + "': expected replace or append");
      w.replace = f[9] == "replace";
    }
    out.push_back(w);
  }
  return out;
}

const char* obstacle_usage() noexcept {
  return "usage: ikinqp-obstacles --config SCENARIO.yaml [--lcm-url URL] [--wall-clock] COMMAND\n"
         "  add ID sphere R | capsule R HALF_LEN | cylinder R HALF_LEN | box HX HY HZ\n"
         "      --at x y z [--quat qw qx qy qz] [--velocity vx vy vz]\n"
         "  move ID --at x y z [--quat qw qx qy qz] [--velocity vx vy vz]\n"
         "  remove ID\n"
         "  attach ID ARM LINK           fix to the link at its current relative pose\n"
         "  detach ID                    release into the world, at rest\n"
         "  clear                        remove every runtime obstacle, empty every set\n"
         "  set SET (--file FILE | --random N) [--velocity vx vy vz] [CLOUD]\n"
         "      replace obstacle set SET (0 .. controller.obstacle_sets - 1) with the primitives\n"
         "      of FILE (lines: sphere R | capsule R HL | cylinder R HL | box HX HY HZ, then\n"
         "      x y z [qw qx qy qz]; '#' comments) or N random spheres; --random 0 empties it\n"
         "  stream SET --random N [--rate HZ] [--frames K] [--drift ax ay az] [--period T] "
         "[CLOUD]\n"
         "      a perception-like publisher: the N spheres sent as set SET at HZ (default 30),\n"
         "      K frames (default until SIGINT), drifting back and forth by (ax, ay, az) m every\n"
         "      T s (default 4), each frame with the cloud's velocity\n"
         "  CLOUD: [--seed S] [--radius R] [--centre x y z] [--half-extents hx hy hz]: random\n"
         "      sphere centres uniform in that box (default seed 1, R 0.02, centre 0 0 0.5,\n"
         "      half extents 0.2 0.2 0.2)\n"
         "  sweep ID R --from x y z --to x y z [--speed V] [--rate HZ] [--passes N]\n"
         "      add a sphere of radius R at FROM and move it to TO at V m/s (default 0.1),\n"
         "      N passes back and forth (default 1), MOVE at HZ (default 50) and at each turn;\n"
         "      ends at rest at the end (on SIGINT, where it is)\n"
         "  Sizes and positions in metres, world frame; the quaternion is (w, x, y, z).\n"
         "  Time: messages are stamped, and sweep runs, in the clock of STATE (sim time in\n"
         "  lockstep): waits up to 5 s for the first STATE; --wall-clock uses the wall clock\n"
         "  (for use without a STATE publisher; receivers then take each pose as it arrives).\n";
}

namespace {

// One parse of ikinqp-obstacles' command line: the command, its positional arguments, then its
// options in any order among the common ones.
class ObstacleParser {
 public:
  ObstacleParser(int argc, const char* const* argv, std::string& error);
  std::optional<ObstacleOptions> parse();

 private:
  using O = ikinqp::obstacle_t;
  bool pose_option(std::string_view a);     // add, move (and set's --velocity)
  bool set_option(std::string_view a);      // set, stream
  bool sweep_option(std::string_view a);    // sweep
  bool command_option(std::string_view a);  // false: not an option of the command
  bool start_command(std::string_view a);   // false: stop reading
  bool start_add();                         // add's shape and sizes
  bool check();                             // what the command requires, once all is read

  Args args_;
  std::string& error_;
  ObstacleOptions o_;
  O& m_ = o_.message;
  std::string command_;
  bool have_at_ = false;
  bool have_to_ = false;  // sweep
};

ObstacleParser::ObstacleParser(int argc, const char* const* argv, std::string& error)
    : args_(argc, argv, error), error_(error) {
  m_.utime = 0;
  m_.id = 0;
  m_.action = O::CLEAR;
  m_.shape = O::SPHERE;
  for (double& x : m_.position) x = 0.0;
  for (double& x : m_.velocity) x = 0.0;
  for (double& x : m_.size) x = 0.0;
  m_.orientation[0] = 1.0;
  m_.orientation[1] = m_.orientation[2] = m_.orientation[3] = 0.0;
}

std::optional<ObstacleOptions> ObstacleParser::parse() {
  while (!args_.done()) {
    const std::string_view a = args_.take();
    if (a == "--help" || a == "-h") {
      error_.clear();
      return std::nullopt;
    } else if (a == "--config") {
      args_.word(a, o_.config);
    } else if (a == "--lcm-url") {
      args_.word(a, o_.lcm_url);
    } else if (a == "--wall-clock") {
      o_.wall_clock = true;
    } else if (!command_.empty()) {
      if (!command_option(a))
        args_.fail(command_ + ": unexpected argument '" + std::string(a) + "'");
    } else if (!start_command(a)) {
      break;
    }
  }
  if (args_.failed() || !check()) return std::nullopt;
  return o_;
}

bool ObstacleParser::pose_option(std::string_view a) {
  std::array<double, 3> v3{};
  std::array<double, 4> v4{};
  if (a == "--at") {
    if (args_.numbers(a, v3)) {
      for (int k = 0; k < 3; ++k) m_.position[k] = v3[static_cast<std::size_t>(k)];
    }
    have_at_ = true;
  } else if (a == "--quat") {
    if (args_.numbers(a, v4)) {
      for (int k = 0; k < 4; ++k) m_.orientation[k] = v4[static_cast<std::size_t>(k)];
    }
  } else if (a == "--velocity") {
    if (args_.numbers(a, v3)) {
      for (int k = 0; k < 3; ++k) m_.velocity[k] = v3[static_cast<std::size_t>(k)];
    }
  } else {
    return false;
  }
  return true;
}

bool ObstacleParser::set_option(std::string_view a) {
  SetSource& src = *o_.set;
  if (a == "--velocity" && command_ == "set") return pose_option(a);
  if (a == "--file" && command_ == "set") {
    args_.word(a, src.file);
  } else if (a == "--random") {
    if (args_.integer(a, src.random) && src.random < 0) args_.fail("--random: expected >= 0");
    have_at_ = true;
  } else if (a == "--seed") {
    args_.integer(a, src.seed);
  } else if (a == "--radius") {
    if (args_.number(a, src.radius) && !(src.radius > 0.0)) args_.fail("--radius: expected > 0");
  } else if (a == "--centre") {
    args_.numbers(a, src.centre);
  } else if (a == "--half-extents") {
    args_.numbers(a, src.half_extents);
  } else if (command_ == "stream" && a == "--rate") {
    if (args_.number(a, o_.stream->rate) && !(o_.stream->rate > 0.0))
      args_.fail("--rate: expected > 0");
  } else if (command_ == "stream" && a == "--frames") {
    if (args_.integer(a, o_.stream->frames) && o_.stream->frames < 0)
      args_.fail("--frames: expected >= 0");
  } else if (command_ == "stream" && a == "--drift") {
    args_.numbers(a, o_.stream->drift);
  } else if (command_ == "stream" && a == "--period") {
    if (args_.number(a, o_.stream->period) && !(o_.stream->period > 0.0))
      args_.fail("--period: expected > 0");
  } else {
    return false;
  }
  return true;
}

bool ObstacleParser::sweep_option(std::string_view a) {
  if (a == "--from" || a == "--to") {
    args_.numbers(a, a == "--from" ? o_.sweep->from : o_.sweep->to);
    (a == "--from" ? have_at_ : have_to_) = true;
  } else if (a == "--speed") {
    if (args_.number(a, o_.sweep->speed) && !(o_.sweep->speed > 0.0))
      args_.fail("--speed: expected > 0");
  } else if (a == "--rate") {
    if (args_.number(a, o_.sweep->rate) && !(o_.sweep->rate > 0.0))
      args_.fail("--rate: expected > 0");
  } else if (a == "--passes") {
    if (args_.integer(a, o_.sweep->passes) && o_.sweep->passes < 1)
      args_.fail("--passes: expected >= 1");
  } else {
    return false;
  }
  return true;
}

bool ObstacleParser::command_option(std::string_view a) {
  if (command_ == "sweep") return sweep_option(a);
  if (command_ == "add" || command_ == "move") return pose_option(a);
  if (command_ == "set" || command_ == "stream") return set_option(a);
  return false;
}

bool ObstacleParser::start_command(std::string_view a) {
  command_ = a;
  if (command_ != "clear" && !args_.integer("obstacle id", m_.id)) return false;
  if (command_ != "clear" && m_.id < 0) args_.fail("obstacle id: expected >= 0");
  if (command_ == "add") {
    return start_add();
  } else if (command_ == "move") {
    m_.action = O::MOVE;
  } else if (command_ == "remove") {
    m_.action = O::REMOVE;
  } else if (command_ == "attach") {
    m_.action = O::ATTACH;
    args_.word("arm", m_.arm) && args_.word("link", m_.link);
  } else if (command_ == "detach") {
    m_.action = O::DETACH;
  } else if (command_ == "clear") {
    m_.action = O::CLEAR;
  } else if (command_ == "set" || command_ == "stream") {
    m_.action = O::SET;
    o_.set = SetSource{};
    if (command_ == "stream") o_.stream = SetStream{};
  } else if (command_ == "sweep") {
    m_.action = O::ADD;
    m_.shape = O::SPHERE;
    o_.sweep = Sweep{};
    if (args_.number("radius", m_.size[0]) && !(m_.size[0] > 0.0))
      args_.fail("radius: expected > 0");
  } else {
    args_.fail("unknown command '" + command_ + "'");
  }
  return true;
}

bool ObstacleParser::start_add() {
  m_.action = O::ADD;
  std::string shape;
  if (!args_.word("shape", shape)) return false;
  int sizes = 0;
  if (shape == "sphere") {
    m_.shape = O::SPHERE, sizes = 1;
  } else if (shape == "capsule") {
    m_.shape = O::CAPSULE, sizes = 2;
  } else if (shape == "cylinder") {
    m_.shape = O::CYLINDER, sizes = 2;
  } else if (shape == "box") {
    m_.shape = O::BOX, sizes = 3;
  } else {
    args_.fail("unknown shape '" + shape + "' (sphere, capsule, cylinder, box)");
    return false;
  }
  for (int k = 0; k < sizes; ++k) {
    if (args_.number("size", m_.size[k]) && m_.size[k] < 0.0) args_.fail("sizes must be >= 0");
  }
  return true;
}

bool ObstacleParser::check() {
  const auto fail = [this](std::string why) {
    error_ = std::move(why);
    return false;
  };
  if (o_.config.empty()) return fail("--config is required");
  if (command_.empty()) {
    return fail("no command (add, move, remove, attach, detach, clear, sweep, set, stream)");
  }
  if (o_.set && o_.set->file.empty() == !have_at_) {
    return fail(command_ + ": one of --file and --random is required");
  }
  if (o_.stream && o_.set->random == 0) return fail("stream: --random N with N > 0 is required");
  if ((command_ == "add" || command_ == "move" || command_ == "sweep") &&
      (!have_at_ || (command_ == "sweep" && !have_to_))) {
    return fail(command_ +
                (command_ == "sweep" ? ": --from and --to are required" : ": --at is required"));
  }
  if (o_.sweep) {
    for (int k = 0; k < 3; ++k) m_.position[k] = o_.sweep->from[static_cast<std::size_t>(k)];
  }
  const double* q = m_.orientation;
  if (std::abs(std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) - 1.0) >
      ikinqp::protocol::kUnitQuaternionTolerance) {
    return fail("--quat: expected a unit quaternion");
  }
  return true;
}

}  // namespace

std::optional<ObstacleOptions> parse_obstacle_options(int argc, const char* const* argv,
                                                      std::string& error) {
  return ObstacleParser(argc, argv, error).parse();
}

}  // namespace ikinqp::tools
