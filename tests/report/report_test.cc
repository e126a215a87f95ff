// ikinqp-report on a synthetic log with known values: the library's numbers and the tool's output
// against hand-computed ones.
#include <gtest/gtest.h>
#include <unistd.h>
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "compare.h"
#include "report.h"

namespace {

namespace fs = std::filesystem;
using ikinqp::command_t;
using ikinqp::state_t;
using ikinqp::status_t;

class LogWriter {
 public:
  explicit LogWriter(const std::string& path) : file_(path, "w") {}
  bool good() const { return file_.good(); }

  void raw(const std::string& channel, std::vector<std::uint8_t> bytes) {
    lcm::LogEvent e{0, ++time_us_, channel, static_cast<std::int32_t>(bytes.size()), bytes.data()};
    ASSERT_EQ(file_.writeEvent(&e), 0);
  }
  template <typename Message>
  void write(const std::string& channel, const Message& m) {
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(m.getEncodedSize()));
    ASSERT_EQ(m.encode(bytes.data(), 0, static_cast<int>(bytes.size())),
              static_cast<int>(bytes.size()));
    raw(channel, std::move(bytes));
  }

 private:
  lcm::LogFile file_;
  std::int64_t time_us_ = 0;  // [us]
};

status_t status(std::int64_t cycle, std::int8_t outcome, double cycle_time_ms, int nwsr, int nac,
                double min_distance, int pairs) {
  status_t s;
  s.utime = 1000 * cycle;
  s.cycle = cycle;
  s.outcome = outcome;
  s.cycle_time = 1e-3 * cycle_time_ms;
  s.nwsr = nwsr;
  s.nac = nac;
  s.min_distance = min_distance;
  s.min_pair = "pair" + std::to_string(cycle);
  s.pairs_checked = pairs;
  s.deadline_misses = cycle / 2;
  s.rejected_inputs = cycle == 4 ? 1 : 0;
  s.last_rejection = cycle == 4 ? "bad waypoint" : "";
  s.num_arms = 1;
  s.tracking_position_error = {0.001 * static_cast<double>(cycle)};
  s.tracking_orientation_error = {0.0};
  s.waypoints_queued = {1};
  s.num_refusal_codes = 0;
  s.state_sender = 1;
  s.tracking_deviation = 0.0;
  s.resyncs = 0;
  s.obstacle_jumps = 0;
  s.updates = cycle;
  s.state_seq = s.state_hash = s.waypoint_seq = s.waypoint_hash = 0;
  s.obstacle_seq = s.obstacle_hash = 0;
  s.state_step = cycle;
  s.num_time_caps = 0;
  s.waypoint_id = {0};
  s.waypoint_progress = {0.0};
  s.goal_search = {std::int8_t{status_t::GOAL_NONE}};
  s.joint_leg = {0};
  s.inside_buffer = {0};
  s.waypoint_ends = {0};
  s.ended_id = {0};
  s.waypoint_outcome = {std::int8_t{status_t::WAYPOINT_NONE}};
  s.ended_distance = {0.0};
  s.ended_pair = {""};
  s.pairs_inside_buffer = 0;
  return s;
}

// q_ref(c) = (0.1 c, -0.1 c) [rad]; qd_ref joint 1 = (c - 1)^2 (constant 2nd difference).
command_t command(std::int64_t cycle) {
  command_t c;
  c.utime = 1000 * cycle;  // 1 ms period
  c.cycle = cycle;
  c.state_step = cycle - 1;
  c.num_arms = 1;
  c.arms.resize(1);
  ikinqp::arm_command_t& a = c.arms[0];
  a.name = "arm";
  a.dof = 2;
  const double k = static_cast<double>(cycle);
  a.q_ref = {0.1 * k, -0.1 * k};
  a.qd_ref = {(k - 1.0) * (k - 1.0), 0.0};
  a.qdd_ref = {0.0, 0.0};
  return c;
}

state_t state(std::int64_t command_cycle, std::vector<double> q, std::int64_t contact_steps = 0) {
  state_t s;
  s.utime = 1000 * command_cycle + 500;
  s.step = command_cycle + 1;
  s.command_cycle = command_cycle;
  s.num_arms = 1;
  s.arms.resize(1);
  s.arms[0].name = "arm";
  s.arms[0].dof = 2;
  s.arms[0].qd = {0.0, 0.0};
  s.arms[0].tau = {0.0, 0.0};
  s.arms[0].q = std::move(q);
  s.num_contacts = 0;
  s.contact_steps = contact_steps;
  s.holding = false;
  s.sender = 1;
  s.num_refusal_codes = 0;
  return s;
}

