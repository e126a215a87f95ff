// Process-level refusals. Broken variants of config/scenario3_two_arms.yaml and of its collision
// file (every key of the format: wrong type, out of range, NaN, too large, missing) go to both
// ikinqp-daemon and ikinqp-sim. Each must exit with status 2 within 1 s, before opening LCM, with
// exactly one line on stderr (nothing on stdout) naming the broken file and the key path.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "ikinqp_common/scenario_limits.h"
#include "ikinqp_protocol/limits.h"

namespace ikinqp::config {
namespace {

namespace fs = std::filesystem;

const std::string kConfigDir = std::string(IKINQP_SOURCE_DIR) + "/config";
// tests/CMakeLists.txt gives this test its build tree: the executables are where it builds them.
const std::vector<std::string> kExecutables = {
    std::string(IKINQP_BINARY_DIR) + "/daemon/ikinqp-daemon",
    std::string(IKINQP_BINARY_DIR) + "/sim/ikinqp-sim"};
constexpr double kTimeLimit = 1.0;  // [s] the bound for a set-up refusal
// [s] a process that got past set-up waits for LCM messages (lockstep): stop it then, a failure.
constexpr double kKillAfter = 5.0;

// ---------------------------------------------------------------------------------------------
// Running a process

struct Outcome {
  int status = -1;  // waitpid status
  bool killed = false;
  double seconds = 0.0;
  std::string out, err;
};

// Reads whatever is ready on fds[0..1] into texts; false once both are closed.
bool drain(pollfd (&fds)[2], std::string* texts[2], int timeout_ms) {
  if (fds[0].fd < 0 && fds[1].fd < 0) return false;
  if (poll(fds, 2, timeout_ms) <= 0) return true;
  for (int k = 0; k < 2; ++k) {
    if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
    char buf[4096];
    const ssize_t n = read(fds[k].fd, buf, sizeof buf);
    if (n > 0) {
      texts[k]->append(buf, static_cast<std::size_t>(n));
    } else {
      close(fds[k].fd);
      fds[k].fd = -1;
    }
  }
  return true;
}

Outcome run_process(const std::vector<std::string>& args, double kill_after) {
  int out[2], err[2];
  if (pipe(out) != 0 || pipe(err) != 0) ADD_FAILURE() << "pipe failed";
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    dup2(err[1], STDERR_FILENO);
    for (int fd : {out[0], out[1], err[0], err[1]}) close(fd);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(out[1]);
  close(err[1]);
  Outcome r;
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  std::string* texts[2] = {&r.out, &r.err};
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  while (true) {
    if (waitpid(pid, &r.status, WNOHANG) == pid) break;
    if (elapsed() > kill_after) {
      kill(pid, SIGKILL);  // our own child, by its pid
      waitpid(pid, &r.status, 0);
      r.killed = true;
      break;
    }
    if (!drain(fds, texts, 10)) usleep(1000);
  }
  r.seconds = elapsed();
  while (drain(fds, texts, 0)) {
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// Broken files

enum class File { kScenario, kCollision };

// Sets the node at `path` ("a.b[2].c") to the YAML `value`, or removes it when there is none.
struct Edit {
  File file;
  std::string path;
  std::optional<std::string> value;
};

struct Case {
  std::string what;         // for the failure message
  std::vector<Edit> edits;  // applied in order
  File file;                // the file the refusal names
  std::string key;          // the key path it names
  std::string also;         // and this text, when not empty
};

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> steps;
  std::string step;
  for (char c : path) {
    if (c == '.' || c == '[') {
      if (!step.empty()) steps.push_back(step);
      step = c == '[' ? "[" : "";
    } else if (c != ']') {
      step += c;
    }
  }
  steps.push_back(step);
  return steps;
}

void apply(YAML::Node root, const Edit& e) {
  const std::vector<std::string> steps = split_path(e.path);
  YAML::Node node = root;
  auto child = [&node](const std::string& step) {
    return step[0] == '[' ? node[std::stoul(step.substr(1))] : node[step];
  };
  for (std::size_t i = 0; i + 1 < steps.size(); ++i) {
    YAML::Node next = child(steps[i]);
    node.reset(next);  // operator= would assign into the node instead of moving to it
  }
  const std::string& last = steps.back();
  if (e.value) {
    child(last) = YAML::Load(*e.value);
  } else if (last[0] == '[') {
    node.remove(std::stoul(last.substr(1)));
  } else {
    node.remove(last);
  }
}

// ---------------------------------------------------------------------------------------------
// The table: every key of the format, its kind and the bad values beyond those of its kind.

enum class Kind { kNumber, kInteger, kFlag, kText, kName, kChoice, kVec3, kJoints, kMap, kPath };

std::vector<std::string> bad_values(Kind kind) {
  switch (kind) {
    case Kind::kNumber:
      return {"abc", "''", "[1]", "{a: 1}", ".nan", ".inf", "-.inf", "1e308", "-1e308"};
    case Kind::kInteger:
      return {"abc", "1.5", "1e3", "[1]", ".nan", "-4294967296", "99999999999999999999999"};
    case Kind::kFlag:
      return {"maybe", "2", "[true]"};
    case Kind::kText:
      return {"[a]", "{a: b}"};
    case Kind::kName:
      return {"[a]", "{a: b}", "''", std::string(protocol::kMaxNameLength + 1, 'n')};
    case Kind::kChoice:
      return {"bogus", "[a]", "1"};
    case Kind::kVec3:
      return {"5",         "{a: 1}",       "[1, 2]",        "[1, 2, 3, 4]",
              "[a, b, c]", "[.nan, 0, 0]", "[1e308, 0, 0]", "[0, -1e308, 0]"};
    case Kind::kJoints:
      return {"5",
              "{a: 1}",
              "[0, 0]",
              "[0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599]",
              "[a, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 1.5708]",
              "[.nan, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 1.5708]",
              "[1e308, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 1.5708]"};
    case Kind::kMap:
      return {"5", "[1]", "abc"};
    case Kind::kPath:
      return {"[a]", "missing.file", "/dev/zero", "."};
  }
  return {};
}

struct Key {
  std::string path;
  Kind kind;
  bool required = false;
  std::vector<std::string> more = {};  // out of range for this key, and the like
  File file = File::kScenario;
  std::vector<Edit> setup = {};  // before the bad value (e.g. a shape of another type)
};

// Far from the arms: valid shapes of the types the shipped scenario lacks.
const char* kSphere = "{name: s, type: sphere, center: [5, 0, 1], radius: 0.1}";
const char* kCapsule = "{name: c, type: capsule, from: [5, 0, 0], to: [5, 0, 1], radius: 0.1}";
const char* kCylinder =
    "{name: y, type: cylinder, pose: {position: [5, 0, 0]}, radius: 0.1, half_length: 0.5}";
const char* kHalfSpace = "{name: h, type: halfspace, normal: [0, 0, 1], offset: -1}";

std::vector<Edit> shape(const char* s) {
  return {{File::kScenario, "environment[1]", s}};
}

// Every key of the format. Out-of-range values lie just past the loader's bounds
// (scenario_limits.h: 100 m workspace, 10 kHz control, 20 kHz physics, 1 s timeouts, ...) or the
// bounds from other keys of the shipped file (rate 1000 Hz, d_buff 0.02 m, sphere top 0.9 m).
const std::vector<Key> kKeys = {
    {"name", Kind::kName, true},
    {"description", Kind::kText},
    {"rate", Kind::kNumber, false, {"0", "9", "10001", "1e9"}},
    {"arms", Kind::kMap, true, {"[]"}},
    {"arms[0]", Kind::kMap},
    {"arms[0].name", Kind::kName, true},
    {"arms[0].description", Kind::kPath, true, {"gen3/gen3_collision.yaml"}},
    {"arms[0].collision", Kind::kPath, true, {"gen3/gen3.urdf"}},
    {"arms[0].root_link", Kind::kText, false, {"Nope"}},
    {"arms[0].tip_link", Kind::kText, false, {"Nope", "base_link"}},
    {"arms[0].base", Kind::kMap},
    {"arms[0].base.position", Kind::kVec3, false, {"[0, 0.2, 101]"}},
    {"arms[0].base.rpy", Kind::kVec3, false, {"[7, 0, 0]"}},
    {"arms[0].q_init",
     Kind::kJoints,
     true,
     {"[0, 2.6, 3.1416, -2.2689, 0.0, 0.9599, 1.5708]",
      "[0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 101]"}},
    {"arms[0].q_posture", Kind::kJoints, false, {"[0, 0.2618, 3.1416, 2.7, 0.0, 0.9599, 0]"}},
    {"environment", Kind::kMap},
    {"environment[0]", Kind::kMap},
    {"environment[0].name", Kind::kName, true},
    {"environment[0].type", Kind::kChoice, true},
    {"environment[0].pose", Kind::kMap},
    {"environment[0].pose.position", Kind::kVec3, false, {"[0, 0, 101]"}},
    {"environment[0].pose.rpy", Kind::kVec3, false, {"[0, -7, 0]"}},
    {"environment[0].half_extents", Kind::kVec3, true, {"[0, 0.5, 0.025]", "[1, 1, 101]"}},
    {"environment[1].center", Kind::kVec3, true, {"[0, 0, 101]"}, File::kScenario, shape(kSphere)},
    {"environment[1].radius",
     Kind::kNumber,
     true,
     {"0", "-0.1", "101"},
     File::kScenario,
     shape(kSphere)},
    {"environment[1].from", Kind::kVec3, true, {"[-101, 0, 0]"}, File::kScenario, shape(kCapsule)},
    {"environment[1].to", Kind::kVec3, true, {}, File::kScenario, shape(kCapsule)},
    {"environment[1].radius", Kind::kNumber, true, {"0"}, File::kScenario, shape(kCapsule)},
    {"environment[1].radius", Kind::kNumber, true, {"0"}, File::kScenario, shape(kCylinder)},
    {"environment[1].half_length",
     Kind::kNumber,
     true,
     {"0", "101"},
     File::kScenario,
     shape(kCylinder)},
    {"environment[1].pose", Kind::kMap, false, {}, File::kScenario, shape(kCylinder)},
    {"environment[1].normal",
     Kind::kVec3,
     true,
     {"[0, 0, 0]", "[1e200, 1e200, 0]"},
     File::kScenario,
     shape(kHalfSpace)},
    {"environment[1].offset", Kind::kNumber, false, {"101"}, File::kScenario, shape(kHalfSpace)},
    {"controller", Kind::kMap},
    {"controller.d_buff", Kind::kNumber, false, {"-0.01", "101"}},
    {"controller.d_infl", Kind::kNumber, false, {"0.01", "0", "101"}},
    {"controller.xi", Kind::kNumber, false, {"0", "-1", "1000"}},
    {"controller.twist_weight_position", Kind::kNumber, false, {"-1", "1e7"}},
    {"controller.twist_weight_orientation", Kind::kNumber, false, {"-1", "1e7"}},
    {"controller.pose_gain_position", Kind::kNumber, false, {"-1", "1000"}},
    {"controller.pose_gain_orientation", Kind::kNumber, false, {"-1", "1000"}},
    {"controller.damping", Kind::kNumber, false, {"-1", "1e7"}},
    {"controller.smoothing", Kind::kNumber, false, {"-1", "1e7"}},
    {"controller.posture", Kind::kNumber, false, {"-1", "1e7"}},
    {"controller.posture_gain", Kind::kNumber, false, {"-1", "1000"}},
    {"controller.acceleration_limit", Kind::kNumber, false, {"-1", "1e5"}},
    {"controller.collision_deceleration", Kind::kNumber, false, {"-1", "1e5"}},
    {"controller.jerk_limit", Kind::kNumber, false, {"-1", "1e10"}},
    {"controller.collision_jerk", Kind::kNumber, false, {"-1", "1e10"}},
    {"controller.follow_jerk", Kind::kNumber, false, {"-1", "1e10"}},
    {"controller.slack_weight", Kind::kNumber, false, {"0", "1e13"}},
    {"controller.finite_difference_step", Kind::kNumber, false, {"0", "1e-12", "0.1"}},
    {"controller.gradient", Kind::kChoice},
    {"controller.broad_phase", Kind::kFlag},
    {"controller.warm_start", Kind::kFlag},
    {"controller.profile", Kind::kChoice},
    {"controller.qp_max_iterations", Kind::kInteger, false, {"0", "-1", "1000001", "4294967297"}},
    {"controller.qp_max_time", Kind::kNumber, false, {"0", "0.0011"}},
    {"controller.obstacle_capacity",
     Kind::kInteger,
     false,
     {"-1", std::to_string(protocol::kMaxObstacleCapacity + 1), "4294967312"}},
    {"controller.obstacle_sets",
     Kind::kInteger,
     false,
     {"-1", std::to_string(protocol::kMaxObstacleSets + 1)}},
    {"controller.obstacle_set_capacity",
     Kind::kInteger,
     false,
     {"-1", std::to_string(protocol::kMaxObstacleSetSize + 1)}},
    {"controller.pair_capacity",
     Kind::kInteger,
     false,
     {"0", std::to_string(protocol::kMaxPairCapacity + 1)}},
    {"controller.tracking_tolerance", Kind::kNumber, false, {"0", "7"}},
    {"controller.tracking_policy", Kind::kChoice},
    {"controller.dump_qp", Kind::kText, false, {"/nonexistent/qp.txt", "."}},
    {"lcm", Kind::kMap},
    {"lcm.url", Kind::kText, false, {"udpm://239.255.76.67:7667?ttl=1", "udpm://x"}},
    {"lcm.allow_remote", Kind::kFlag},
    {"lcm.channels", Kind::kMap},
    {"lcm.channels.state", Kind::kText, false, {"''", "IKINQP.*", std::string(64, 'C')}},
    {"lcm.channels.command", Kind::kText, false, {"''", "IKINQP_STATE"}},
    {"lcm.channels.waypoint", Kind::kText, false, {"''", "IKINQP_STATE"}},
    {"lcm.channels.obstacle", Kind::kText, false, {"''", "IKINQP_STATE"}},
    {"lcm.channels.status", Kind::kText, false, {"''", "IKINQP_STATE"}},
    {"daemon", Kind::kMap},
    {"daemon.state_timeout", Kind::kNumber, false, {"0", "0.001", "1.5"}},
    {"daemon.sender_handover", Kind::kNumber, false, {"0.01", "61"}},
    {"daemon.lockstep", Kind::kFlag},
    {"daemon.sched_priority", Kind::kInteger, false, {"-1", "100", "4294967346"}},
    {"daemon.cpu",
     Kind::kInteger,
     false,
     {"-2", std::to_string(sysconf(_SC_NPROCESSORS_CONF)), "4294967296"}},
    {"daemon.lock_memory", Kind::kFlag},
    {"sim", Kind::kMap},
    {"sim.physics_rate", Kind::kNumber, false, {"0", "999", "20001", "1e9"}},
    {"sim.servo_stiffness",
     Kind::kJoints,
     false,
     {"[2001, 2000, 2000, 2000, 500, 500, 500]", "[0, 2000, 2000, 2000, 500, 500, 500]"}},
    {"sim.servo_damping",
     Kind::kJoints,
     false,
     {"[101, 100, 100, 100, 50, 50, 50]", "[100, 100, 100, 100, 50, 50, 0.1]"}},
    {"sim.command_timeout", Kind::kNumber, false, {"0", "0.001", "1.5"}},
    {"sim.mass_scale", Kind::kNumber, false, {"0", "11"}},
    {"sim.joint_friction", Kind::kNumber, false, {"-1", "101"}},
    {"sim.joint_damping", Kind::kNumber, false, {"-1", "101"}},
    {"waypoints", Kind::kMap},
    {"waypoints.centre", Kind::kVec3, false, {"[0, 0, 101]"}},
    {"waypoints.radius", Kind::kNumber, false, {"0", "101"}},
    {"waypoints.min_height", Kind::kNumber, false, {"1", "-101"}},
    {"waypoints.duration", Kind::kNumber, false, {"0", "0.0001", "3601"}},
    {"waypoints.seed", Kind::kInteger, false, {"-1", "18446744073709551616"}},
    {"robot", Kind::kText, true, {}, File::kCollision},
    {"links", Kind::kMap, true, {}, File::kCollision},
    {"links.Shoulder_Link", Kind::kMap, false, {}, File::kCollision},
    {"links.Shoulder_Link[0]", Kind::kMap, false, {}, File::kCollision},
    {"links.Shoulder_Link[0].type", Kind::kChoice, true, {}, File::kCollision},
    {"links.Shoulder_Link[0].from", Kind::kVec3, true, {}, File::kCollision},
    {"links.Shoulder_Link[0].to", Kind::kVec3, true, {}, File::kCollision},
    {"links.Shoulder_Link[0].radius", Kind::kNumber, true, {"0", "-0.06", "101"}, File::kCollision},
    {"exclude", Kind::kMap, false, {}, File::kCollision},
    {"exclude[0]",
     Kind::kText,
     false,
     {"[base_link]", "[base_link, Nope]", "[[a], b]"},
     File::kCollision},
};

std::vector<Case> key_cases(const Key& k) {
  std::vector<Case> cases;
  std::vector<std::string> values = bad_values(k.kind);
  values.insert(values.end(), k.more.begin(), k.more.end());
  for (const std::string& v : values) {
    Case c{k.path + ": " + v.substr(0, 40), k.setup, k.file, k.path, ""};
    c.edits.push_back({k.file, k.path, v});
    cases.push_back(c);
  }
  if (k.required) {
    Case c{k.path + ": missing", k.setup, k.file, k.path, "missing"};
    c.edits.push_back({k.file, k.path, std::nullopt});
    cases.push_back(c);
  }
  return cases;
}

const char* kHome = "[0.0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 1.5708]";

// One more than the protocol allows, 1 m apart.
std::string too_many_arms() {
  std::string arms = "[";
  for (int i = 0; i <= protocol::kMaxArms; ++i) {
    arms += std::string(i ? ", " : "") + "{name: a" + std::to_string(i) +
            ", description: gen3/gen3.urdf, collision: gen3/gen3_collision.yaml, base: " +
            "{position: [" + std::to_string(i) + ", 0, 0]}, q_init: " + kHome + "}";
  }
  return arms + "]";
}

// One more than the loader allows, far from the arms.
std::string too_many_shapes() {
  std::string spheres = "[";
  for (int i = 0; i <= limits::kMaxEnvironmentShapes; ++i) {
    spheres += std::string(i ? ", " : "") + "{name: s" + std::to_string(i) +
               ", type: sphere, center: [5, 0, " + std::to_string(i) + "], radius: 0.1}";
  }
  return spheres + "]";
}

Edit edit(const std::string& path, const std::string& value) {
  return {File::kScenario, path, value};
}

Case row(std::string what, std::vector<Edit> edits, std::string key, std::string also,
         File file = File::kScenario) {
  return {std::move(what), std::move(edits), file, std::move(key), std::move(also)};
}

Edit collision_edit(const std::string& path, const std::string& value) {
  return {File::kCollision, path, value};
}

// Refusals that name another key than the edited one, or that must say more than the key.
const std::vector<Case> kSpecialCases = {
    row("too many arms", {edit("arms", too_many_arms())}, "arms",
        "1 to " + std::to_string(protocol::kMaxArms) + " arms"),
    row("too many shapes", {edit("environment", too_many_shapes())}, "environment",
        "at most " + std::to_string(limits::kMaxEnvironmentShapes)),
    row("q_init of 6", {edit("arms[0].q_init", "[0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599]")},
        "arms[0].q_init", "expected 7 values"),
    row("q_init beyond a limit", {edit("arms[0].q_init[1]", "2.6")}, "arms[0].q_init[1]",
        "'Actuator2' at 2.6 rad is outside its limits [-2.41, 2.41]"),
    row("arms overlap", {edit("arms[1].base.position", "[0, 0.1, 0]")}, "arms[0].q_init",
        "pair 'left/Shoulder_Link|right/Shoulder_Link' is -0.02"),
    row("ball on the forearm",
        {edit("environment[1]",
              "{name: ball, type: sphere, center: [0.3, 0.2, 0.6], radius: 0.1}")},
        "arms[0].q_init", "pair 'left/ForeArm_Link|world/ball'"),
    row("duplicate arm", {edit("arms[1].name", "left")}, "arms[1].name", "duplicate"),
    row("duplicate shape",
        {edit("environment[1]", "{name: beam, type: sphere, center: [5, 0, 0], radius: 1}")},
        "environment[1].name", "duplicate"),
    row("reversed chain",
        {edit("arms[0].root_link", "EndEffector_Link"), edit("arms[0].tip_link", "base_link")},
        "arms[0].tip_link", "no chain"),
    row("rpy and quaternion", {edit("arms[0].base.quaternion", "[1, 0, 0, 0]")}, "arms[0].base",
        "not both"),
    row("quaternion of 3", {edit("arms[0].base", "{quaternion: [1, 0, 0]}")},
        "arms[0].base.quaternion", "4 numbers"),
    row("quaternion not unit", {edit("arms[0].base", "{quaternion: [2, 0, 0, 0]}")},
        "arms[0].base.quaternion", "unit"),
    row("quaternion NaN", {edit("arms[0].base", "{quaternion: [.nan, 0, 0, 0]}")},
        "arms[0].base.quaternion[0]", "finite"),
    row("d_buff above d_infl", {edit("controller.d_buff", "0.2")}, "controller.d_infl",
        "d_infl > d_buff"),
    row("no H weight",
        {edit("controller.damping", "0"), edit("controller.smoothing", "0"),
         edit("controller.posture", "0")},
        "controller.damping", "positive definite"),
    row("xi above a slow rate", {edit("rate", "50")}, "controller.xi", "xi < rate"),
    row("default qp_max_time above a fast period",
        {edit("rate", "5000"), edit("sim.physics_rate", "5000")}, "controller.qp_max_time",
        "(default)"),
    row("physics below a fast rate", {edit("rate", "2000")}, "sim.physics_rate", ">= rate"),
    row("handover below its timeout",
        {edit("daemon", "{state_timeout: 0.5, sender_handover: 0.2}")}, "daemon.sender_handover",
        ">= state_timeout"),
    row("unknown key", {edit("bogus", "1")}, "bogus", "unknown key"),
    row("unknown controller key", {edit("controller.d_bufff", "1")}, "controller.d_bufff",
        "unknown key"),
    row("unknown arm key", {edit("arms[0].speed", "1")}, "arms[0].speed", "unknown key"),
    row("unknown shape key", {edit("environment[0].radius", "1")}, "environment[0].radius",
        "unknown key"),
    row("unknown collision key", {collision_edit("bogus", "1")}, "bogus", "unknown key",
        File::kCollision),
    row("unknown collision link", {collision_edit("links.Nope", "[]")}, "links.Nope",
        "unknown link", File::kCollision),
    row("collision shapes not a list", {collision_edit("links.Shoulder_Link", "{a: 1}")},
        "links.Shoulder_Link", "list of shapes", File::kCollision),
};

// ---------------------------------------------------------------------------------------------
// The test: one instance per key (its bad values) and one for the special cases.

struct Group {
  std::string name;
  std::vector<Case> cases;
};

void PrintTo(const Group& g, std::ostream* os) {
  *os << g.name;
}

std::vector<Group> groups() {
  std::vector<Group> out;
  for (const Key& k : kKeys) {
    std::string name = (k.file == File::kCollision ? "collision_" : "") + k.path;
    if (!k.setup.empty()) name += "_" + YAML::Load(*k.setup[0].value)["type"].Scalar();
    for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    out.push_back({name, key_cases(k)});
  }
  out.push_back({"special", kSpecialCases});
  return out;
}

class BrokenScenario : public ::testing::TestWithParam<Group> {
 protected:
  void SetUp() override {
    for (const std::string& exe : kExecutables) {
      ASSERT_TRUE(fs::is_regular_file(exe)) << exe << " is not built (build ikinqp-daemon and "
                                            << "ikinqp-sim in this build tree first)";
    }
    dir_ = fs::temp_directory_path() /
           ("ikinqp_broken_" + std::to_string(getpid()) + "_" + GetParam().name);
    fs::create_directories(dir_ / "gen3");
    fs::copy_file(kConfigDir + "/gen3/gen3.urdf", dir_ / "gen3/gen3.urdf",
                  fs::copy_options::overwrite_existing);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(File f) const {
    return (dir_ / (f == File::kScenario ? "scenario.yaml" : "gen3/gen3_collision.yaml")).string();
  }
  // Both files, from the shipped ones with the case's edits.
  void write(const Case& c) const {
    for (File f : {File::kScenario, File::kCollision}) {
      YAML::Node root =
          YAML::LoadFile(f == File::kScenario ? kConfigDir + "/scenario3_two_arms.yaml"
                                              : kConfigDir + "/gen3/gen3_collision.yaml");
      for (const Edit& e : c.edits) {
        if (e.file == f) apply(root, e);
      }
      YAML::Emitter text;
      text << root;
      std::ofstream(path(f)) << text.c_str() << "\n";
    }
  }
  std::vector<std::string> command(const std::string& exe) const {
    return {exe, "--config", path(File::kScenario), "--lockstep", "--lcm-url", "memq://"};
  }

  fs::path dir_;
};

TEST_P(BrokenScenario, BothExecutablesRefuseWithOneLine) {
  for (const Case& c : GetParam().cases) {
    write(c);
    for (const std::string& exe : kExecutables) {
      SCOPED_TRACE(fs::path(exe).filename().string() + ", " + c.what);
      const Outcome r = run_process(command(exe), kKillAfter);
      ASSERT_FALSE(r.killed) << "still running after " << kKillAfter << " s: took the file";
      EXPECT_TRUE(WIFEXITED(r.status) && WEXITSTATUS(r.status) == 2)
          << "status " << r.status << ", stderr: " << r.err;
      EXPECT_LE(r.seconds, kTimeLimit);
      EXPECT_TRUE(r.out.empty()) << "stdout: " << r.out;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "stderr: " << r.err;
      EXPECT_TRUE(!r.err.empty() && r.err.back() == '\n') << "stderr: " << r.err;
      // "FILE: KEY.PATH" as one piece: the key path names the key of that file.
      for (const std::string& part : {path(c.file) + ": " + c.key, c.also}) {
        EXPECT_NE(r.err.find(part), std::string::npos)
            << "'" << r.err << "' lacks '" << part << "'";
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Keys, BrokenScenario, ::testing::ValuesIn(groups()),
                         [](const ::testing::TestParamInfo<Group>& p) { return p.param.name; });

// The harness itself: the unedited files pass set-up, so both executables wait for LCM until
// stopped (a refusal above is the edit's, not the harness's).
class UnbrokenScenario : public BrokenScenario {};

TEST_P(UnbrokenScenario, BothExecutablesPassSetUp) {
  write(Case{});
  for (const std::string& exe : kExecutables) {
    const Outcome r = run_process(command(exe), 1.5);
    EXPECT_TRUE(r.killed) << exe << " exited, stderr: " << r.err;
  }
}

INSTANTIATE_TEST_SUITE_P(Harness, UnbrokenScenario, ::testing::Values(Group{"unedited", {}}),
                         [](const ::testing::TestParamInfo<Group>& p) { return p.param.name; });

}  // namespace
}  // namespace ikinqp::config
