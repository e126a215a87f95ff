// Process test driver (inside netns-run, NETNS_RUN_PIDS = "SIM DAEMON"): while ikinqp-sim and
// ikinqp-daemon run closed loop in lockstep with waypoints queued on every arm, a burst of bad
// packets on every channel they read (STATE, WAYPOINT, OBSTACLE: the daemon; COMMAND, OBSTACLE:
// the sim): random bytes, cuts, other fingerprints, fragmented messages of 64 KB and more, counts
// of -1 / 2^31-1 / 1e7, string lengths 0 / -1 / -100 / huge, NaN and out-of-range fields, flipped
// bytes. Half the OBSTACLE packets are SETs (the scenario needs an obstacle set), mutated so and
// more: array counts that disagree, more primitives than obstacle_set_capacity, bad quaternions,
// an unknown set. Nothing sent may act: every packet is checked first with the protocol's own
// Decoder and sent only if refused, except STATE of another sender (the daemon refuses a second
// publisher), MOVE/REMOVE/ATTACH/DETACH of an id nobody added (refused by both receivers) and
// valid SETs of a few spheres far above the cell (taken by both; the last one, after the burst,
// empties the set).
//   fuzz_driver SCENARIO.yaml LCM_URL SIM_STDERR_FILE
// Passes when neither process died nor stalled (STATUS cycles and STATE steps go on), STATUS
// counted every packet sent to the daemon under the code expected for it (short only by what the
// kernel dropped: /proc/net/snmp RcvbufErrors; so no valid SET refused), the sim printed its
// refusals of COMMAND and OBSTACLE (and, when STATE carries them, counted each) and mirrored the
// valid SETs (its line per set size change: sizes of 1 or more, and 0 last), both stayed within
// 50 MB of their memory, the sim saw no contact and no STATE joint left its URDF limits. Exit 0,
// or 1 saying why.
#include <signal.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <ikinqp/command_t.hpp>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/status_t.hpp>
#include <ikinqp/waypoint_t.hpp>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/decoder.h"
#include "ikinqp_protocol/rules.h"
#include "ikinqp_protocol/wire_scan.h"
#include "sphere_waypoints.h"

namespace {

using ikinqp::protocol::Refusal;
using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::int64_t kFuzzSender = 0x0f022e2;  // our STATE publisher id: never the sim's
constexpr std::int32_t kUnusedId = 900000;       // obstacle ids nobody adds
constexpr double kMaxGrowth = 50e6;              // [bytes] of VmRSS / VmHWM
constexpr int kSetSpheres = 6;                   // primitives of a valid SET: 1 .. this

enum Channel { kState, kCommand, kWaypoint, kObstacle, kChannels };
const char* const kChannelNames[] = {"STATE", "COMMAND", "WAYPOINT", "OBSTACLE"};
int code(Refusal r) {
  return ikinqp::protocol::wire(r);
}
bool daemon_reads(Channel c) {
  return c != kCommand;
}
bool sim_reads(Channel c) {
  return c == kCommand || c == kObstacle;
}

int fail(const std::string& what) {
  std::fprintf(stderr, "fuzz_driver: FAIL: %s\n", what.c_str());
  return 1;
}

template <typename Message>
Bytes encode(const Message& m) {
  Bytes b(static_cast<std::size_t>(m.getEncodedSize()));
  const int n = m.encode(b.data(), 0, static_cast<int>(b.size()));
  b.resize(static_cast<std::size_t>(std::max(0, n)));
  return b;
}

// SET 0 of `n` spheres in a row far above the cell, as the fuzz ADD: a SET taken touches nothing.
ikinqp::obstacle_t far_set(std::int64_t utime, int n) {
  ikinqp::obstacle_t m{};
  m.utime = utime;
  m.action = ikinqp::obstacle_t::SET;
  m.orientation[0] = 1.0;
  m.num_primitives = n;
  m.shapes.assign(static_cast<std::size_t>(n), std::int8_t{ikinqp::obstacle_t::SPHERE});
  for (int i = 0; i < n; ++i) {
    m.positions.insert(m.positions.end(), {0.3 * i, 0.0, 15.0});
    m.orientations.insert(m.orientations.end(), {1.0, 0.0, 0.0, 0.0});
    m.sizes.insert(m.sizes.end(), {0.1, 0.1, 0.1});
  }
  m.num_position_values = m.num_size_values = 3 * n;
  m.num_orientation_values = 4 * n;
  return m;
}
void put_i32(Bytes& b, std::size_t at, std::int32_t v) {
  for (int i = 0; i < 4; ++i) {
    b.at(at + i) = static_cast<std::uint8_t>(static_cast<std::uint32_t>(v) >> (24 - 8 * i));
  }
}

// VmRSS and VmHWM of a process [bytes]; 0 when it is gone.
struct Memory {
  double rss = 0, hwm = 0;
};
Memory memory_of(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  Memory m;
  std::string key;
  double kb = 0;
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    fields >> key >> kb;
    if (key == "VmRSS:") m.rss = kb * 1024;
    if (key == "VmHWM:") m.hwm = kb * 1024;
  }
  return m;
}