// State right after cycle c with tracking error e (q = q_ref - e).
state_t tracked(std::int64_t c, double e1, double e2) {
  const double k = static_cast<double>(c);
  return state(c, {0.1 * k - e1, -0.1 * k - e2});
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ikinqp_report_test_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    log_ = (dir_ / "run.lcmlog").string();
    LogWriter w(log_);
    ASSERT_TRUE(w.good());
    w.write("IKINQP_STATE", state(-1, {0.0, 0.0}));
    w.write("IKINQP_STATUS", status(0, status_t::NO_STATE, 0.1, 0, 0, -1.0, 0));
    // Solved cycles: times 1, 3, 2, 10 ms; nWSR 10, 20, 30, 4; NAC 1, 2, 6, 3.
    w.write("IKINQP_STATUS", status(1, status_t::OK, 1.0, 10, 1, 0.05, 3));
    w.write("IKINQP_COMMAND", command(1));
    w.write("IKINQP_STATE", tracked(1, 1e-3, 2e-3));
    w.write("IKINQP_STATUS", status(2, status_t::OK, 3.0, 20, 2, 0.03, 3));
    w.write("IKINQP_COMMAND", command(2));
    w.write("IKINQP_STATE", tracked(2, 3e-3, -2e-3));
    w.raw("IKINQP_WAYPOINT", {1, 2, 3});
    w.write("IKINQP_STATUS", status(3, status_t::OK, 2.0, 30, 6, 0.04, 3));
    w.write("IKINQP_COMMAND", command(3));
    w.write("IKINQP_STATE", tracked(3, 0.0, 0.0));
    w.write("IKINQP_STATE", tracked(3, 0.05, 0.05));  // not the first for cycle 3: ignored
    w.raw("IKINQP_STATUS", {0xde, 0xad});             // truncated
    // No pair checked: its min_distance does not count. No STATE answers cycle 4.
    w.write("IKINQP_STATUS", status(4, status_t::SOFTENED, 10.0, 4, 3, 0.01, 0));
    w.write("IKINQP_COMMAND", command(4));
    state_t last = state(5, {1.2, 0.0}, 7);  // joint 1 beyond its 1 rad limit
    last.num_contacts = 1;
    last.contacts.resize(1);
    last.contacts[0].geom_a = "arm/link";
    last.contacts[0].geom_b = "world/floor";
    last.contacts[0].distance = -0.001;
    w.write("IKINQP_STATE", last);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  std::string log_;
};

// Pooled errors of the matched cycles 1..3 [rad].
const std::vector<double> kErrors = {1e-3, 2e-3, 3e-3, -2e-3, 0.0, 0.0};

TEST_F(ReportTest, ReadsEveryEventByChannel) {
  const ikinqp::report::Log log = ikinqp::report::read_log(log_, {});
  EXPECT_EQ(log.statuses.size(), 5u);
  EXPECT_EQ(log.commands.size(), 4u);
  EXPECT_EQ(log.states.size(), 6u);
  EXPECT_EQ(log.other_events, 1);
  EXPECT_EQ(log.undecodable, 1);
}

