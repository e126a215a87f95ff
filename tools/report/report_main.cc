// ikinqp-report: the paper's table row and the run's safety figures from an lcm-logger log;
// CSV series and PNG figures (scripts/report_plots.py) into --out.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "compare.h"
#include "ikinqp/kinematics.h"
#include "ikinqp_common/scenario.h"
#include "report.h"
#include "run_command.h"

namespace {

namespace fs = std::filesystem;
namespace report = ikinqp::report;

constexpr const char* kUsage =
    "usage: ikinqp-report LOGFILE [--scenario NAME] [--out DIR] [--config SCENARIO.yaml]\n"
    "                     [--no-plots]\n"
    "       ikinqp-report --compare A.lcmlog B.lcmlog [--out DIR] [--config ...] [--no-plots]\n"
    "  LOGFILE     an lcm-logger log of STATUS, STATE and COMMAND\n"
    "  --compare   two runs cycle by cycle: first differing COMMAND, largest joint difference,\n"
    "              outcomes and min distances side by side, compare.csv and compare.png\n"
    "  --scenario  name in the table row (default: the config's name, else the log's stem)\n"
    "  --out DIR   CSV series, summary.txt, row.md and PNG figures (default: LOGFILE.report)\n"
    "  --config    scenario file: channel names and the URDF joint limits to check\n"
    "  --no-plots  CSV only\n"
    "  Figures need python3 with matplotlib (IKINQP_PYTHON, python3, /usr/bin/python3 tried).\n";

struct Options {
  std::string log;
  std::string scenario;
  std::string out;
  std::string config;
  std::string compare;  // B of --compare (A is log)
  bool plots = true;
};

std::optional<Options> parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--scenario" && has_value) {
      o.scenario = argv[++i];
    } else if (a == "--out" && has_value) {
      o.out = argv[++i];
    } else if (a == "--config" && has_value) {
      o.config = argv[++i];
    } else if (a == "--compare" && i + 2 < argc) {
      o.log = argv[++i];
      o.compare = argv[++i];
    } else if (a == "--no-plots") {
      o.plots = false;
    } else if (!a.starts_with("-") && o.log.empty()) {
      o.log = a;
    } else {
      std::fprintf(stderr, "ikinqp-report: unexpected argument '%s'\n", a.c_str());
      return std::nullopt;
    }
  }
  if (o.log.empty()) return std::nullopt;
  if (o.out.empty()) o.out = o.log + (o.compare.empty() ? ".report" : ".compare");
  return o;
}

std::vector<report::JointLimits> limits_of(const ikinqp::config::Scenario& sc) {
  std::vector<report::JointLimits> out;
  for (const ikinqp::config::ArmConfig& arm : sc.arms) {
    const ikinqp::ArmModel m =
        ikinqp::ArmModel::from_urdf(arm.urdf_xml, arm.root_link, arm.tip_link, arm.base);
    report::JointLimits l{arm.name, {}, {}, {}};
    for (int j = 0; j < m.dof(); ++j) {
      l.joints.push_back(m.joint(j).name);
      l.q_min.push_back(m.q_min()[j]);
      l.q_max.push_back(m.q_max()[j]);
    }
    out.push_back(std::move(l));
  }
  return out;
}

// Installed: <bindir>/IKINQP_PLOTS_FROM_BINDIR from this executable (so a moved prefix works);
// otherwise (the build tree) the sources' copy.
std::string plots_script() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path() / IKINQP_PLOTS_FROM_BINDIR;
    if (fs::is_regular_file(installed, ec)) return installed.lexically_normal().string();
  }
  return IKINQP_SOURCE_DIR "/scripts/report_plots.py";
}

// The script exits 3 when its interpreter lacks matplotlib: then the next interpreter is tried.
std::string make_plots(const std::string& dir) {
  const std::string script = plots_script();
  std::vector<std::string> pythons;
  if (const char* p = std::getenv("IKINQP_PYTHON")) pythons.emplace_back(p);
  pythons.emplace_back("python3");
  pythons.emplace_back("/usr/bin/python3");
  for (const std::string& py : pythons) {
    const int rc = ikinqp::tools::run_command({py, script, dir});
    if (rc == 0) return "figures: PNG in " + dir + " (" + py + " " + script + ")";
    if (rc != 3 && rc != -1 && rc != 127)
      return "figures: " + script + " failed (exit " + std::to_string(rc) + ")";
  }
  return "figures: none (no python3 with matplotlib found; install python3-matplotlib)";
}

int run_compare(const Options& o, const report::Log& a, const report::Log& b) {
  fs::create_directories(o.out);
  const report::Comparison c = report::compare(a, b);
  std::string text = report::describe_gaps(report::find_gaps(a));
  text += report::describe_gaps(report::find_gaps(b));
  text += report::describe(c, o.log, o.compare);
  std::ofstream(o.out + "/compare.txt") << text;
  std::fputs(text.c_str(), stdout);
  std::printf("CSV: %s\n", report::write_compare_csv(a, b, o.out).c_str());
  std::printf("%s\n", o.plots ? make_plots(o.out).c_str() : "figures: skipped (--no-plots)");
  return c.common_cycles > 0 ? 0 : 1;
}

int run(const Options& o) {
  report::Channels channels;
  std::vector<report::JointLimits> limits;
  std::string name = o.scenario;
  if (!o.config.empty()) {
    const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(o.config);
    channels = {sc.lcm.status_channel, sc.lcm.state_channel, sc.lcm.command_channel,
                sc.lcm.waypoint_channel, sc.lcm.obstacle_channel};
    limits = limits_of(sc);
    if (name.empty()) name = sc.name;
  }
  if (name.empty()) name = fs::path(o.log).stem().string();

  const report::Log log = report::read_log(o.log, channels);
  if (!o.compare.empty()) return run_compare(o, log, report::read_log(o.compare, channels));
  const report::Summary s = report::summarize(log, limits);
  fs::create_directories(o.out);
  const std::vector<std::string> files = report::write_csvs(log, s, o.out);

  std::string text = "ikinqp-report: " + o.log + "\n";
  text += report::describe_gaps(report::find_gaps(log));
  text += "messages: " + std::to_string(log.statuses.size()) + " STATUS, " +
          std::to_string(log.states.size()) + " STATE, " + std::to_string(log.commands.size()) +
          " COMMAND, " + std::to_string(log.other_events) + " other, " +
          std::to_string(log.undecodable) + " undecodable\n\n";
  text += report::table_header() + report::table_row(name, s) + "\n" + report::describe(s);
  std::ofstream(o.out + "/summary.txt") << text;
  std::ofstream(o.out + "/row.md") << report::table_row(name, s);
  std::fputs(text.c_str(), stdout);
  std::printf("CSV:");
  for (const std::string& f : files) std::printf(" %s", f.c_str());
  std::printf("\n%s\n", o.plots ? make_plots(o.out).c_str() : "figures: skipped (--no-plots)");
  return s.statuses > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::optional<Options> o = parse(argc, argv);
  if (!o) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  try {
    return run(*o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ikinqp-report: %s\n", e.what());
    return 1;
  }
}