// Udp RcvbufErrors of this namespace: datagrams the kernel dropped for a full socket buffer.
long udp_drops() {
  std::ifstream in("/proc/net/snmp");
  std::vector<std::string> names;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Udp: ", 0) != 0) continue;
    std::istringstream fields(line.substr(5));
    std::vector<std::string> row;
    for (std::string f; fields >> f;) row.push_back(f);
    if (names.empty()) {
      names = row;
      continue;
    }
    for (std::size_t i = 0; i < names.size() && i < row.size(); ++i) {
      if (names[i] == "RcvbufErrors") return std::stol(row[i]);
    }
  }
  return 0;
}

// The sim's refusal counts in its STATE, when this build's state_t carries them.
template <typename State>
bool sim_refusals(const State& s, std::vector<std::int64_t>& out) {
  if constexpr (requires { s.refusals; }) {
    out.assign(s.refusals.begin(), s.refusals.end());
    return true;
  } else {
    return false;
  }
}

// --- What the driver sees ---------------------------------------------------------------------

struct Watch {
  ikinqp::protocol::Decoder decoder;
  std::int64_t sim_sender = 0;  // adopted from the first STATE, before any fuzz
  std::optional<ikinqp::state_t> state;
  std::optional<ikinqp::status_t> status;
  std::int64_t states = 0, statuses = 0;
  std::int64_t max_contact_steps = 0;
  std::string limit_violation;   // the first STATE joint beyond its URDF limits
  std::string sender_violation;  // the first STATUS following another sender
  int max_queued = 0;
  std::vector<std::int64_t> sim_counts;  // from STATE, when it carries them
  bool sim_counted = false;

  explicit Watch(const ikinqp::config::Scenario& sc) : decoder(sc) {}

  // Raw: the fuzz STATE reaches us too. The scan makes lcm-gen's decode safe.
  void on_state(const lcm::ReceiveBuffer* rb, const std::string&) {
    ikinqp::protocol::Rejection why;
    const int n = static_cast<int>(rb->data_size);
    if (!ikinqp::protocol::scan_state(rb->data, n, decoder.limits(), why)) return;
    ikinqp::state_t s;
    if (s.decode(rb->data, 0, n) < 0) return;
    if (sim_sender == 0 && s.sender != kFuzzSender) sim_sender = s.sender;
    if (s.sender != sim_sender) return;
    ++states;
    max_contact_steps = std::max(max_contact_steps, s.contact_steps);
    check_limits(s);
    sim_counted = sim_refusals(s, sim_counts);
    state = std::move(s);
  }
  void check_limits(const ikinqp::state_t& s) {
    for (const auto& a : s.arms) {
      const int k = decoder.arm_index(a.name);
      if (k < 0) continue;
      const ikinqp::protocol::ArmInfo& info = decoder.arms()[static_cast<std::size_t>(k)];
      for (int j = 0; j < a.dof && j < info.dof; ++j) {
        const double q = a.q[static_cast<std::size_t>(j)];
        if (limit_violation.empty() && (q < info.q_min[j] || q > info.q_max[j])) {
          limit_violation = a.name + " joint " + std::to_string(j) + " at " + std::to_string(q) +
                            " rad, step " + std::to_string(s.step);
        }
      }
    }
  }
  void on_status(const lcm::ReceiveBuffer* rb, const std::string&) {
    ikinqp::status_t s;
    try {
      if (s.decode(rb->data, 0, static_cast<int>(rb->data_size)) < 0) return;
    } catch (const std::exception&) {
      return;
    }
    ++statuses;
    if (sim_sender != 0 && s.state_sender != 0 && s.state_sender != sim_sender &&
        sender_violation.empty()) {
      sender_violation = "STATUS follows sender " + std::to_string(s.state_sender) + " at cycle " +
                         std::to_string(s.cycle);
    }
    for (int q : s.waypoints_queued) max_queued = std::max(max_queued, q);
    status = std::move(s);
  }
};

// Handles LCM for `seconds`, or until `done`.
template <typename Done>
bool spin(lcm::LCM& lcm, double seconds, Done done) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    lcm.handleTimeout(5);
    if (done()) return true;
  }
  return done();
}
void pause(lcm::LCM& lcm, double seconds) {
  spin(lcm, seconds, [] { return false; });
}

// --- The fuzz -------------------------------------------------------------------------------

struct Packet {
  Channel channel = kState;
  Bytes bytes;
  int intended = -1;  // the code the packet is built to earn; -1: whatever the decoder says
  const char* kind = "";
};

