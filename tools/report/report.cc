#include "report.h"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

namespace ikinqp::report {

namespace {

template <typename Message>
bool decode_into(const lcm::LogEvent& e, std::vector<Message>& out) {
  Message m;
  if (m.decode(e.data, 0, e.datalen) != e.datalen) return false;
  out.push_back(std::move(m));
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t n = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n), v.end());
  if (v.size() % 2 == 1) return v[n];
  const double upper = v[n];
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n)));
}

bool solved(const ikinqp::status_t& s) {
  return s.outcome == ikinqp::status_t::OK || s.outcome == ikinqp::status_t::SOFTENED ||
         s.outcome == ikinqp::status_t::HELD || s.outcome == ikinqp::status_t::ACCELERATION_RELAXED;
}

const JointLimits* limits_of(const std::vector<JointLimits>& limits, const std::string& arm) {
  for (const JointLimits& l : limits) {
    if (l.arm == arm) return &l;
  }
  return nullptr;
}

void check(LimitCheck& c, const JointLimits& l, const std::vector<double>& q) {
  const std::size_t n = std::min(q.size(), l.q_min.size());
  for (std::size_t j = 0; j < n; ++j) {
    ++c.samples;
    const double excess = std::max(l.q_min[j] - q[j], q[j] - l.q_max[j]);
    if (excess <= 0.0) continue;
    ++c.violations;
    if (excess > c.worst) {
      c.worst = excess;
      c.worst_joint = l.arm + "/" + (j < l.joints.size() ? l.joints[j] : std::to_string(j));
    }
  }
}

const ikinqp::arm_state_t* arm_named(const ikinqp::state_t& s, const std::string& name) {
  for (const ikinqp::arm_state_t& a : s.arms) {
    if (a.name == name) return &a;
  }
  return nullptr;
}

// First STATE for each command cycle: the measurement right after that reference was applied.
std::unordered_map<std::int64_t, std::size_t> state_by_cycle(const Log& log) {
  std::unordered_map<std::int64_t, std::size_t> index;
  for (std::size_t i = 0; i < log.states.size(); ++i) {
    if (log.states[i].command_cycle >= 0) index.emplace(log.states[i].command_cycle, i);
  }
  return index;
}

// Contiguous cycles k-1, k, k+1 give a jerk sample at k for every joint.
template <typename Visit>
void for_each_jerk(const Log& log, double dt, Visit visit) {
  const std::vector<ikinqp::command_t>& c = log.commands;
  for (std::size_t k = 1; k + 1 < c.size(); ++k) {
    if (c[k - 1].cycle + 1 != c[k].cycle || c[k].cycle + 1 != c[k + 1].cycle) continue;
    if (c[k - 1].arms.size() != c[k].arms.size() || c[k].arms.size() != c[k + 1].arms.size()) {
      continue;
    }
    for (std::size_t a = 0; a < c[k].arms.size(); ++a) {
      const auto& p = c[k - 1].arms[a].qd_ref;
      const auto& m = c[k].arms[a].qd_ref;
      const auto& n = c[k + 1].arms[a].qd_ref;
      const std::size_t dof = std::min({p.size(), m.size(), n.size()});
      for (std::size_t j = 0; j < dof; ++j) visit(k, a, j, (n[j] - 2.0 * m[j] + p[j]) / (dt * dt));
    }
  }
}

// Summary's smooth_jerk_* and relaxed_cycles from the COMMAND series and the STATUS outcomes.
void smooth_jerk(const Log& log, Summary& s) {
  std::unordered_set<std::int64_t> relaxed;
  for (const ikinqp::status_t& st : log.statuses) {
    if (st.outcome == ikinqp::status_t::ACCELERATION_RELAXED) relaxed.insert(st.cycle);
  }
  s.relaxed_cycles = static_cast<std::int64_t>(relaxed.size());
  std::vector<double> jerks;
  for_each_jerk(log, s.command_period, [&](std::size_t k, std::size_t, std::size_t, double j) {
    const std::int64_t c = log.commands[k].cycle;
    if (relaxed.count(c) == 0 && relaxed.count(c + 1) == 0) jerks.push_back(std::abs(j));
  });
  s.smooth_jerk_samples = static_cast<std::int64_t>(jerks.size());
  if (jerks.empty()) return;
  const auto rank = static_cast<std::ptrdiff_t>(0.999 * static_cast<double>(jerks.size() - 1));
  std::nth_element(jerks.begin(), jerks.begin() + rank, jerks.end());
  s.smooth_jerk_p999 = jerks[static_cast<std::size_t>(rank)];
  s.smooth_jerk_max = *std::max_element(jerks.begin(), jerks.end());
}