TEST_F(ReportTest, SummaryMatchesHandComputedValues) {
  const ikinqp::report::Log log = ikinqp::report::read_log(log_, {});
  const ikinqp::report::Summary s =
      ikinqp::report::summarize(log, {{"arm", {"j1", "j2"}, {-1.0, -1.0}, {1.0, 0.15}}});
  EXPECT_EQ(s.statuses, 5);
  EXPECT_EQ(s.outcomes[status_t::OK], 3);
  EXPECT_EQ(s.outcomes[status_t::SOFTENED], 1);
  EXPECT_EQ(s.outcomes[status_t::NO_STATE], 1);
  EXPECT_EQ(s.solved, 4);
  EXPECT_NEAR(s.median_cycle_time, 2.5e-3, 1e-15);  // (2 + 3) / 2 ms
  EXPECT_DOUBLE_EQ(s.mean_nwsr, 16.0);              // 64 / 4
  EXPECT_DOUBLE_EQ(s.mean_nac, 3.0);                // 12 / 4
  EXPECT_DOUBLE_EQ(s.min_distance, 0.03);
  EXPECT_EQ(s.min_pair, "pair2");
  EXPECT_EQ(s.min_distance_cycle, 2);

  EXPECT_EQ(s.commands, 4);
  EXPECT_EQ(s.matched_cycles, 3);
  EXPECT_EQ(s.tracking_samples, 6);
  const double mean = 4e-3 / 6.0;
  const double var = 18e-6 / 6.0 - mean * mean;  // sum of squares 1 + 4 + 9 + 4 mrad^2
  EXPECT_NEAR(s.tracking_mean, mean, 1e-15);
  EXPECT_NEAR(s.tracking_std, std::sqrt(var), 1e-12);
  EXPECT_NEAR(s.tracking_metric(), 2.2653e-3, 1e-7);  // 0.6667 + 1.5986 mrad
  double check = 0.0;
  for (double e : kErrors) check += (e - mean) * (e - mean);
  EXPECT_NEAR(s.tracking_std, std::sqrt(check / 6.0), 1e-12);

  EXPECT_NEAR(s.command_period, 1e-3, 1e-12);
  EXPECT_EQ(s.jerk_samples, 4);  // cycles 2 and 3, two joints
  EXPECT_NEAR(s.jerk_min, 0.0, 1e-6);
  EXPECT_NEAR(s.jerk_max, 2e6, 1e-3);  // 2 rad/s per (1 ms)^2

  EXPECT_EQ(s.measured_limits.samples, 12);
  EXPECT_EQ(s.measured_limits.violations, 1);
  EXPECT_NEAR(s.measured_limits.worst, 0.2, 1e-12);
  EXPECT_EQ(s.measured_limits.worst_joint, "arm/j1");
  EXPECT_EQ(s.reference_limits.samples, 8);
  EXPECT_EQ(s.reference_limits.violations, 0);

  EXPECT_EQ(s.contact_steps, 7);
  EXPECT_EQ(s.states_with_contacts, 1);
  EXPECT_EQ(s.contact_pairs.count("arm/link|world/floor"), 1u);
  EXPECT_DOUBLE_EQ(s.min_contact_distance, -0.001);
  EXPECT_EQ(s.deadline_misses, 2);
  EXPECT_EQ(s.rejected_inputs, 1);
  EXPECT_EQ(s.last_rejection, "bad waypoint");
}

TEST_F(ReportTest, ToolPrintsTheRowAndWritesTheSeries) {
  const fs::path out = dir_ / "out";
  const std::string cmd = std::string(IKINQP_REPORT_EXE) + " '" + log_ +
                          "' --scenario synthetic --no-plots --out '" + out.string() + "' > '" +
                          (dir_ / "stdout.txt").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream row(out / "row.md");
  std::string line;
  std::getline(row, line);
  EXPECT_EQ(line, "| synthetic | 4 | 2.500 | 16.00 | 3.00 | 2.27 |");

  const auto lines = [&](const char* name) {
    std::ifstream f(out / name);
    int n = 0;
    for (std::string l; std::getline(f, l);) ++n;
    return n;
  };
  EXPECT_EQ(lines("cycles.csv"), 1 + 5);
  EXPECT_EQ(lines("joints.csv"), 1 + 4);
  EXPECT_EQ(lines("jerk.csv"), 1 + 2);
  EXPECT_EQ(lines("ee_tracking.csv"), 1 + 4);
  std::ifstream joints(out / "joints.csv");
  std::getline(joints, line);
  EXPECT_EQ(line,
            "cycle,t_s,arm_j1_q_ref_rad,arm_j1_q_meas_rad,arm_j2_q_ref_rad,arm_j2_q_meas_rad");
  std::getline(joints, line);
  EXPECT_EQ(line, "1,0,0.1,0.099,-0.1,-0.102");

  std::ifstream text(dir_ / "stdout.txt");
  std::stringstream all;
  all << text.rdbuf();
  EXPECT_NE(all.str().find("3 of 4 COMMAND cycles matched, 6 joint samples"), std::string::npos)
      << all.str();
}

}  // namespace