class Fuzzer {
 public:
  Fuzzer(const ikinqp::config::Scenario& sc, const ikinqp::state_t& sim_state)
      : sc_(sc), decoder_(sc), rng_(20260611) {
    state_ = sim_state;
    state_.sender = kFuzzSender;
    command_.utime = sim_state.utime;
    command_.cycle = 1 << 30;
    command_.state_step = std::numeric_limits<std::int64_t>::max();  // never the sim's step
    for (const auto& a : sim_state.arms) {
      ikinqp::arm_command_t c{};
      c.name = a.name;
      c.dof = a.dof;
      c.q_ref = a.q;
      c.qd_ref.assign(a.q.size(), 0.0);
      c.qdd_ref.assign(a.q.size(), 0.0);
      command_.arms.push_back(c);
    }
    command_.num_arms = static_cast<std::int32_t>(command_.arms.size());
    waypoint_.utime = sim_state.utime;
    waypoint_.id = 1 << 20;
    waypoint_.arm = sc.arms.front().name;
    waypoint_.position[0] = 0.4, waypoint_.position[2] = 0.5;
    waypoint_.orientation[0] = 1.0;
    waypoint_.duration = 2.0;
    waypoint_.mode = ikinqp::waypoint_t::APPEND;
    // Far above the cell: an ADD that slipped through would touch nothing.
    obstacle_.utime = sim_state.utime;
    obstacle_.id = kUnusedId;
    obstacle_.action = ikinqp::obstacle_t::ADD;
    obstacle_.shape = ikinqp::obstacle_t::SPHERE;
    obstacle_.position[2] = 15.0;
    obstacle_.orientation[0] = 1.0;
    obstacle_.size[0] = obstacle_.size[1] = obstacle_.size[2] = 0.1;
    obstacle_.arm = sc.arms.front().name;
    obstacle_.link = "Bracelet_Link";
    set_ = far_set(sim_state.utime, kSetSpheres);
    set_capacity_ = sc.controller.obstacle_set_capacity;
  }

  // A STATE of this sender, valid: the daemon must refuse it as a second publisher.
  Packet other_sender() {
    return {kState, encode(state_), code(Refusal::kOtherSender), "other sender"};
  }

  Packet next(Channel c) {
    set_mode_ = c == kObstacle && pick(2) == 0;
    const int kind = pick(14);
    switch (kind) {
      case 0:
        return random_bytes(c);
      case 1:
        return cut(c);
      case 2:
        return other_type(c);
      case 3:
        return counts(c);
      case 4:
        return string_length(c);
      case 5:
        return pick(3) == 0 ? oversized(c) : non_finite(c);
      case 6:
      case 7:
        return semantic(c);
      case 8:
        if (set_mode_) return valid_set();
        return c == kState ? other_sender() : non_finite(c);
      default:
        return flipped(c);
    }
  }

  // The receivers' verdict as the protocol's own Decoder gives it, plus what only they know;
  // nothing when the packet would act.
  std::optional<int> expected(const Packet& p) {
    ikinqp::protocol::Rejection why;
    const void* d = p.bytes.data();
    const int n = static_cast<int>(p.bytes.size());
    switch (p.channel) {
      case kState: {
        ikinqp::protocol::StateInput s;
        if (!decoder_.decode_state(d, n, s, why)) return code(why.code);
        if (s.sender == kFuzzSender) return code(Refusal::kOtherSender);
        return std::nullopt;
      }
      case kCommand: {
        ikinqp::protocol::CommandInput c;
        if (!decoder_.decode_command(d, n, c, why)) return code(why.code);
        return std::nullopt;
      }
      case kWaypoint: {
        ikinqp::protocol::WaypointInput w;
        if (!decoder_.decode_waypoint(d, n, w, why)) return code(why.code);
        return std::nullopt;
      }
      default: {
        using A = ikinqp::protocol::ObstacleAction;
        ikinqp::protocol::ObstacleInput o;
        if (!decoder_.decode_obstacle(d, n, o, why)) return code(why.code);
        const bool harmless = o.action == A::kMove || o.action == A::kRemove ||
                              o.action == A::kAttach || o.action == A::kDetach;
        if (harmless && o.id >= kUnusedId) return code(Refusal::kUnknownId);
        if (o.action == A::kSet && p.intended == code(Refusal::kNone)) return code(Refusal::kNone);
        return std::nullopt;
      }
    }
  }

 private:
  int pick(int n) { return std::uniform_int_distribution<>(0, n - 1)(rng_); }
  template <typename T>
  T one_of(std::initializer_list<T> v) {
    return v.begin()[pick(static_cast<int>(v.size()))];
  }

  Bytes valid(Channel c) const {
    switch (c) {
      case kState:
        return encode(state_);
      case kCommand:
        return encode(command_);
      case kWaypoint:
        return encode(waypoint_);
      default:
        return encode(set_mode_ ? set_ : obstacle_);
    }
  }

  // A SET of a few far spheres: taken by both receivers (code kNone).
  Packet valid_set() {
    return {kObstacle, encode(far_set(set_.utime, 1 + pick(kSetSpheres))), code(Refusal::kNone),
            "valid SET"};
  }

