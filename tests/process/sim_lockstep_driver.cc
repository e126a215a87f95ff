// Process test driver: plays the daemon against `ikinqp-sim --lockstep` over real LCM (run inside
// netns-run). Each STATE is answered by a COMMAND holding q_init, computed "from" that STATE;
// the next STATE must be one step later and name that command's cycle.
#include <ikinqp/command_t.hpp>
#include <ikinqp/state_t.hpp>
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "ikinqp_common/scenario.h"

namespace {

struct Driver {
  ikinqp::config::Scenario sc;
  lcm::LCM* lcm = nullptr;
  int cycles = 0;
  std::int64_t cycle = 0;
  std::int64_t expected_step = 0;
  int failures = 0;
  double worst = 0.0;  // joint error [rad]

  void on_state(const lcm::ReceiveBuffer*, const std::string&, const ikinqp::state_t* s) {
    if (s->step < expected_step) return;  // a re-publication of a state already answered
    if (s->step != expected_step || (s->step > 0 && s->command_cycle != cycle - 1)) {
      std::fprintf(stderr,
                   "driver: STATE step %lld command_cycle %lld, expected step %lld cycle "
                   "%lld\n",
                   static_cast<long long>(s->step), static_cast<long long>(s->command_cycle),
                   static_cast<long long>(expected_step), static_cast<long long>(cycle - 1));
      ++failures;
    }
    if (s->num_arms != static_cast<int>(sc.arms.size())) ++failures;
    for (int k = 0; k < s->num_arms && k < static_cast<int>(sc.arms.size()); ++k) {
      for (int j = 0; j < s->arms[k].dof; ++j) {
        worst = std::max(worst, std::abs(s->arms[k].q[j] - sc.arms[k].q_init[j]));
      }
    }
    ikinqp::command_t c{};
    c.utime = s->utime;
    c.cycle = cycle++;
    c.state_step = s->step;
    c.num_arms = static_cast<std::int32_t>(sc.arms.size());
    for (const auto& a : sc.arms) {
      ikinqp::arm_command_t ac{};
      ac.name = a.name;
      ac.dof = static_cast<std::int32_t>(a.q_init.size());
      ac.q_ref = a.q_init;
      ac.qd_ref.assign(a.q_init.size(), 0.0);
      ac.qdd_ref.assign(a.q_init.size(), 0.0);
      c.arms.push_back(ac);
    }
    expected_step = s->step + 1;
    ++cycles;
    lcm->publish(sc.lcm.command_channel, &c);
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: sim_lockstep_driver SCENARIO.yaml LCM_URL CYCLES\n");
    return 2;
  }
  Driver d;
  d.sc = ikinqp::config::load_scenario(argv[1]);
  lcm::LCM lcm(argv[2]);
  if (!lcm.good()) return 2;
  d.lcm = &lcm;
  const int want = std::atoi(argv[3]);
  lcm.subscribe(d.sc.lcm.state_channel, &Driver::on_state, &d);
  // The sim may start after us: it re-publishes its STATE every 0.1 s while it waits.
  int idle_ms = 0;
  while (d.cycles <= want && idle_ms < 10000) {
    const int r = lcm.handleTimeout(100);
    idle_ms = r > 0 ? 0 : idle_ms + 100;
  }
  std::printf("driver: %d cycles answered, %d mismatches, worst joint error %.4f mrad\n",
              d.cycles - 1, d.failures, 1e3 * d.worst);
  return d.cycles > want && d.failures == 0 && d.worst < 1e-3 ? 0 : 1;
}