std::string fixed(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

std::ofstream open_csv(const std::string& path, std::vector<std::string>& written) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << std::setprecision(10);
  written.push_back(path);
  return f;
}

// Column names "<arm>_j<i>" from the first COMMAND: the layout of every per-joint CSV.
std::vector<std::pair<std::string, int>> joint_columns(const Log& log) {
  std::vector<std::pair<std::string, int>> cols;
  if (log.commands.empty()) return cols;
  for (const ikinqp::arm_command_t& a : log.commands.front().arms) cols.emplace_back(a.name, a.dof);
  return cols;
}

}  // namespace

Log read_log(const std::string& path, const Channels& channels) {
  lcm::LogFile file(path, "r");
  if (!file.good()) throw std::runtime_error("cannot open log " + path);
  Log log;
  while (const lcm::LogEvent* e = file.readNextEvent()) {
    bool ok = true;
    if (e->channel == channels.status) {
      ok = decode_into(*e, log.statuses);
    } else if (e->channel == channels.state) {
      ok = decode_into(*e, log.states);
    } else if (e->channel == channels.command) {
      ok = decode_into(*e, log.commands);
    } else {
      ++log.other_events;
      if (e->channel == channels.waypoint) ++log.waypoints;
      if (e->channel == channels.obstacle) ++log.obstacles;
    }
    if (!ok) ++log.undecodable;
  }
  return log;
}

void count_waypoint_outcomes(const Log& log, Summary& s) {
  std::vector<std::int64_t> seen;  // per arm: STATUS.outcomes of the previous STATUS
  for (const ikinqp::status_t& st : log.statuses) {
    if (st.pairs_inside_buffer > 0) ++s.cycles_inside_buffer;
    const auto arms = static_cast<std::size_t>(std::max(0, st.num_arms));
    if (seen.size() != arms) seen.assign(arms, 0);
    for (std::size_t i = 0; i < arms && i < st.waypoint_ends.size(); ++i) {
      const std::int64_t ended = st.waypoint_ends[i] - seen[i];
      seen[i] = st.waypoint_ends[i];
      if (ended <= 0) continue;
      // An int8 code: a negative one (a corrupt log) wraps above every valid one.
      const auto o = static_cast<std::size_t>(static_cast<std::uint8_t>(st.waypoint_outcome[i]));
      if (o < s.waypoint_outcomes.size()) ++s.waypoint_outcomes[o];
      s.waypoint_outcomes_unseen += ended - 1;  // only the newest is in this STATUS
    }
  }
}