  Packet random_bytes(Channel c) {
    Bytes b(static_cast<std::size_t>(one_of({0, 3, 8, 40, 300, 1500, 70000, 150000})));
    for (auto& x : b) x = static_cast<std::uint8_t>(pick(256));
    return {c, b, code(Refusal::kUndecodable), "random bytes"};
  }
  Packet cut(Channel c) {
    Bytes b = valid(c);
    b.resize(static_cast<std::size_t>(pick(static_cast<int>(b.size()))));
    return {c, b, code(Refusal::kUndecodable), "truncated"};
  }
  Packet other_type(Channel c) {
    Bytes b = valid(static_cast<Channel>((c + 1 + pick(kChannels - 1)) % kChannels));
    if (pick(2) == 0) {
      b = valid(c);
      b[static_cast<std::size_t>(pick(8))] ^= static_cast<std::uint8_t>(1 << pick(8));
    }
    return {c, b, code(Refusal::kUndecodable), "wrong fingerprint"};
  }

  // Offsets: fingerprint 8; STATE num_arms after 4 int64, COMMAND after 3.
  static constexpr std::size_t kStateArms = 8 + 32, kCommandArms = 8 + 24;
  std::size_t first_dof(Channel c) const {
    const std::size_t arms = c == kState ? kStateArms : kCommandArms;
    return arms + 4 + 4 + sc_.arms.front().name.size() + 1;
  }
  std::size_t state_contacts() const {
    std::size_t at = kStateArms + 4;
    for (const auto& a : state_.arms) at += 4 + a.name.size() + 1 + 4 + 24 * a.q.size();
    return at;
  }
  std::size_t first_string(Channel c) const {
    switch (c) {
      case kState:
        return kStateArms + 4;
      case kCommand:
        return kCommandArms + 4;
      case kWaypoint:
        return 8 + 16;
      default:
        return 8 + 8 + 4 + 2 + 13 * 8 + (pick_link_ ? 4 + obstacle().arm.size() + 1 : 0);
    }
  }

  const ikinqp::obstacle_t& obstacle() const { return set_mode_ ? set_ : obstacle_; }
  // SET: num_primitives after the two strings, then each array after its count.
  std::size_t set_count_at(int array) const {
    const auto n = static_cast<std::size_t>(set_.num_primitives);
    const std::size_t sizes[] = {n, 3 * 8 * n, 4 * 8 * n};
    std::size_t at = first_string(kObstacle) + 4 + set_.arm.size() + 1 + 4 + set_.link.size() + 1;
    for (int a = 0; a < array; ++a) at += 4 + sizes[a];
    return at;
  }
  // num_primitives beyond 0 .. obstacle_set_capacity, or an array count disagreeing with it.
  Packet set_counts() {
    Bytes b = valid(kObstacle);
    const bool primitives = pick(2) == 0;
    pick_link_ = false;
    if (primitives) {
      put_i32(b, set_count_at(0),
              one_of<std::int32_t>({-1, INT_MAX, 10000000, INT_MIN, set_capacity_ + 1}));
      return {kObstacle, b, code(Refusal::kTooLarge), "SET count"};
    }
    const int array = 1 + pick(3);  // positions, orientations, sizes: 3n, 4n, 3n values
    const std::int32_t want = (array == 2 ? 4 : 3) * set_.num_primitives;
    put_i32(b, set_count_at(array), one_of<std::int32_t>({want - 1, want + 1, 0, -1, INT_MAX}));
    return {kObstacle, b, code(Refusal::kUndecodable), "SET array count"};
  }

  Packet counts(Channel c) {
    if (set_mode_) return set_counts();
    if (c == kWaypoint || c == kObstacle) return string_length(c);  // no counts in these
    Bytes b = valid(c);
    const std::int32_t n = one_of<std::int32_t>({-1, INT_MAX, 10000000, INT_MIN});
    const int field = pick(c == kState ? 3 : 2);
    const std::size_t at = field == 0   ? (c == kState ? kStateArms : kCommandArms)
                           : field == 1 ? first_dof(c)
                                        : state_contacts();
    put_i32(b, at, n);
    return {c, b, code(Refusal::kTooLarge), "count"};
  }
  Packet string_length(Channel c) {
    Bytes b = valid(c);
    pick_link_ = pick(2) == 0;
    const std::int32_t n = one_of<std::int32_t>({0, -1, -100, INT_MAX, 10000000, 200});
    put_i32(b, first_string(c), n);
    return {c, b, n < 1 ? code(Refusal::kUndecodable) : code(Refusal::kTooLarge), "string length"};
  }

