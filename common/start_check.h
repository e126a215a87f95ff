// The checks of a scenario that need the arms' kinematics (private to ikinqp_common).
//
// They run inside load_scenario, so the daemon, the sim and the tools refuse the same file with
// the same line. They use ikinqp_geom only (URDF chains, the collision world): the sim links no
// QP solver or controller for them, and the loader needed ikinqp_geom anyway for the joint count.
#pragma once

#include <console_bridge/console.h>

#include <string>

#include "ikinqp_common/scenario.h"

namespace ikinqp::config {

// Each arm: the chain root_link..tip_link has 1..kMaxArmDof joints with names of at most
// kMaxNameLength bytes; q_init (and q_posture) has one value per joint, within the joint limits
// (continuous joints within limits::kMaxContinuousAngle). Then no candidate pair of the
// controller (arm-arm and arm-environment, less parent-child and excluded pairs) penetrates at
// q_init (closer than controller.d_buff is allowed: the controller climbs out of the buffer).
// Throws ConfigError naming the key, the joint (name, value, limits) or the pair (the controller's
// pair name, distance).
void check_arms(const Scenario& scenario);

// While alive, what urdfdom logs (console_bridge) is kept instead of printed, so that a refusal
// stays one line on stderr. Not nested: console_bridge restores one previous handler.
class UrdfLogCapture : public console_bridge::OutputHandler {
 public:
  UrdfLogCapture();
  ~UrdfLogCapture() override;
  UrdfLogCapture(const UrdfLogCapture&) = delete;
  UrdfLogCapture& operator=(const UrdfLogCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* file,
           int line) override;
  const std::string& first_error() const { return first_error_; }  // on one line

 private:
  std::string first_error_;
};

}  // namespace ikinqp::config