// Each end of a segment is counted once, by its outcome, however many STATUS repeat it; ends
// that happened between two logged STATUS are counted apart.
TEST(Report, CountsEachWaypointOutcomeOnce) {
  ikinqp::report::Log log;
  const std::int8_t sequence[][2] = {
      {0, status_t::WAYPOINT_NONE},        {1, status_t::WAYPOINT_REACHED},
      {1, status_t::WAYPOINT_REACHED},     {2, status_t::WAYPOINT_BLOCKED},
      {4, status_t::WAYPOINT_UNREACHABLE}, {4, status_t::WAYPOINT_UNREACHABLE}};
  std::int64_t cycle = 0;
  for (const auto& [ended, outcome] : sequence) {
    status_t s = status(++cycle, status_t::OK, 0.1, 0, 0, 0.1, 1);
    s.waypoint_ends = {ended};
    s.waypoint_outcome = {outcome};
    s.pairs_inside_buffer = cycle <= 2 ? 1 : 0;
    log.statuses.push_back(s);
  }
  ikinqp::report::Summary sum;
  ikinqp::report::count_waypoint_outcomes(log, sum);
  EXPECT_EQ(sum.waypoint_outcomes[status_t::WAYPOINT_REACHED], 1);
  EXPECT_EQ(sum.waypoint_outcomes[status_t::WAYPOINT_BLOCKED], 1);
  EXPECT_EQ(sum.waypoint_outcomes[status_t::WAYPOINT_UNREACHABLE], 1);
  EXPECT_EQ(sum.waypoint_outcomes_unseen, 1);  // the end between cycles 4 and 5
  EXPECT_EQ(sum.cycles_inside_buffer, 2);
  const std::string text = ikinqp::report::describe(sum);
  EXPECT_NE(text.find("REACHED 1, UNREACHABLE 1, BLOCKED 1"), std::string::npos) << text;
}

// The first lines of the report say what the logger lost, by channel.
TEST(Gaps, CountsMissingUpdatesCyclesAndInputs) {
  ikinqp::report::Log log;
  for (std::int64_t c : {1, 2}) {
    log.statuses.push_back(status(c, status_t::OK, 0.01, 0, 0, 0.1, 1));
    log.commands.push_back(command(c));
  }
  log.statuses.back().waypoint_seq = 3;
  EXPECT_TRUE(ikinqp::report::find_gaps(log).complete());  // no STATE: inputs not judged
  for (std::int64_t c : {5, 6}) {
    log.statuses.push_back(status(c, status_t::OK, 0.01, 0, 0, 0.1, 1));
    log.commands.push_back(command(c));
  }
  log.statuses.back().waypoint_seq = 3;
  log.states.resize(1);
  log.waypoints = 1;
  const ikinqp::report::Gaps g = ikinqp::report::find_gaps(log);
  EXPECT_EQ(g.status_missing, 2);
  EXPECT_EQ(g.status_gaps, 1);
  EXPECT_EQ(g.command_missing, 2);
  EXPECT_EQ(g.waypoint_unlogged, 2);
  EXPECT_NE(ikinqp::report::describe_gaps(g).find("LOG INCOMPLETE"), std::string::npos);
}

// --compare: the first cycle whose COMMAND differs in any bit, the largest joint difference.
TEST(Compare, NamesTheFirstDifferingCycleAndTheLargestJointDifference) {
  ikinqp::report::Log a, b;
  for (std::int64_t c = 1; c <= 6; ++c) {
    a.commands.push_back(command(c));
    b.commands.push_back(command(c));
    a.statuses.push_back(status(c, status_t::OK, 0.01, 0, 0, 0.1, 1));
    b.statuses.push_back(
        status(c, c == 5 ? status_t::ACCELERATION_RELAXED : status_t::OK, 0.01, 0, 0, 0.05, 1));
  }
  EXPECT_EQ(ikinqp::report::compare(a, a).first_diff, -1);
  b.commands[2].arms[0].qdd_ref[1] = 1e-300;  // cycle 3: bits only
  b.commands[4].arms[0].q_ref[1] += 0.25;     // cycle 5: the largest, joint 1
  const ikinqp::report::Comparison c = ikinqp::report::compare(a, b);
  EXPECT_EQ(c.common_cycles, 6);
  EXPECT_EQ(c.differing_cycles, 2);
  EXPECT_EQ(c.first_diff, 3);
  EXPECT_EQ(c.max_cycle, 5);
  EXPECT_EQ(c.max_arm, "arm");
  EXPECT_EQ(c.max_joint, 1);
  EXPECT_NEAR(c.max_q_diff, 0.25, 1e-12);
  EXPECT_EQ(c.b.outcomes[status_t::ACCELERATION_RELAXED], 1);
  const std::string text = ikinqp::report::describe(c, "A", "B");
  EXPECT_NE(text.find("first differing cycle: 3"), std::string::npos) << text;
}