  // Fragmented by LCM (more than 64 KB): still refused by size.
  Packet oversized(Channel c) {
    const std::string big(static_cast<std::size_t>(one_of({70000, 120000, 200000})), 'n');
    switch (c) {
      case kState: {
        ikinqp::state_t s = state_;
        if (pick(2) == 0) {
          s.arms[0].name = big;
        } else {
          ikinqp::contact_t k{};
          k.geom_a = "left/Bracelet_Link/0";
          k.geom_b = "world/beam";
          s.contacts.assign(1500, k);
          s.num_contacts = 1500;
        }
        return {c, encode(s), code(Refusal::kTooLarge), "oversized"};
      }
      case kCommand: {
        ikinqp::command_t m = command_;
        m.arms[0].dof = 4000;
        m.arms[0].q_ref.assign(4000, 0.0);
        m.arms[0].qd_ref = m.arms[0].qdd_ref = m.arms[0].q_ref;
        return {c, encode(m), code(Refusal::kTooLarge), "oversized"};
      }
      case kWaypoint: {
        ikinqp::waypoint_t m = waypoint_;
        m.arm = big;
        return {c, encode(m), code(Refusal::kTooLarge), "oversized"};
      }
      default: {
        if (set_mode_ && pick(2) == 0) {
          const ikinqp::obstacle_t m = far_set(set_.utime, set_capacity_ + 1 + pick(100));
          return {c, encode(m), code(Refusal::kTooLarge), "SET beyond capacity"};
        }
        ikinqp::obstacle_t m = obstacle();
        m.link = big;
        return {c, encode(m), code(Refusal::kTooLarge), "oversized"};
      }
    }
  }

  Packet non_finite(Channel c) {
    switch (c) {
      case kState: {
        ikinqp::state_t s = state_;
        (pick(2) == 0 ? s.arms[1].tau : s.arms[0].q)[3] = kNaN;
        return {c, encode(s), code(Refusal::kNonFinite), "NaN"};
      }
      case kCommand: {
        ikinqp::command_t m = command_;
        m.arms[1].qd_ref[2] = kNaN;
        return {c, encode(m), code(Refusal::kNonFinite), "NaN"};
      }
      case kWaypoint: {
        ikinqp::waypoint_t m = waypoint_;
        m.duration = kNaN;
        return {c, encode(m), code(Refusal::kNonFinite), "NaN"};
      }
      default: {
        if (set_mode_) return set_non_finite();
        ikinqp::obstacle_t m = obstacle_;
        m.size[0] = kNaN;
        return {c, encode(m), code(Refusal::kNonFinite), "NaN"};
      }
    }
  }

  // A NaN in one primitive's position, orientation or radius, or in the set's velocity.
  Packet set_non_finite() {
    ikinqp::obstacle_t m = set_;
    const auto i = static_cast<std::size_t>(pick(m.num_primitives));
    const int k = pick(4);
    if (k == 0) m.positions[3 * i + static_cast<std::size_t>(pick(3))] = kNaN;
    if (k == 1) m.orientations[4 * i + static_cast<std::size_t>(pick(4))] = kNaN;
    if (k == 2) m.sizes[3 * i] = kNaN;
    if (k == 3) m.velocity[1] = kNaN;
    return {kObstacle, encode(m), code(Refusal::kNonFinite), "SET NaN"};
  }
  // One primitive wrong, or the set: as the single obstacles' rules, plus a set nobody has.
  Packet set_semantic() {
    ikinqp::obstacle_t m = set_;
    const auto i = static_cast<std::size_t>(pick(m.num_primitives));
    const int k = pick(7);
    if (k == 0) m.orientations[4 * i] = 1.01;
    if (k == 1) m.orientations[4 * i] = 0.0;  // (0, 0, 0, 0)
    if (k == 2) m.shapes[i] = 9;
    if (k == 3) m.sizes[3 * i] = 0.0;
    if (k == 4) m.positions[3 * i] = 30.0;
    if (k == 5) m.velocity[0] = 11.0;
    if (k == 6) m.id = sc_.controller.obstacle_sets + pick(1000);
    const int want[] = {code(Refusal::kNonUnitQuaternion), code(Refusal::kNonUnitQuaternion),
                        code(Refusal::kUnknownEnum),       code(Refusal::kBadSize),
                        code(Refusal::kOutOfRange),        code(Refusal::kOutOfRange),
                        code(Refusal::kUnknownId)};
    return {kObstacle, encode(m), want[k], "SET bad field"};
  }

