#include "simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ikinqp_protocol/decoder.h"

#include "mjcf_builder.h"
#include "setup_error.h"

namespace ikinqp::sim {
namespace {

std::vector<std::string> arm_names(const config::Scenario& sc) {
  std::vector<std::string> names;
  for (const config::ArmConfig& a : sc.arms) names.push_back(a.name);
  return names;
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

Simulator::Simulator(const config::Scenario& scenario, int obstacle_slots) : scenario_(scenario) {
  if (!(scenario_.sim.physics_rate > 0.0)) {
    throw SetupError(scenario_.path + ": sim.physics_rate must be > 0");
  }
  MjcfOptions plant;
  plant.obstacle_slots = obstacle_slots;
  plant.obstacle_sets = scenario_.controller.obstacle_sets;
  plant.obstacle_set_capacity = scenario_.controller.obstacle_set_capacity;
  mjcf_ = build_mjcf(scenario_, plant);
  plant_ = compile_mjcf(mjcf_, scenario_.path + " (sim plant model)");
  MjcfOptions nominal;
  nominal.plant = false;
  ModelPtr nominal_model =
      compile_mjcf(build_mjcf(scenario_, nominal), scenario_.path + " (controller model)");
  if (nominal_model->nv != plant_->nv || plant_->nq != plant_->nv) {
    throw SetupError(scenario_.path + ": plant and controller models differ in their joints");
  }
  data_ = make_data(*plant_);
  layouts_ = arm_layouts(*plant_, scenario_);

  const int nv = plant_->nv;
  ServoGains gains{std::vector<double>(nv), std::vector<double>(nv)};
  q_ref_.assign(nv, 0.0);
  qd_ref_.assign(nv, 0.0);
  qdd_ref_.assign(nv, 0.0);
  ctrl_.assign(nv, 0.0);
  v_max_.assign(nv, std::numeric_limits<double>::infinity());
  const std::vector<protocol::ArmInfo> infos = protocol::arm_infos(scenario_);
  for (std::size_t k = 0; k < layouts_.size(); ++k) {
    const ArmLayout& l = layouts_[k];
    const std::vector<double>& q0 = scenario_.arms[k].q_init;
    for (int j = 0; j < l.dofs(); ++j) {
      gains.stiffness[l.dof[j]] = scenario_.sim.servo_stiffness[static_cast<std::size_t>(j)];
      gains.damping[l.dof[j]] = scenario_.sim.servo_damping[static_cast<std::size_t>(j)];
      v_max_[l.dof[j]] = infos[k].v_max[static_cast<std::size_t>(j)];
      const double q = q0.empty() ? 0.0 : q0[j];
      data_->qpos[l.qpos[j]] = q;
      q_ref_[l.dof[j]] = q;
    }
  }
  target_q_ = q_ref_;
  target_qd_ = qd_ref_;
  target_qdd_ = qdd_ref_;
  catching_up_.assign(nv, 0);
  control_ = std::make_unique<ComputedTorque>(std::move(nominal_model), std::move(gains));
  obstacles_ = std::make_unique<ObstaclePool>(plant_.get(), data_.get(), arm_names(scenario_));
  contacts_ = std::make_unique<ContactMonitor>(*plant_, arm_names(scenario_));

  for (const ArmLayout& l : layouts_) state_.arms.push_back({l.name, {}, {}, {}});
  // Positions, velocities and collisions of the initial state; step() finishes each step so.
  mj_step1(plant_.get(), data_.get());
  update_state();
}

Simulator::~Simulator() = default;

double Simulator::timestep() const {
  return plant_->opt.timestep;
}

std::string Simulator::apply(const Command& command) {
  for (const ArmReference& r : command.arms) {
    if (r.arm < 0 || r.arm >= static_cast<int>(layouts_.size())) {
      return "unknown arm index " + std::to_string(r.arm);
    }
    const ArmLayout& l = layouts_[r.arm];
    const std::size_t n = static_cast<std::size_t>(l.dofs());
    if (r.q.size() != n || r.qd.size() != n || r.qdd.size() != n) {
      return "arm '" + l.name + "': expected " + std::to_string(n) + " joints";
    }
    if (!all_finite(r.q) || !all_finite(r.qd) || !all_finite(r.qdd)) {
      return "arm '" + l.name + "': non-finite reference";
    }
  }
  for (const ArmReference& r : command.arms) {
    const ArmLayout& l = layouts_[r.arm];
    for (int j = 0; j < l.dofs(); ++j) {
      target_q_[l.dof[j]] = r.q[j];
      target_qd_[l.dof[j]] = r.qd[j];
      target_qdd_[l.dof[j]] = r.qdd[j];
    }
  }
  steps_since_command_ = 0;
  last_command_time_ = data_->time;
  state_.command_cycle = command.cycle;
  state_.holding = false;
  return {};
}

void Simulator::step() {
  mjModel* m = plant_.get();
  mjData* d = data_.get();
  if (!state_.holding && d->time - last_command_time_ >= scenario_.sim.command_timeout) {
    // Stale command: stay at the last reference (collision-checked by the daemon), at rest.
    state_.holding = true;
    target_q_ = q_ref_;
    std::fill(target_qd_.begin(), target_qd_.end(), 0.0);
    std::fill(target_qdd_.begin(), target_qdd_.end(), 0.0);
  }
  extrapolate_target(m->opt.timestep);
  follow_target(m->opt.timestep);
  control_->compute(d->qpos, d->qvel, q_ref_, qd_ref_, qdd_ref_, ctrl_);
  for (const ArmLayout& l : layouts_) {
    for (int j = 0; j < l.dofs(); ++j) d->ctrl[l.actuator[j]] = ctrl_[l.dof[j]];
  }
  mj_step2(m, d);
  obstacles_->advance(m->opt.timestep);
  mj_step1(m, d);
  ++state_.step;
  update_state();
  if (!state_.contacts.empty()) ++state_.contact_steps;
}

double Simulator::control_period(double dt) const {
  return std::max(dt, 1.0 / scenario_.rate);
}

void Simulator::extrapolate_target(double dt) {
  // A step with no new command (one late in real time) moves the target on at its velocity, for
  // up to kLateCommandPeriods periods: the late command then lands near it, and the servo sees
  // no step. Lockstep applies a command before every step.
  const double period = control_period(dt);
  const bool late = steps_since_command_ > 0 && !state_.holding &&
                    steps_since_command_ * dt <= kLateCommandPeriods * period * (1.0 + 1e-9);
  ++steps_since_command_;
  if (!late) return;
  for (std::size_t i = 0; i < target_q_.size(); ++i) target_q_[i] += target_qd_[i] * dt;
}

void Simulator::follow_target(double dt) {
  // A command within one control period's motion of the applied reference is followed as it is.
  // One farther away (after a hold, a restart, a faulty sender, or a late one that the
  // extrapolation missed) is approached on a profile from the reference's own velocity, within
  // the URDF velocity limit and the scenario's acceleration limit, so the servo is never asked to
  // catch up faster than the arm may move, and the applied reference never steps; it is followed
  // again once near and at the command's speed.
  const double period = control_period(dt);
  const double a = scenario_.controller.acceleration_limit > 0.0
                       ? scenario_.controller.acceleration_limit
                       : kCatchUpAcceleration;
  for (std::size_t i = 0; i < q_ref_.size(); ++i) {
    const double gap = target_q_[i] - q_ref_[i];
    const double target_qd = std::clamp(target_qd_[i], -v_max_[i], v_max_[i]);
    // A catch-up also needs the command's speed before it hands over.
    const bool near =
        std::abs(gap) <= v_max_[i] * period * (1.0 + 1e-9) &&
        (catching_up_[i] == 0 || std::abs(target_qd - qd_ref_[i]) <= a * dt * (1.0 + 1e-9));
    if (near) {
      q_ref_[i] = target_q_[i];
      qd_ref_[i] = target_qd;
      qdd_ref_[i] = target_qdd_[i];
      catching_up_[i] = 0;
      continue;
    }
    // Braking curve to the moving target, capped by the velocity limit; the speed changes by
    // <= a dt.
    catching_up_[i] = 1;
    const double closing = std::copysign(std::sqrt(2.0 * a * std::abs(gap)), gap);
    const double want = std::clamp(target_qd + closing, -v_max_[i], v_max_[i]);
    const double v = qd_ref_[i] + std::clamp(want - qd_ref_[i], -a * dt, a * dt);
    qdd_ref_[i] = (v - qd_ref_[i]) / dt;
    q_ref_[i] += v * dt;
    qd_ref_[i] = v;
  }
}

void Simulator::update_state() {
  const mjData* d = data_.get();
  state_.time = d->time;
  for (std::size_t k = 0; k < layouts_.size(); ++k) {
    const ArmLayout& l = layouts_[k];
    ArmState& s = state_.arms[k];
    s.q.resize(l.dofs());
    s.qd.resize(l.dofs());
    s.tau.resize(l.dofs());
    for (int j = 0; j < l.dofs(); ++j) {
      s.q[j] = d->qpos[l.qpos[j]];
      s.qd[j] = d->qvel[l.dof[j]];
      s.tau[j] = d->actuator_force[l.actuator[j]];  // the servo's torque, effort-clamped
    }
  }
  contacts_->scan(*d, *obstacles_, state_.contacts);
}

}  // namespace ikinqp::sim
