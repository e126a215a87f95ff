// Reads the lcm-logger log of a lockstep run in which `ikinqp-obstacles stream` sent an obstacle
// set while the arms followed waypoints, and checks what every listener saw:
//   - the OBSTACLE SETs of set SET were sent, each of N primitives;
//   - the daemon's STATUS named a pair of a set primitive as its nearest pair in some cycles (the
//     set's pairs were seen), and it refused no input;
//   - the sim's STATE reported no contact at all (its contacts are the independent witness).
// usage: obstacle_set_check LOG CONFIG SET N
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/status_t.hpp>
#include <string>

#include "ikinqp_common/scenario.h"
#include "log_event.h"

namespace {

using ikinqp::testing::decode;

struct Seen {
  long sets = 0, wrong_size = 0;       // OBSTACLE SETs of the set
  long statuses = 0, set_nearest = 0;  // STATUS; those whose nearest pair is a set primitive
  int max_rows = 0;                    // collision rows in those
  double set_distance = 1e9;           // nearest a set primitive came [m]
  double nearest = 1e9;                // nearest any pair came [m]
  std::string nearest_pair;
  std::int64_t rejected = 0;  // last STATUS rejected_inputs
  std::string last_rejection;
  long states = 0, contacts = 0;
  std::string first_contact;
};

Seen read(const std::string& log, const ikinqp::config::Scenario& sc, int set, int n) {
  lcm::LogFile file(log, "r");
  if (!file.good()) throw std::runtime_error("cannot open " + log);
  const std::string name = "obstacle_set/" + std::to_string(set) + "#";
  Seen s;
  while (const lcm::LogEvent* e = file.readNextEvent()) {
    ikinqp::obstacle_t obstacle{};
    ikinqp::status_t status;
    ikinqp::state_t state;
    if (e->channel == sc.lcm.obstacle_channel && decode(*e, obstacle) &&
        obstacle.action == ikinqp::obstacle_t::SET && obstacle.id == set) {
      ++s.sets;
      if (obstacle.num_primitives != n) ++s.wrong_size;
    } else if (e->channel == sc.lcm.status_channel && decode(*e, status)) {
      ++s.statuses;
      if (status.min_distance < s.nearest) {
        s.nearest = status.min_distance;
        s.nearest_pair = status.min_pair;
      }
      if (status.min_pair.find(name) != std::string::npos) {
        ++s.set_nearest;
        s.max_rows = std::max(s.max_rows, status.collision_rows);
        s.set_distance = std::min(s.set_distance, status.min_distance);
      }
      s.rejected = status.rejected_inputs;
      s.last_rejection = status.last_rejection;
    } else if (e->channel == sc.lcm.state_channel && decode(*e, state)) {
      ++s.states;
      s.contacts += state.num_contacts;
      if (state.num_contacts > 0 && s.first_contact.empty()) {
        s.first_contact = state.contacts[0].geom_a + "|" + state.contacts[0].geom_b + " at step " +
                          std::to_string(state.step);
      }
    }
  }
  return s;
}

int fail(const std::string& why) {
  std::fprintf(stderr, "obstacle_set_check: FAIL: %s\n", why.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: obstacle_set_check LOG CONFIG SET N\n");
    return 2;
  }
  try {
    const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(argv[2]);
    const int set = std::atoi(argv[3]);
    const int n = std::atoi(argv[4]);
    const Seen s = read(argv[1], sc, set, n);
    std::printf(
        "obstacle_set_check: %ld SETs of %d primitives, %ld STATUS (%ld with a set primitive the "
        "nearest pair, nearest %.4f m, up to %d rows), %ld STATE with %ld contacts, %lld inputs "
        "refused\n",
        s.sets, n, s.statuses, s.set_nearest, s.set_distance, s.max_rows, s.states, s.contacts,
        static_cast<long long>(s.rejected));
    std::printf("obstacle_set_check: the nearest pair of the run: %s at %.4f m\n",
                s.nearest_pair.c_str(), s.nearest);
    if (s.sets == 0) return fail("no OBSTACLE SET in the log");
    if (s.wrong_size > 0) return fail(std::to_string(s.wrong_size) + " SETs of another size");
    if (s.set_nearest == 0) return fail("no STATUS names a set primitive as its nearest pair");
    if (s.rejected != 0) return fail("the daemon refused inputs: " + s.last_rejection);
    if (s.contacts != 0) return fail("the sim reports contacts, the first " + s.first_contact);
    return 0;
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}