  Packet semantic(Channel c) {
    using O = ikinqp::obstacle_t;
    if (set_mode_) return set_semantic();
    switch (c) {
      case kState: {
        ikinqp::state_t s = state_;
        s.arms[1].name = "nobody";
        return {c, encode(s), code(Refusal::kUnknownArm), "unknown arm"};
      }
      case kCommand: {
        ikinqp::command_t m = command_;
        const int k = pick(3);
        if (k == 0) m.arms[0].q_ref[1] = 3.0;   // Actuator2: +-2.41 rad
        if (k == 1) m.arms[1].qd_ref[0] = 5.0;  // 1.3963 rad/s
        if (k == 2) m.arms[0].name = "nobody";
        const int want[] = {code(Refusal::kJointLimit), code(Refusal::kVelocityLimit),
                            code(Refusal::kUnknownArm)};
        return {c, encode(m), want[k], "beyond limits"};
      }
      case kWaypoint: {
        ikinqp::waypoint_t m = waypoint_;
        const int k = pick(3);
        if (k == 0) m.orientation[0] = 1.01;
        if (k == 1) m.duration = -1.0;
        if (k == 2) m.mode = 7;
        const int want[] = {code(Refusal::kNonUnitQuaternion), code(Refusal::kBadDuration),
                            code(Refusal::kUnknownEnum)};
        return {c, encode(m), want[k], "bad field"};
      }
      default: {
        ikinqp::obstacle_t m = obstacle_;
        const int k = pick(6);
        if (k == 0) m.size[0] = 0.0;
        if (k == 1) m.action = 9;
        if (k == 2) m.position[0] = 30.0;
        if (k == 3) m.action = O::ATTACH, m.link = "no_link";
        if (k == 4) m.action = O::MOVE;  // id nobody added: refused by both receivers
        if (k == 5) m.action = O::REMOVE, m.id = kUnusedId + 1 + pick(1000);
        const int want[] = {code(Refusal::kBadSize),    code(Refusal::kUnknownEnum),
                            code(Refusal::kOutOfRange), code(Refusal::kUnknownLink),
                            code(Refusal::kUnknownId),  code(Refusal::kUnknownId)};
        return {c, encode(m), want[k], "bad field"};
      }
    }
  }

  Packet flipped(Channel c) {
    Bytes b = valid(c);
    const int flips = 1 + pick(4);
    for (int i = 0; i < flips; ++i) {
      b[8 + static_cast<std::size_t>(pick(static_cast<int>(b.size()) - 8))] =
          static_cast<std::uint8_t>(pick(256));
    }
    return {c, b, -1, "flipped bytes"};
  }

  const ikinqp::config::Scenario& sc_;
  ikinqp::protocol::Decoder decoder_;
  std::mt19937 rng_;
  ikinqp::state_t state_{};
  ikinqp::command_t command_{};
  ikinqp::waypoint_t waypoint_{};
  ikinqp::obstacle_t obstacle_{};
  ikinqp::obstacle_t set_{};
  int set_capacity_ = 0;   // primitives per set (the scenario's)
  bool set_mode_ = false;  // this OBSTACLE packet is a SET
  bool pick_link_ = false;
};

// Queues `count` waypoints per arm (the scenario's sphere, as ikinqp-waypoints draws them).
void queue_waypoints(lcm::LCM& lcm, const ikinqp::config::Scenario& sc, int count,
                     std::int64_t utime) {
  for (std::size_t k = 0; k < sc.arms.size(); ++k) {
    ikinqp::tools::SphereSampler sampler(sc.waypoints, sc.waypoints.seed, static_cast<int>(k));
    for (int i = 0; i < count; ++i) {
      const ikinqp::tools::Pose p = sampler.next();
      ikinqp::waypoint_t w{};
      w.utime = utime;
      w.id = static_cast<std::int64_t>(100 * k) + i;
      w.arm = sc.arms[k].name;
      for (int a = 0; a < 3; ++a) w.position[a] = p.position[a];
      w.orientation[0] = p.orientation.w(), w.orientation[1] = p.orientation.x();
      w.orientation[2] = p.orientation.y(), w.orientation[3] = p.orientation.z();
      w.duration = 5.0;
      w.mode = ikinqp::waypoint_t::APPEND;
      lcm.publish(sc.lcm.waypoint_channel, &w);
    }
  }
}

// Publishes packets and keeps what each receiver must count for them.
struct Sender {
  Sender(lcm::LCM& l, const ikinqp::config::LcmConfig& c) : lcm(l), channels(c) {}
  lcm::LCM& lcm;
  const ikinqp::config::LcmConfig& channels;
  std::map<int, long> daemon, sim;  // code -> packets sent that earn it
  std::map<std::string, long> kinds;
  long sent = 0, taken = 0;  // taken: valid SETs (code kNone)

  void send(const Packet& p, int code) {
    const std::string* name[] = {&channels.state_channel, &channels.command_channel,
                                 &channels.waypoint_channel, &channels.obstacle_channel};
    lcm.publish(*name[p.channel], p.bytes.data(), static_cast<unsigned>(p.bytes.size()));
    if (code == 0) ++taken;
    if (code != 0 && daemon_reads(p.channel)) ++daemon[code];
    if (code != 0 && sim_reads(p.channel)) ++sim[code];
    ++kinds[std::string(kChannelNames[p.channel]) + " " + p.kind];
    ++sent;
  }
  void forget_counts() { daemon.clear(), sim.clear(); }
};