namespace {

// Outcome counts; over the cycles that solved a QP, CPU time, nWSR, NAC and the min distance.
void summarize_statuses(const Log& log, Summary& s) {
  s.statuses = static_cast<std::int64_t>(log.statuses.size());
  std::vector<double> cycle_times;
  double nwsr = 0.0, nac = 0.0;
  for (const ikinqp::status_t& st : log.statuses) {
    if (st.outcome >= 0 && st.outcome < static_cast<int>(s.outcomes.size())) {
      ++s.outcomes[static_cast<std::size_t>(static_cast<unsigned char>(st.outcome))];
    } else {
      ++s.other_outcomes;
    }
    if (!solved(st)) continue;
    cycle_times.push_back(st.cycle_time);
    nwsr += st.nwsr;
    nac += st.nac;
    if (st.pairs_checked > 0 && st.min_distance < s.min_distance) {
      s.min_distance = st.min_distance;
      s.min_pair = st.min_pair;
      s.min_distance_cycle = st.cycle;
    }
  }
  s.solved = static_cast<std::int64_t>(cycle_times.size());
  if (s.solved > 0) {
    s.median_cycle_time = median(cycle_times);
    s.mean_nwsr = nwsr / static_cast<double>(s.solved);
    s.mean_nac = nac / static_cast<double>(s.solved);
  }
  if (!log.statuses.empty()) {
    s.deadline_misses = log.statuses.back().deadline_misses;
    s.rejected_inputs = log.statuses.back().rejected_inputs;
    s.last_rejection = log.statuses.back().last_rejection;
  }
}

// Tracking, pooled: sum and sum of squares are plenty accurate at mrad over 1e5 samples.
void summarize_tracking(const Log& log, Summary& s) {
  const auto index = state_by_cycle(log);
  s.commands = static_cast<std::int64_t>(log.commands.size());
  double sum = 0.0, sum_sq = 0.0;
  for (const ikinqp::command_t& c : log.commands) {
    const auto it = index.find(c.cycle);
    if (it == index.end()) continue;
    const ikinqp::state_t& st = log.states[it->second];
    bool any = false;
    for (const ikinqp::arm_command_t& a : c.arms) {
      const ikinqp::arm_state_t* m = arm_named(st, a.name);
      if (m == nullptr) continue;
      const std::size_t dof = std::min(a.q_ref.size(), m->q.size());
      for (std::size_t j = 0; j < dof; ++j) {
        const double e = a.q_ref[j] - m->q[j];
        sum += e;
        sum_sq += e * e;
        ++s.tracking_samples;
        any = true;
      }
    }
    if (any) ++s.matched_cycles;
  }
  if (s.tracking_samples > 0) {
    const double n = static_cast<double>(s.tracking_samples);
    s.tracking_mean = sum / n;
    s.tracking_std = std::sqrt(std::max(0.0, sum_sq / n - s.tracking_mean * s.tracking_mean));
  }
}

// The median COMMAND step, and the reference jerk over it.
void summarize_jerk(const Log& log, Summary& s) {
  std::vector<double> steps;
  for (std::size_t k = 1; k < log.commands.size(); ++k) {
    const double dt = 1e-6 * static_cast<double>(log.commands[k].utime - log.commands[k - 1].utime);
    if (dt > 0.0) steps.push_back(dt);
  }
  s.command_period = median(steps);
  if (s.command_period <= 0.0) return;
  for_each_jerk(log, s.command_period, [&](std::size_t, std::size_t, std::size_t, double j) {
    s.jerk_min = s.jerk_samples == 0 ? j : std::min(s.jerk_min, j);
    s.jerk_max = s.jerk_samples == 0 ? j : std::max(s.jerk_max, j);
    ++s.jerk_samples;
  });
  smooth_jerk(log, s);
}

// Measured q (STATE) and reference q_ref (COMMAND) against the URDF limits.
void check_limits(const Log& log, const std::vector<JointLimits>& limits, Summary& s) {
  s.limits_known = !limits.empty();
  for (const ikinqp::state_t& st : log.states) {
    for (const ikinqp::arm_state_t& a : st.arms) {
      if (const JointLimits* l = limits_of(limits, a.name)) check(s.measured_limits, *l, a.q);
    }
  }
  for (const ikinqp::command_t& c : log.commands) {
    for (const ikinqp::arm_command_t& a : c.arms) {
      if (const JointLimits* l = limits_of(limits, a.name)) check(s.reference_limits, *l, a.q_ref);
    }
  }
}

// The sim's contacts, as STATE reports them.
void summarize_contacts(const Log& log, Summary& s) {
  s.states = static_cast<std::int64_t>(log.states.size());
  for (const ikinqp::state_t& st : log.states) {
    if (st.num_contacts > 0) ++s.states_with_contacts;
    for (const ikinqp::contact_t& c : st.contacts) {
      s.contact_pairs.insert(c.geom_a + "|" + c.geom_b);
      s.min_contact_distance = std::min(s.min_contact_distance, c.distance);
    }
  }
  if (!log.states.empty()) s.contact_steps = log.states.back().contact_steps;
}

}  // namespace

Summary summarize(const Log& log, const std::vector<JointLimits>& limits) {
  Summary s;
  count_waypoint_outcomes(log, s);
  summarize_statuses(log, s);
  summarize_tracking(log, s);
  summarize_jerk(log, s);
  check_limits(log, limits, s);
  summarize_contacts(log, s);
  return s;
}

std::string table_header() {
  return "| scenario | cycles | median CPU (ms) | mean nWSR | mean NAC | tracking (mrad) |\n"
         "|---|---|---|---|---|---|\n";
}

std::string table_row(const std::string& scenario, const Summary& s) {
  return "| " + scenario + " | " + std::to_string(s.solved) + " | " +
         fixed(1e3 * s.median_cycle_time, 3) + " | " + fixed(s.mean_nwsr, 2) + " | " +
         fixed(s.mean_nac, 2) + " | " + fixed(1e3 * s.tracking_metric(), 2) + " |\n";
}

