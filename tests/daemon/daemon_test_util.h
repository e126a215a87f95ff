// Helpers of the in-process daemon tests (memq://): messages as the receive thread gets them.
#pragma once

#include <cstdint>
#include <ikinqp/state_t.hpp>
#include <vector>

#include "ikinqp_common/scenario.h"
#include "options.h"

namespace ikinqp::daemon::testing {

template <typename Message>
std::vector<std::uint8_t> encode(const Message& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

// The daemon in lockstep on memq:// (in process, no network).
inline Options memq_lockstep(const config::Scenario& sc) {
  Options o;
  o.config = sc.path;
  o.lockstep = true;
  o.lcm_url = "memq://";
  return o;
}

// A STATE of one arm at rest at its q_init, step 0, no contacts.
inline ikinqp::state_t resting_state(const config::ArmConfig& arm) {
  ikinqp::state_t state;
  state.utime = 0;
  state.step = 0;
  state.command_cycle = -1;
  state.num_arms = 1;
  state.arms.resize(1);
  state.arms[0].name = arm.name;
  state.arms[0].dof = static_cast<int>(arm.q_init.size());
  state.arms[0].q = arm.q_init;
  state.arms[0].qd.assign(arm.q_init.size(), 0.0);
  state.arms[0].tau.assign(arm.q_init.size(), 0.0);
  state.num_contacts = 0;
  state.contact_steps = 0;
  state.sender = 1;
  state.num_refusal_codes = 0;
  state.holding = false;
  return state;
}

}  // namespace ikinqp::daemon::testing