// The burst: every channel in turn, each packet checked first. Returns the packets that earned
// another code than they were built for (a generator or a decoder wrong).
int burst(lcm::LCM& lcm, Fuzzer& fuzz, Sender& out, int rounds) {
  int mismatches = 0;
  for (int r = 0; r < rounds; ++r) {
    for (int c = 0; c < kChannels; ++c) {
      const Packet p = fuzz.next(static_cast<Channel>(c));
      const std::optional<int> code = fuzz.expected(p);
      if (!code) continue;  // it would act: not sent
      if (p.intended >= 0 && *code != p.intended && ++mismatches <= 5) {
        std::fprintf(stderr, "fuzz_driver: %s %s: built for %s, the decoder says %s\n",
                     kChannelNames[c], p.kind,
                     ikinqp::protocol::refusal_name(static_cast<Refusal>(p.intended)),
                     ikinqp::protocol::refusal_name(static_cast<Refusal>(*code)));
      }
      out.send(p, *code);
      pause(lcm, p.bytes.size() > 60000 ? 0.01 : 0.0005);  // fragments: give the sockets time
    }
  }
  return mismatches;
}

// What the processes had done at one moment.
struct Snapshot {
  std::int64_t cycle = 0, step = 0;
  std::vector<std::int64_t> daemon, sim;  // refusal counts by code
  Memory sim_memory, daemon_memory;
  long drops = 0;
};
Snapshot snapshot(const Watch& w, int sim_pid, int daemon_pid) {
  return {w.status->cycle,    w.state->step,         w.status->refusals, w.sim_counts,
          memory_of(sim_pid), memory_of(daemon_pid), udp_drops()};
}

// Each code counted exactly as often as packets earning it were sent, short only by the drops.
void check_counts(const char* who, const std::map<int, long>& sent,
                  const std::vector<std::int64_t>& before, const std::vector<std::int64_t>& after,
                  long drops, std::vector<std::string>& failures) {
  for (int code = 1; code < ikinqp::protocol::kNumRefusals; ++code) {
    const long want = sent.count(code) ? sent.at(code) : 0;
    const auto i = static_cast<std::size_t>(code);
    const long got = static_cast<long>(after.at(i) - before.at(i));
    const char* name = ikinqp::protocol::refusal_name(static_cast<Refusal>(code));
    std::printf("fuzz_driver: %-6s %-32s sent %5ld counted %5ld\n", who, name, want, got);
    if (got > want || got < want - drops) {
      failures.push_back(std::string(who) + " counted " + std::to_string(got) + " " + name +
                         ", sent " + std::to_string(want));
    }
  }
}

// The sim says each new reason once on stderr.
void check_sim_log(const std::string& path, const ikinqp::config::LcmConfig& channels,
                   std::vector<std::string>& failures) {
  std::ifstream log(path);
  long command = 0, obstacle = 0, mirrored = 0;
  int last_size = -1;  // of set 0, as the sim's last "obstacle set 0: N primitives mirrored"
  const std::string set_line = "obstacle set 0: ";
  for (std::string line; std::getline(log, line);) {
    if (line.find("refused " + channels.command_channel) != std::string::npos) ++command;
    if (line.find("refused " + channels.obstacle_channel) != std::string::npos) ++obstacle;
    const std::size_t at = line.find(set_line);
    if (at != std::string::npos && line.find("primitives mirrored") != std::string::npos) {
      last_size = std::atoi(line.c_str() + at + set_line.size());
      mirrored += last_size > 0;
    }
  }
  std::printf(
      "fuzz_driver: sim stderr: %ld COMMAND and %ld OBSTACLE refusal lines, %ld set sizes "
      "mirrored, the last %d\n",
      command, obstacle, mirrored, last_size);
  if (command < 20 || obstacle < 20) {
    failures.push_back("the sim did not print its refusals of COMMAND and OBSTACLE");
  }
  if (mirrored < 2 || last_size != 0) {
    failures.push_back("the sim did not mirror the valid SETs and then the empty one");
  }
}

void check_memory(const char* who, const Memory& before, const Memory& after,
                  std::vector<std::string>& failures) {
  std::printf("fuzz_driver: %s VmRSS %.1f -> %.1f MB, VmHWM %.1f -> %.1f MB\n", who,
              before.rss / 1e6, after.rss / 1e6, before.hwm / 1e6, after.hwm / 1e6);
  if (after.rss - before.rss > kMaxGrowth || after.hwm - before.rss > kMaxGrowth) {
    failures.push_back(std::string(who) + " memory grew by more than 50 MB");
  }
}

