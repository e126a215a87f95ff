// The report's testable part: read an lcm-logger log, compute the paper's table row and the
// run's safety figures, write the series as CSV. No LCM network, no plotting.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <ikinqp/command_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/status_t.hpp>
#include <limits>
#include <set>
#include <string>
#include <vector>

namespace ikinqp::report {

struct Channels {
  std::string status = "IKINQP_STATUS";
  std::string state = "IKINQP_STATE";
  std::string command = "IKINQP_COMMAND";
  std::string waypoint = "IKINQP_WAYPOINT";
  std::string obstacle = "IKINQP_OBSTACLE";
};

struct Log {
  std::vector<ikinqp::status_t> statuses;
  std::vector<ikinqp::state_t> states;
  std::vector<ikinqp::command_t> commands;
  std::int64_t other_events = 0;  // channels the report does not read (WAYPOINT, ...)
  std::int64_t waypoints = 0;     // WAYPOINT events (counted, not decoded)
  std::int64_t obstacles = 0;     // OBSTACLE events
  std::int64_t undecodable = 0;   // events on our channels that failed to decode
};

// Throws std::runtime_error when the file cannot be opened.
Log read_log(const std::string& path, const Channels& channels);

// Position limits of one arm's joints, in its joint order [rad] or [m]; continuous joints have
// infinite bounds.
struct JointLimits {
  std::string arm;
  std::vector<std::string> joints;
  std::vector<double> q_min, q_max;
};

struct LimitCheck {
  std::int64_t samples = 0;     // joint values checked
  std::int64_t violations = 0;  // of them outside [q_min, q_max]
  double worst = 0.0;           // largest excess beyond a bound [rad]
  std::string worst_joint;      // "<arm>/<joint>"
};

struct Summary {
  std::int64_t statuses = 0;
  std::array<std::int64_t, 6> outcomes{};  // indexed by status_t outcome OK .. ACCELERATION_RELAXED
  std::int64_t other_outcomes = 0;

  // Over cycles that solved a QP (outcome OK, SOFTENED or HELD).
  std::int64_t solved = 0;
  double median_cycle_time = 0.0;  // [s]
  double mean_nwsr = 0.0;
  double mean_nac = 0.0;
  double min_distance = std::numeric_limits<double>::infinity();  // [m]
  std::string min_pair;
  std::int64_t min_distance_cycle = -1;

  // Joint tracking: e = COMMAND.q_ref(c) - STATE.q of the first STATE with command_cycle == c,
  // pooled over all matched cycles and joints; std with 1/N.
  std::int64_t commands = 0;
  std::int64_t matched_cycles = 0;
  std::int64_t tracking_samples = 0;
  double tracking_mean = 0.0;                                                        // [rad]
  double tracking_std = 0.0;                                                         // [rad]
  double tracking_metric() const { return std::abs(tracking_mean) + tracking_std; }  // [rad]

  // Reference jerk: second difference of qd_ref over contiguous cycles.
  double command_period = 0.0;  // median COMMAND.utime step [s]
  std::int64_t jerk_samples = 0;
  double jerk_min = 0.0, jerk_max = 0.0;  // [rad/s^3]
  // Smooth reference (issue 13): |jerk| outside cycles flagged ACCELERATION_RELAXED. The sample
  // at k spans the accelerations of cycles k and k + 1: it is left out when either is flagged.
  std::int64_t relaxed_cycles = 0;
  std::int64_t smooth_jerk_samples = 0;
  double smooth_jerk_p999 = 0.0, smooth_jerk_max = 0.0;  // [rad/s^3]

  bool limits_known = false;
  LimitCheck measured_limits;   // STATE.q
  LimitCheck reference_limits;  // COMMAND.q_ref

  std::int64_t states = 0;
  std::int64_t contact_steps = 0;  // STATE.contact_steps of the last STATE
  std::int64_t states_with_contacts = 0;
  std::set<std::string> contact_pairs;                                    // "<geom_a>|<geom_b>"
  double min_contact_distance = std::numeric_limits<double>::infinity();  // [m]

  // Waypoint outcomes: each end of a segment (a step of STATUS.waypoint_ends[arm]) counted
  // by STATUS.waypoint_outcome, WAYPOINT_NONE .. WAYPOINT_BLOCKED; ends between logged STATUS are
  // unseen.
  std::array<std::int64_t, 4> waypoint_outcomes{};
  std::int64_t waypoint_outcomes_unseen = 0;
  std::int64_t cycles_inside_buffer = 0;  // STATUS with a pair below d_buff (climbing out)

  std::int64_t deadline_misses = 0;  // last STATUS (the daemon counts since start)
  std::int64_t rejected_inputs = 0;  // last STATUS
  std::string last_rejection;
};

// What the log lacks: messages lost by the logger (or before it started), by channel.
struct Gaps {
  std::int64_t status_missing = 0, status_gaps = 0;    // STATUS.updates not logged
  std::int64_t command_missing = 0, command_gaps = 0;  // COMMAND cycles not logged
  std::int64_t state_missing = 0, state_gaps = 0;      // STATE steps not logged, per sender
  // Inputs the daemon received (STATUS.*_seq) beyond those the log holds.
  std::int64_t state_unlogged = 0, waypoint_unlogged = 0, obstacle_unlogged = 0;
  bool complete() const {
    return status_missing + command_missing + state_missing + state_unlogged + waypoint_unlogged +
               obstacle_unlogged ==
           0;
  }
};
Gaps find_gaps(const Log& log);
// One line: "log complete: ..." or "LOG INCOMPLETE: ..." with the counts.
std::string describe_gaps(const Gaps& g);

Summary summarize(const Log& log, const std::vector<JointLimits>& limits);
// The waypoint-outcome part of summarize().
void count_waypoint_outcomes(const Log& log, Summary& s);

// The paper's table header and this run's row (markdown).
std::string table_header();
std::string table_row(const std::string& scenario, const Summary& s);
// Everything else, plain text, saying what was measured over how many cycles.
std::string describe(const Summary& s);

// Writes cycles.csv, joints.csv, jerk.csv and ee_tracking.csv into dir (which must exist);
// returns the paths written. Throws std::runtime_error when a file cannot be written.
std::vector<std::string> write_csvs(const Log& log, const Summary& s, const std::string& dir);

}  // namespace ikinqp::report