std::string describe(const Summary& s) {
  std::ostringstream o;
  const auto& n = s.outcomes;
  o << "cycles: " << s.statuses << " STATUS messages: OK " << n[0] << ", SOFTENED " << n[1]
    << ", HELD " << n[2] << ", STALE " << n[3] << ", NO_STATE " << n[4] << ", ACCELERATION_RELAXED "
    << n[5];
  if (s.other_outcomes > 0) o << ", unknown outcome " << s.other_outcomes;
  o << "\n  CPU time (STATUS.cycle_time), nWSR, NAC, min distance: over the " << s.solved
    << " cycles that solved a QP (OK, ACCELERATION_RELAXED, SOFTENED, HELD)\n";
  const auto& w = s.waypoint_outcomes;
  o << "waypoint outcomes: REACHED " << w[1] << ", UNREACHABLE " << w[2] << ", BLOCKED " << w[3];
  if (s.waypoint_outcomes_unseen > 0) o << ", between logged STATUS " << s.waypoint_outcomes_unseen;
  o << "; cycles with a pair inside d_buff (climbing out) " << s.cycles_inside_buffer << "\n";
  const std::int64_t ended = w[1] + w[2] + w[3];
  if (ended > 0) {
    o << "reach rate: " << fixed(static_cast<double>(w[1]) / static_cast<double>(ended), 3)
      << " (REACHED of the " << ended << " waypoints whose segment ended)\n";
  }
  o << "tracking: q_ref(cycle c) - q(first STATE with command_cycle c), " << s.matched_cycles
    << " of " << s.commands << " COMMAND cycles matched, " << s.tracking_samples
    << " joint samples: mean " << fixed(1e3 * s.tracking_mean, 3) << " mrad, std "
    << fixed(1e3 * s.tracking_std, 3) << " mrad, |mean| + std "
    << fixed(1e3 * s.tracking_metric(), 3) << " mrad\n";
  if (s.min_pair.empty()) {
    o << "min distance: no cycle checked a pair\n";
  } else {
    o << "min distance: " << fixed(1e3 * s.min_distance, 2) << " mm (" << s.min_pair
      << ") at cycle " << s.min_distance_cycle << "\n";
  }
  o << "reference jerk (2nd difference of qd_ref at " << fixed(1e3 * s.command_period, 3) << " ms, "
    << s.jerk_samples << " samples): min " << fixed(s.jerk_min, 2) << ", max "
    << fixed(s.jerk_max, 2) << " rad/s^3\n";
  o << "reference |jerk| outside relaxed cycles (" << s.smooth_jerk_samples << " samples; "
    << s.relaxed_cycles << " cycles ACCELERATION_RELAXED): p99.9 " << fixed(s.smooth_jerk_p999, 2)
    << ", max " << fixed(s.smooth_jerk_max, 2) << " rad/s^3\n";
  if (!s.limits_known) {
    o << "joint limits: not checked (no --config)\n";
  } else {
    for (const auto& [what, c] : {std::pair{"measured q", &s.measured_limits},
                                  std::pair{"reference q_ref", &s.reference_limits}}) {
      o << "joint limits, " << what << ": " << c->violations << " of " << c->samples
        << " joint samples outside the URDF limits";
      if (c->violations > 0)
        o << ", worst " << fixed(1e3 * c->worst, 3) << " mrad (" << c->worst_joint << ")";
      o << "\n";
    }
  }
  o << "sim contacts: " << s.contact_steps << " contact steps (last of " << s.states << " STATE), "
    << s.states_with_contacts << " STATE messages with contacts";
  if (!s.contact_pairs.empty()) {
    o << ", deepest " << fixed(1e3 * s.min_contact_distance, 3) << " mm, pairs:";
    for (const std::string& p : s.contact_pairs) o << " " << p;
  }
  o << "\n";
  o << "deadline misses: " << s.deadline_misses << "; rejected inputs: " << s.rejected_inputs;
  if (!s.last_rejection.empty()) o << " (last: " << s.last_rejection << ")";
  o << "\n";
  return o.str();
}