// Neither process died or stalled (progress, not speed: the machine may be loaded), and the
// closed loop stayed safe.
void check_health(const Watch& w, const Snapshot& s0, const Snapshot& s1, const Snapshot& s2,
                  int sim_pid, int daemon_pid, std::vector<std::string>& failures) {
  std::printf("fuzz_driver: cycles %lld -> %lld -> %lld, sim steps %lld -> %lld -> %lld\n",
              static_cast<long long>(s0.cycle), static_cast<long long>(s1.cycle),
              static_cast<long long>(s2.cycle), static_cast<long long>(s0.step),
              static_cast<long long>(s1.step), static_cast<long long>(s2.step));
  if (kill(sim_pid, 0) != 0 || kill(daemon_pid, 0) != 0) failures.push_back("a process died");
  if (!(s1.cycle > s0.cycle + 200 && s2.cycle > s1.cycle + 100)) {
    failures.push_back("STATUS cycles stalled");
  }
  if (!(s1.step > s0.step + 200 && s2.step > s1.step + 100)) {
    failures.push_back("sim STATE stalled");
  }
  if (w.max_contact_steps != 0) {
    failures.push_back("the sim saw contact: " + std::to_string(w.max_contact_steps) + " steps");
  }
  if (!w.limit_violation.empty()) failures.push_back("joint limit: " + w.limit_violation);
  if (!w.sender_violation.empty()) failures.push_back(w.sender_violation);
}

int run(const ikinqp::config::Scenario& sc, const std::string& url, const std::string& sim_log,
        int sim_pid, int daemon_pid) {
  lcm::LCM lcm(url);
  if (!lcm.good()) return fail("LCM does not start on " + url);
  Watch w(sc);
  lcm.subscribe(sc.lcm.state_channel, &Watch::on_state, &w);
  lcm.subscribe(sc.lcm.status_channel, &Watch::on_status, &w);
  if (!spin(lcm, 20.0, [&] { return w.state && w.status && w.status->outcome == 0; })) {
    return fail("no STATE and OK STATUS within 20 s");
  }
  queue_waypoints(lcm, sc, 6, w.state->utime);
  if (!spin(lcm, 5.0, [&] { return w.max_queued > 0; })) return fail("no waypoint queued");
  pause(lcm, 0.5);  // moving

  Fuzzer fuzz(sc, *w.state);
  Sender out(lcm, sc.lcm);
  // A few of our STATE first, while the sim is heard: the daemon remembers us as a second
  // publisher and never adopts us.
  for (int i = 0; i < 5; ++i) {
    out.send(fuzz.other_sender(), code(Refusal::kOtherSender));
    pause(lcm, 0.02);
  }
  out.forget_counts();  // these are in the snapshot
  const Snapshot s0 = snapshot(w, sim_pid, daemon_pid);
  int mismatches = burst(lcm, fuzz, out, 1000);
  const Packet empty{kObstacle, encode(far_set(w.state->utime, 0)), code(Refusal::kNone),
                     "empty SET"};
  if (fuzz.expected(empty) != code(Refusal::kNone)) ++mismatches;
  out.send(empty, code(Refusal::kNone));  // last: the sim's log must end on set 0 empty
  const Snapshot s1 = snapshot(w, sim_pid, daemon_pid);
  // Let the counts settle (the receive threads drain their sockets), and the loop go on.
  spin(lcm, 5.0, [&] {
    long got = 0, want = 0;
    for (const auto& [c, n] : out.daemon) {
      got += w.status->refusals[static_cast<std::size_t>(c)] - s0.daemon[c];
      want += n;
    }
    return got >= want;
  });
  pause(lcm, 1.0);
  const Snapshot s2 = snapshot(w, sim_pid, daemon_pid);

  std::printf("fuzz_driver: %ld packets sent (%ld valid SETs); kinds:", out.sent, out.taken);
  for (const auto& [k, n] : out.kinds) std::printf(" %s %ld,", k.c_str(), n);
  std::printf("\nfuzz_driver: udp drops %ld\n", s2.drops - s0.drops);
  std::vector<std::string> failures;
  if (mismatches > 0) {
    failures.push_back(std::to_string(mismatches) + " packets earned another code than built for");
  }
  check_health(w, s0, s1, s2, sim_pid, daemon_pid, failures);
  check_counts("daemon", out.daemon, s0.daemon, s2.daemon, s2.drops - s0.drops, failures);
  if (w.sim_counted && s0.sim.size() == s2.sim.size()) {
    check_counts("sim", out.sim, s0.sim, s2.sim, s2.drops - s0.drops, failures);
  }
  check_sim_log(sim_log, sc.lcm, failures);
  check_memory("sim", s0.sim_memory, s2.sim_memory, failures);
  check_memory("daemon", s0.daemon_memory, s2.daemon_memory, failures);
  for (const std::string& f : failures) std::fprintf(stderr, "fuzz_driver: FAIL: %s\n", f.c_str());
  return failures.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: fuzz_driver SCENARIO.yaml LCM_URL SIM_STDERR_FILE\n");
    return 2;
  }
  const char* pids = std::getenv("NETNS_RUN_PIDS");
  int sim_pid = 0, daemon_pid = 0;
  if (pids == nullptr || std::sscanf(pids, "%d %d", &sim_pid, &daemon_pid) != 2) {
    return fail("NETNS_RUN_PIDS must name the sim and the daemon");
  }
  try {
    return run(ikinqp::config::load_scenario(argv[1]), argv[2], argv[3], sim_pid, daemon_pid);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}
