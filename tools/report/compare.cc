#include "compare.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>

namespace ikinqp::report {

namespace {

// First COMMAND of each cycle (a resend repeats it).
std::map<std::int64_t, const ikinqp::command_t*> by_cycle(const Log& log) {
  std::map<std::int64_t, const ikinqp::command_t*> m;
  for (const ikinqp::command_t& c : log.commands) m.emplace(c.cycle, &c);
  return m;
}

struct CycleDiff {
  bool bits_differ = false;
  double max_q = 0.0;  // [rad]
  std::size_t arm = 0;
  int joint = -1;
};

CycleDiff diff(const ikinqp::command_t& x, const ikinqp::command_t& y) {
  CycleDiff d;
  if (x.arms.size() != y.arms.size()) return {true, INFINITY, 0, -1};
  for (std::size_t k = 0; k < x.arms.size(); ++k) {
    const ikinqp::arm_command_t &p = x.arms[k], &q = y.arms[k];
    if (p.dof != q.dof) return {true, INFINITY, k, -1};
    d.bits_differ =
        d.bits_differ || p.q_ref != q.q_ref || p.qd_ref != q.qd_ref || p.qdd_ref != q.qdd_ref;
    for (int j = 0; j < p.dof; ++j) {
      const double e =
          std::abs(p.q_ref[static_cast<std::size_t>(j)] - q.q_ref[static_cast<std::size_t>(j)]);
      if (e > d.max_q) d = {d.bits_differ, e, k, j};
    }
  }
  return d;
}

}  // namespace

Comparison compare(const Log& a, const Log& b) {
  Comparison c;
  c.a = summarize(a, {});
  c.b = summarize(b, {});
  const auto ca = by_cycle(a), cb = by_cycle(b);
  for (const auto& [cycle, x] : ca) {
    const auto y = cb.find(cycle);
    if (y == cb.end()) continue;
    ++c.common_cycles;
    const CycleDiff d = diff(*x, *y->second);
    if (!d.bits_differ) continue;
    ++c.differing_cycles;
    if (c.first_diff < 0) c.first_diff = cycle;
    if (d.max_q > c.max_q_diff || c.max_cycle < 0) {
      c.max_q_diff = d.max_q;
      c.max_cycle = cycle;
      c.max_arm = d.arm < x->arms.size() ? x->arms[d.arm].name : "?";
      c.max_joint = d.joint;
    }
  }
  return c;
}

std::string describe(const Comparison& c, const std::string& name_a, const std::string& name_b) {
  std::ostringstream o;
  o << std::setprecision(6);
  o << "compare: A = " << name_a << ", B = " << name_b << "\n";
  o << "COMMAND cycles in both: " << c.common_cycles << ", differing: " << c.differing_cycles
    << "\n";
  if (c.first_diff < 0) {
    o << "first differing cycle: none (every common COMMAND bit-identical)\n";
  } else {
    o << "first differing cycle: " << c.first_diff << "\n";
    o << "largest joint difference: " << c.max_q_diff << " rad at cycle " << c.max_cycle << ", arm "
      << c.max_arm << ", joint " << c.max_joint << " (index from 0)\n";
  }
  const char* names[] = {"OK", "SOFTENED", "HELD", "STALE", "NO_STATE", "ACCELERATION_RELAXED"};
  o << "outcome                     A          B\n";
  for (std::size_t k = 0; k < c.a.outcomes.size(); ++k) {
    o << std::left << std::setw(22) << names[k] << std::right << std::setw(11) << c.a.outcomes[k]
      << std::setw(11) << c.b.outcomes[k] << "\n";
  }
  o << "min distance [m]      " << std::setw(11) << c.a.min_distance << std::setw(11)
    << c.b.min_distance << "   (" << c.a.min_pair << " / " << c.b.min_pair << ")\n";
  return o.str();
}

std::string write_compare_csv(const Log& a, const Log& b, const std::string& dir) {
  const std::string path = dir + "/compare.csv";
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << std::setprecision(10) << "cycle,time_s,max_q_ref_diff_rad\n";
  const auto ca = by_cycle(a), cb = by_cycle(b);
  std::int64_t t0 = ca.empty() ? 0 : ca.begin()->second->utime;
  for (const auto& [cycle, x] : ca) {
    const auto y = cb.find(cycle);
    if (y == cb.end()) continue;
    f << cycle << ',' << 1e-6 * static_cast<double>(x->utime - t0) << ','
      << diff(*x, *y->second).max_q << '\n';
  }
  return path;
}

}  // namespace ikinqp::report