namespace {

using JointColumns = std::vector<std::pair<std::string, int>>;  // (arm, dof), from joint_columns()

// One row per STATUS.
void write_cycles_csv(const Log& log, const std::string& dir, std::vector<std::string>& written) {
  std::ofstream f = open_csv(dir + "/cycles.csv", written);
  f << "cycle,utime_us,outcome,qp_status,build_time_ms,solve_time_ms,cycle_time_ms,nwsr,nac,"
       "pairs_checked,collision_rows,min_distance_m,min_pair,deadline_misses,rejected_inputs\n";
  for (const ikinqp::status_t& st : log.statuses) {
    f << st.cycle << ',' << st.utime << ',' << int{st.outcome} << ',' << int{st.qp_status} << ','
      << 1e3 * st.build_time << ',' << 1e3 * st.solve_time << ',' << 1e3 * st.cycle_time << ','
      << st.nwsr << ',' << st.nac << ',' << st.pairs_checked << ',' << st.collision_rows << ','
      << st.min_distance << ',' << st.min_pair << ',' << st.deadline_misses << ','
      << st.rejected_inputs << '\n';
  }
}

// "cycle,t_s", then "<arm>_j<i>_<suffix>" for every joint and suffix.
void write_joint_header(std::ofstream& f, const JointColumns& cols,
                        const std::vector<std::string>& suffixes) {
  f << "cycle,t_s";
  for (const auto& [arm, dof] : cols) {
    for (int j = 0; j < dof; ++j) {
      for (const std::string& x : suffixes) f << ',' << arm << "_j" << j + 1 << '_' << x;
    }
  }
  f << '\n';
}

// COMMAND time since the first COMMAND [s].
double t_of(const Log& log, const ikinqp::command_t& c) {
  const double t0 = log.commands.empty() ? 0.0 : 1e-6 * static_cast<double>(log.commands[0].utime);
  return 1e-6 * static_cast<double>(c.utime) - t0;
}

// One joints.csv row: q_ref of c and q of its STATE (st, may be null); empty where missing.
void write_joint_row(std::ofstream& f, const Log& log, const JointColumns& cols,
                     const ikinqp::command_t& c, const ikinqp::state_t* st) {
  f << c.cycle << ',' << t_of(log, c);
  for (const auto& [arm, dof] : cols) {
    const ikinqp::arm_command_t* a = nullptr;
    for (const ikinqp::arm_command_t& x : c.arms) {
      if (x.name == arm) a = &x;
    }
    const ikinqp::arm_state_t* m = st == nullptr ? nullptr : arm_named(*st, arm);
    for (std::size_t j = 0; j < static_cast<std::size_t>(dof); ++j) {
      f << ',';
      if (a != nullptr && j < a->q_ref.size()) f << a->q_ref[j];
      f << ',';
      if (m != nullptr && j < m->q.size()) f << m->q[j];
    }
  }
  f << '\n';
}

void write_joints_csv(const Log& log, const JointColumns& cols, const std::string& dir,
                      std::vector<std::string>& written) {
  std::ofstream f = open_csv(dir + "/joints.csv", written);
  write_joint_header(f, cols, {"q_ref_rad", "q_meas_rad"});
  const auto index = state_by_cycle(log);
  for (const ikinqp::command_t& c : log.commands) {
    const auto it = index.find(c.cycle);
    write_joint_row(f, log, cols, c, it == index.end() ? nullptr : &log.states[it->second]);
  }
}

void write_jerk_csv(const Log& log, const Summary& s, const JointColumns& cols,
                    const std::string& dir, std::vector<std::string>& written) {
  std::ofstream f = open_csv(dir + "/jerk.csv", written);
  write_joint_header(f, cols, {"jerk_rad_s3"});
  if (s.command_period <= 0.0) return;
  std::size_t row = SIZE_MAX;
  for_each_jerk(log, s.command_period, [&](std::size_t k, std::size_t, std::size_t, double j) {
    if (k != row) {
      if (row != SIZE_MAX) f << '\n';
      row = k;
      f << log.commands[k].cycle << ',' << t_of(log, log.commands[k]);
    }
    f << ',' << j;
  });
  if (row != SIZE_MAX) f << '\n';
}

// Rows: the cycles that solved a QP; columns: an error pair per arm of the last STATUS.
void write_ee_tracking_csv(const Log& log, const JointColumns& cols, const std::string& dir,
                           std::vector<std::string>& written) {
  std::ofstream f = open_csv(dir + "/ee_tracking.csv", written);
  f << "cycle,utime_us";
  std::size_t arms = log.statuses.empty() ? 0 : log.statuses.back().tracking_position_error.size();
  for (std::size_t a = 0; a < arms; ++a) {
    const std::string name = a < cols.size() ? cols[a].first : "arm" + std::to_string(a + 1);
    f << ',' << name << "_position_error_m," << name << "_orientation_error_rad";
  }
  f << '\n';
  for (const ikinqp::status_t& st : log.statuses) {
    if (!solved(st) || st.tracking_position_error.size() != arms) continue;
    f << st.cycle << ',' << st.utime;
    for (std::size_t a = 0; a < arms; ++a) {
      f << ',' << st.tracking_position_error[a] << ',' << st.tracking_orientation_error[a];
    }
    f << '\n';
  }
}

}  // namespace

std::vector<std::string> write_csvs(const Log& log, const Summary& s, const std::string& dir) {
  std::vector<std::string> written;
  write_cycles_csv(log, dir, written);
  const JointColumns cols = joint_columns(log);
  write_joints_csv(log, cols, dir, written);
  write_jerk_csv(log, s, cols, dir, written);
  write_ee_tracking_csv(log, cols, dir, written);
  return written;
}

}  // namespace ikinqp::report
