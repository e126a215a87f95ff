// What restart_driver needs besides its checks: child processes it starts and kills itself, a
// monitor of STATE, COMMAND and STATUS as any LCM listener sees them, a scenario copy with another
// q_init, and a fake STATE publisher.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <ikinqp/command_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/status_t.hpp>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ikinqp_common/scenario.h"

namespace restart {

using Clock = std::chrono::steady_clock;

// A process started with fork/exec. It dies with the driver (PR_SET_PDEATHSIG), so a driver
// killed by netns-run's timeout leaves nothing running in the namespace.
class Child {
 public:
  Child(std::string name, std::vector<std::string> argv);
  ~Child();
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  void kill9();  // SIGKILL, reaped
  // SIGTERM, SIGKILL after 3 s; false (with why) when it had ended on its own with an error.
  bool stop(std::string& why);
  bool exited();  // ended (reaped) already
  pid_t pid() const { return pid_; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
};

// One STATE sender as the monitor heard it.
struct Stream {
  std::int64_t sender = 0;
  std::int64_t states = 0;
  std::int64_t first_step = -1, last_step = -1;
  Clock::time_point first_seen;
  std::vector<double> first_q;  // all arms, scenario order
  std::vector<double> q;        // by step (dof per step); filled only where heard
  std::vector<char> heard;      // by step
  std::vector<float> speed;     // by step: max |qd| / v_max over the joints
  double worst_speed = 0.0;     // max |qd| / v_max
  int worst_joint = -1;
  std::int64_t worst_step = -1;
  double worst_lag = 0.0;           // there: |q_ref - q| of that joint, newest COMMAND [rad]
  std::int64_t worst_relaxed = -1;  // there: STATUS since an ACCELERATION_RELAXED one, -1: none
  double max_speed = 0.0;           // max |qd| of the newest STATE [rad/s]
  std::int64_t contact_steps = 0;
  std::int32_t max_contacts = 0;
  std::int64_t hold_step = -1;      // first step with holding, -1: never
  std::int64_t command_cycle = -1;  // newest command_cycle
  std::int64_t command_step = -1;   // step at which command_cycle last changed
  bool holding = false;             // newest STATE's

  const double* q_at(std::int64_t step) const;                      // nullptr when not heard
  double worst_speed_in(std::int64_t from, std::int64_t to) const;  // steps [from, to]
};

// A jump of q_ref between two successive COMMANDs beyond v_max dt (cycles apart).
struct Jump {
  std::int64_t cycle = 0;
  int joint = 0;
  double ratio = 0.0;  // |dq| / (v_max dt cycles)
  // max |q_ref - q| to the STATE the COMMAND names (nearest over the senders), NaN if not heard
  double to_measured = 0.0;
};

class Monitor {
 public:
  // v_max: joint velocity limits of all arms, scenario order [rad/s]; the daemon cycles at sc.rate.
  Monitor(lcm::LCM& lcm, const ikinqp::config::Scenario& sc, std::vector<double> v_max);

  // Handles LCM until done() holds (true) or `seconds` pass (false).
  bool spin(double seconds, const std::function<bool()>& done = {});

  std::map<std::int64_t, Stream> streams;  // by sender
  std::int64_t fake_sender = 0;            // not logged by step (its steps are not the sim's)
  std::int64_t fake_states = 0;
  std::optional<ikinqp::state_t> state;  // newest of any sender but the fake
  std::optional<ikinqp::status_t> status;
  std::optional<ikinqp::command_t> command;
  std::int64_t statuses = 0, commands = 0;
  std::int64_t outcomes[8] = {};
  std::int64_t stale_commands = 0;  // COMMANDs of a cycle whose STATUS said STALE_STATE
  std::function<void(const ikinqp::command_t&)> on_command;  // per COMMAND, after logging
  std::function<void(const ikinqp::status_t&)> on_status;

  // Jumps: every one, and whether a resync explains it (STATUS.resyncs grew at that cycle).
  std::vector<Jump> unexplained_jumps();
  double worst_step_ratio() const { return worst_ratio_; }  // over all COMMAND pairs
  // Jumps a resync explains (settled by unexplained_jumps()).
  const std::vector<Jump>& resync_jumps() const { return resync_jumps_; }
  int daemon_epochs() const { return epochs_; }          // COMMAND cycle went back
  double worst_qd_ref() const { return worst_qd_ref_; }  // max |qd_ref| / v_max, all COMMANDs
  // q_ref (or qd_ref) of all arms in scenario order.
  std::vector<double> flat(const ikinqp::command_t& c, bool velocity = false) const;

  // Appends every STATE, COMMAND and STATUS to DIR/{states,commands,statuses}.csv (debugging).
  void trace_to(const std::string& dir);

  int dof() const { return dof_; }
  const std::vector<double>& v_max() const { return v_max_; }
  const Stream* stream(std::int64_t sender) const;

 private:
  void handle_state(const lcm::ReceiveBuffer*, const std::string&, const ikinqp::state_t* m);
  void handle_status(const lcm::ReceiveBuffer*, const std::string&, const ikinqp::status_t* m);
  void handle_command(const lcm::ReceiveBuffer*, const std::string&, const ikinqp::command_t* m);
  void log_state(Stream& s, const ikinqp::state_t& m);
  void check_step(const ikinqp::command_t& m);
  double to_measured(const std::vector<double>& q_ref, std::int64_t step) const;

  void trace_state(const ikinqp::state_t& m);
  void trace_command(const ikinqp::command_t& m);

  lcm::LCM& lcm_;
  std::FILE* trace_[3] = {nullptr, nullptr, nullptr};
  const ikinqp::config::Scenario& sc_;
  std::vector<double> v_max_;
  double dt_;
  int dof_ = 0;
  std::vector<int> offset_;  // per scenario arm
  bool have_last_ = false;
  std::int64_t last_cycle_ = 0;
  std::vector<double> last_q_;
  void settle_jumps();  // moves the epoch's jumps no resync explains to unexplained_

  std::vector<Jump> jumps_;  // this epoch's
  std::vector<Jump> unexplained_;
  std::vector<Jump> resync_jumps_;
  std::map<std::int64_t, std::int64_t> resyncs_at_;  // STATUS cycle -> resyncs (this epoch)
  double worst_ratio_ = 0.0;
  std::int64_t relaxed_at_ = -1;
  std::int64_t stale_cycle_ = -1;  // cycle of the newest STATUS while it says STALE_STATE  //
                                   // STATUS count at the newest ACCELERATION_RELAXED one
  double worst_qd_ref_ = 0.0;
  int epochs_ = 1;
};

// Joint velocity limits of every arm of the scenario from its URDF, scenario order [rad/s].
std::vector<double> urdf_velocity_limits(const ikinqp::config::Scenario& sc);

// A folder under /tmp, removed with what is in it (files and symlinks, no subfolders).
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Writes DIR/NAME: the scenario at `path` with every arm's q_init replaced, next to symlinks of
// the other entries of its folder (the relative paths in it resolve as in the original).
std::string write_scenario_copy(const std::string& path, const std::string& dir,
                                const std::vector<std::vector<double>>& q_init);

// Publishes STATE as sender `sender` at `rate` Hz until SIGTERM: every arm at q_init + offset,
// at rest, steps from `first_step`. Returns the exit status.
int run_fake_state(const ikinqp::config::Scenario& sc, const std::string& url, std::int64_t sender,
                   const std::vector<double>& offset, double rate, std::int64_t first_step);

}  // namespace restart
