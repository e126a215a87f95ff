// The simulated robot cell: the plant model of every arm, the joint servo (PD + computed torque)
// tracking the latest command, runtime obstacles and the contact witness. No LCM, no clock: the
// caller steps.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "arm_layout.h"
#include "computed_torque.h"
#include "contact_monitor.h"
#include "ikinqp_common/scenario.h"
#include "mujoco_model.h"
#include "obstacle_pool.h"

namespace ikinqp::sim {

struct ArmReference {
  int arm = 0;              // scenario arm index
  std::vector<double> q;    // [rad], chain order
  std::vector<double> qd;   // [rad/s]
  std::vector<double> qdd;  // [rad/s^2]
};

struct Command {
  std::int64_t cycle = -1;
  std::vector<ArmReference> arms;  // arms left out keep their previous reference
};

struct ArmState {
  std::string name;
  std::vector<double> q, qd;  // [rad], [rad/s]
  std::vector<double> tau;    // torque applied over the last step [N m]
};

struct SimState {
  double time = 0.0;  // sim time [s]
  std::int64_t step = 0;
  std::int64_t command_cycle = -1;  // cycle of the last command applied, -1 before the first
  bool holding = false;             // no command for command_timeout: holding position
  std::vector<ArmState> arms;
  std::vector<Contact> contacts;   // at the current configuration
  std::int64_t contact_steps = 0;  // steps that ended with at least one contact
};

class Simulator {
 public:
  // Builds the plant and the controller's nominal model from the scenario (arms at q_init, at
  // rest). Throws SetupError naming what and where.
  explicit Simulator(const config::Scenario& scenario, int obstacle_slots = 16);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Takes the command as the target from now on (the applied reference follows it within the
  // velocity limits); returns why it was refused (unknown arm, wrong size, non-finite value),
  // empty when taken.
  std::string apply(const Command& command);

  // One physics step of timestep() [s] under the joint servo.
  void step();

  const SimState& state() const { return state_; }
  double timestep() const;                                                  // [s]
  double command_timeout() const { return scenario_.sim.command_timeout; }  // [s]
  const config::Scenario& scenario() const { return scenario_; }
  const std::vector<ArmLayout>& arms() const { return layouts_; }
  ObstaclePool& obstacles() { return *obstacles_; }
  const mjModel& model() const { return *plant_; }
  const mjData& data() const { return *data_; }
  const std::string& mjcf() const { return mjcf_; }

 private:
  void update_state();
  double control_period(double dt) const;  // [s], at least one physics step dt
  void extrapolate_target(double dt);
  void follow_target(double dt);  // q_ref_ toward target_q_ within velocity, acceleration limits

  const config::Scenario scenario_;
  std::string mjcf_;
  ModelPtr plant_;
  DataPtr data_;
  std::vector<ArmLayout> layouts_;
  std::unique_ptr<ComputedTorque> control_;
  std::unique_ptr<ObstaclePool> obstacles_;
  std::unique_ptr<ContactMonitor> contacts_;
  std::vector<double> q_ref_, qd_ref_, qdd_ref_, ctrl_;    // applied reference, servo input
  std::vector<double> target_q_, target_qd_, target_qdd_;  // the last command, per dof
  std::vector<double> v_max_;                              // URDF velocity limits [rad/s]
  std::vector<char> catching_up_;  // per dof: approaching a far command on a profile
  // [rad/s^2] when the scenario sets no acceleration limit.
  static constexpr double kCatchUpAcceleration = 10.0;
  // Steps with no new command (one late in real time) move the target on at its velocity for up
  // to this many control periods.
  static constexpr double kLateCommandPeriods = 5.0;
  double last_command_time_ = 0.0;  // [s]
  int steps_since_command_ = 0;     // steps since the last command was applied
  SimState state_;
};

}  // namespace ikinqp::sim
