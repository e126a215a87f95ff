// ikinqp-replay: reruns a logged run offline. The real ikinqp::daemon::Daemon on memq:// is fed
// the log's STATE, WAYPOINT and OBSTACLE packets in the order it received them, as far as each
// STATUS says its cycle had taken them (STATUS.*_seq, checked by hash), with the clock readings
// of that STATUS (and its count of inputs refused for a full ring, which timing decides); its
// COMMAND and STATUS go to a new log and are compared with the log's.
#include <unistd.h>
#include <yaml-cpp/yaml.h>
#include <algorithm>
#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ikinqp/command_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/status_t.hpp>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "daemon.h"

namespace {

namespace fs = std::filesystem;
using ikinqp::daemon::Daemon;
using ikinqp::daemon::InputTag;
using ikinqp::daemon::LcmIo;

constexpr const char* kUsage =
    "usage: ikinqp-replay LOG --config SCENARIO.yaml [--set KEY=VALUE ...] [--out NEW.lcmlog]\n"
    "                     [--lockstep | --realtime] [--quiet]\n"
    "  LOG         an lcm-logger log of the daemon's inputs and its STATUS and COMMAND\n"
    "  --set       overrides a scenario key (e.g. controller.xi=50), range-checked by the loader\n"
    "  --out       writes the replay's COMMAND and STATUS there\n"
    "  --lockstep / --realtime: the live daemon's mode (default: found from the log)\n"
    "  Exit 0: replayed (without --set: every COMMAND bit-identical); 1: differs; 2: cannot\n"
    "  replay (a cycle or an input missing from the log, a truncated log, a bad option).\n"
    "  A solve the live run's time cap stopped is stopped at the same step (not with --set).\n"
    "  Inputs the live run refused for a full ring (a stalled cycle thread) are counted from\n"
    "  its STATUS; a WAYPOINT or OBSTACLE so refused is taken here: such a replay differs.\n";

struct Options {
  std::string log, config, out;
  std::vector<std::pair<std::string, std::string>> sets;
  std::optional<bool> lockstep;
  bool quiet = false;
};

std::optional<Options> parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool value = i + 1 < argc;
    if (a == "--config" && value) {
      o.config = argv[++i];
    } else if (a == "--out" && value) {
      o.out = argv[++i];
    } else if (a == "--set" && value) {
      const std::string kv = argv[++i];
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) return std::nullopt;
      o.sets.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    } else if (a == "--lockstep" || a == "--realtime") {
      o.lockstep = a == "--lockstep";
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (!a.starts_with("-") && o.log.empty()) {
      o.log = a;
    } else {
      return std::nullopt;
    }
  }
  if (o.log.empty() || o.config.empty()) return std::nullopt;
  return o;
}

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The scenario with the --set keys overridden, through the loader (its checks apply): a copy of
// the file beside it, so relative paths still resolve.
ikinqp::config::Scenario load(const Options& o) {
  if (o.sets.empty()) return ikinqp::config::load_scenario(o.config);
  YAML::Node root = YAML::LoadFile(o.config);
  for (const auto& [key, value] : o.sets) {
    std::vector<YAML::Node> path{root};
    std::stringstream parts(key);
    std::string part;
    while (std::getline(parts, part, '.')) path.push_back(path.back()[part]);
    path.back() = YAML::Load(value);
  }
  fs::path tmp = fs::path(o.config).parent_path() / ".ikinqp-replay-XXXXXX.yaml";
  std::string name = tmp.string();
  const int fd = mkstemps(name.data(), 5);
  if (fd < 0) throw Failure(name + ": cannot write the overridden scenario");
  close(fd);
  {
    std::ofstream out(name);
    out << root << "\n";
  }
  try {
    ikinqp::config::Scenario s = ikinqp::config::load_scenario(name);
    fs::remove(name);
    s.path = o.config;
    return s;
  } catch (const std::exception& e) {
    fs::remove(name);
    // The loader names the copy: say which file and which overrides it was.
    std::string why = e.what();
    const auto at = why.find(name);
    if (at != std::string::npos) why.replace(at, name.size(), o.config + " with --set");
    throw Failure(why);
  }
}

struct Packet {
  std::int64_t timestamp = 0;  // logger's [us]
  std::vector<std::uint8_t> data;
};

struct Status {
  std::int64_t timestamp = 0;
  ikinqp::status_t msg;
  std::vector<std::uint8_t> data;
};

struct LoggedRun {
  std::vector<Packet> inputs[3];  // by LcmIo::Channel
  std::vector<Status> statuses;
  std::map<std::int64_t, std::vector<std::uint8_t>> commands;  // first COMMAND of each cycle
  std::int64_t events = 0;
  bool truncated = false;
};

LoggedRun read_log(const std::string& path, const ikinqp::config::LcmConfig& ch) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw Failure(path + ": cannot read");
  LoggedRun run;
  const lcm::LogEvent* e = nullptr;
  std::FILE* f = log.getFilePtr();
  long good_end = 0;  // where the last whole event ends [bytes]
  while ((e = log.readNextEvent()) != nullptr) {
    good_end = std::ftell(f);
    ++run.events;
    const auto* p = static_cast<const std::uint8_t*>(e->data);
    std::vector<std::uint8_t> bytes(p, p + e->datalen);
    int c = -1;
    if (e->channel == ch.state_channel) c = 0;
    if (e->channel == ch.waypoint_channel) c = 1;
    if (e->channel == ch.obstacle_channel) c = 2;
    if (c >= 0) {
      run.inputs[c].push_back({e->timestamp, std::move(bytes)});
    } else if (e->channel == ch.status_channel) {
      Status s{e->timestamp, {}, std::move(bytes)};
      if (s.msg.decode(s.data.data(), 0, static_cast<int>(s.data.size())) < 0) {
        throw Failure(path + ": event " + std::to_string(run.events) + ": undecodable STATUS");
      }
      run.statuses.push_back(std::move(s));
    } else if (e->channel == ch.command_channel) {
      ikinqp::command_t cmd;
      if (cmd.decode(bytes.data(), 0, static_cast<int>(bytes.size())) < 0) continue;
      run.commands.emplace(cmd.cycle, std::move(bytes));
    }
  }
  // lcm's reader stops at a cut event: bytes after the last whole one say so.
  run.truncated = good_end >= 0 && static_cast<std::uintmax_t>(good_end) < fs::file_size(path);
  return run;
}

// Feeds channel c up to packet `seq`, checking the chained hash the daemon recorded.
class Feeder {
 public:
  Feeder(const std::vector<Packet>& packets, LcmIo::Channel c, const char* name, std::size_t keep)
      : packets_(packets), channel_(c), name_(name), keep_(keep) {}

  void feed(Daemon& d, std::int64_t seq, std::int64_t hash, std::int64_t cycle) {
    if (seq < tag_.seq) throw Failure(where(cycle) + ": " + name_ + " sequence went back");
    const std::int64_t first_fed = std::max(tag_.seq, seq - static_cast<std::int64_t>(keep_));
    while (tag_.seq < seq) {
      if (static_cast<std::size_t>(tag_.seq) >= packets_.size()) {
        throw Failure(where(cycle) + ": the daemon had received " + std::to_string(seq) + " " +
                      name_ + " packets, the log holds " + std::to_string(packets_.size()) +
                      " (the logger lost some): cannot replay from here");
      }
      const Packet& p = packets_[static_cast<std::size_t>(tag_.seq)];
      tag_.add(p.data.data(), static_cast<int>(p.data.size()));
      // Up to a ring's worth between two cycles, as the live daemon held them; it refused the
      // others (REFUSED_FULL). Which ones the log does not say: the newest were taken.
      if (tag_.seq > first_fed) {
        d.io().on_packet(channel_, p.data.data(), static_cast<int>(p.data.size()));
      } else {
        d.io().on_refused_packet(channel_, p.data.data(), static_cast<int>(p.data.size()));
      }
    }
    if (static_cast<std::int64_t>(tag_.hash) != hash) {
      throw Failure(where(cycle) + ": the log's " + name_ + " packets 1.." + std::to_string(seq) +
                    " are not those the daemon received (one lost by the logger or reordered)");
    }
  }

  static std::string where(std::int64_t cycle) { return "cycle " + std::to_string(cycle); }

 private:
  const std::vector<Packet>& packets_;
  LcmIo::Channel channel_;
  std::string name_;
  std::size_t keep_;
  InputTag tag_;
};

// Lockstep stamps COMMAND and STATUS with the STATE's time, real time with the clock.
bool detect_lockstep(const LoggedRun& run) {
  for (const Status& s : run.statuses) {
    if (s.msg.state_seq <= 0 || static_cast<std::size_t>(s.msg.state_seq) > run.inputs[0].size()) {
      continue;
    }
    const Packet& p = run.inputs[0][static_cast<std::size_t>(s.msg.state_seq - 1)];
    ikinqp::state_t st;
    try {
      if (st.decode(p.data.data(), 0, static_cast<int>(p.data.size())) < 0) continue;
    } catch (const std::exception&) {
      continue;
    }
    return st.utime == s.msg.utime;
  }
  return false;
}

std::vector<std::uint8_t> encode(const auto& msg) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

// STATUS with the fields a cycle measures on its own clock taken from the log's.
std::vector<std::uint8_t> status_without_timing(ikinqp::status_t s, const ikinqp::status_t& log) {
  s.build_time = log.build_time;
  s.solve_time = log.solve_time;
  s.cycle_time = log.cycle_time;
  s.deadline_misses = log.deadline_misses;
  return encode(s);
}

struct Tally {
  std::int64_t statuses = 0, cycles = 0, commands = 0, identical = 0, not_in_log = 0;
  std::int64_t status_differs = 0, first_command_diff = -1, first_status_diff = -1;
  std::int64_t capped = 0;  // cycles whose live solves a time cap stopped
  std::int64_t adopted_refusals = 0;
};

void write_event(lcm::LogFile* out, std::int64_t t, const std::string& ch,
                 const std::vector<std::uint8_t>& data) {
  if (out == nullptr) return;
  lcm::LogEvent e{};
  e.timestamp = t;
  e.channel = ch;
  e.datalen = static_cast<int32_t>(data.size());
  e.data = const_cast<std::uint8_t*>(data.data());
  if (out->writeEvent(&e) != 0) throw Failure("cannot write the output log");
}

void replay_one(Daemon& d, const Status& s, const LoggedRun& run,
                const ikinqp::config::LcmConfig& ch, lcm::LogFile* out, Tally& t) {
  const std::int64_t cycle = s.msg.cycle;
  if (s.msg.updates > d.updates()) {
    if (s.msg.updates != d.updates() + 1) {
      throw Failure("cycle " + std::to_string(cycle) + ": the log lacks the STATUS of update " +
                    std::to_string(d.updates() + 1) + " (cycle gap): cannot replay from here");
    }
    d.update();
  }
  d.write();
  ++t.statuses;
  const ikinqp::status_t& st = d.status();
  const bool commanded =
      st.outcome != ikinqp::status_t::NO_STATE && st.outcome != ikinqp::status_t::STALE_STATE;
  if (commanded) {
    const std::vector<std::uint8_t> cmd = encode(d.command());
    write_event(out, s.timestamp, ch.command_channel, cmd);
    const auto logged = run.commands.find(d.command().cycle);
    if (logged == run.commands.end()) {
      ++t.not_in_log;
    } else if (logged->second == cmd) {
      ++t.identical;
    } else if (t.first_command_diff < 0) {
      t.first_command_diff = d.command().cycle;
    }
    ++t.commands;
  }
  write_event(out, s.timestamp, ch.status_channel, encode(st));
  if (status_without_timing(st, s.msg) != s.data) {
    ++t.status_differs;
    if (t.first_status_diff < 0) t.first_status_diff = cycle;
  }
  if (s.msg.num_time_caps > 0) ++t.capped;
}

// The clock readings of a logged cycle; a what-if (`replay_caps` false) solves without the live
// run's time caps, which belong to other problems.
void clock_readings(const ikinqp::status_t& m, bool replay_caps, Daemon::ClockReadings& clock) {
  clock.state_age = m.state_age;
  clock.utime = m.utime;
  const int full = ikinqp::status_t::REFUSED_FULL;
  clock.full_refusals = full < m.num_refusal_codes ? m.refusals[static_cast<std::size_t>(full)] : 0;
  clock.last_rejection = m.last_rejection;
  clock.num_time_caps = 0;
  if (!replay_caps) return;
  const auto n = std::min<std::size_t>(static_cast<std::size_t>(std::max<int>(m.num_time_caps, 0)),
                                       clock.time_caps.size());
  for (std::size_t i = 0; i < n; ++i)
    clock.time_caps[i] = {m.time_cap_solve[i], m.time_cap_step[i]};
  clock.num_time_caps = static_cast<int>(n);
}

// 0: the same (or a what-if); 1: it differs.
int verdict(const Options& o, const Tally& t) {
  const bool same = t.first_command_diff < 0 && t.not_in_log == 0 && t.status_differs == 0;
  return !o.sets.empty() || same ? 0 : 1;
}

int report(const Options& o, const Tally& t, const LoggedRun& run) {
  std::printf("ikinqp-replay: %lld STATUS replayed, %lld COMMANDs: %lld bit-identical to the log's",
              static_cast<long long>(t.statuses), static_cast<long long>(t.commands),
              static_cast<long long>(t.identical));
  std::printf(", %lld not in the log\n", static_cast<long long>(t.not_in_log));
  if (t.first_command_diff >= 0) {
    std::printf("first differing COMMAND: cycle %lld\n",
                static_cast<long long>(t.first_command_diff));
  }
  std::printf("STATUS equal but for timing fields: %lld of %lld",
              static_cast<long long>(t.statuses - t.status_differs),
              static_cast<long long>(t.statuses));
  if (t.first_status_diff >= 0) {
    std::printf(" (first differing at cycle %lld)", static_cast<long long>(t.first_status_diff));
  }
  std::printf("\n");
  if (t.capped > 0) {
    std::printf(
        "cycles with a solve the live run's time cap stopped (stopped at the same step "
        "here): %lld\n",
        static_cast<long long>(t.capped));
  }
  if (t.adopted_refusals > 0) {
    std::printf(
        "inputs the live run refused for a full ring (its timing; counted here from STATUS): "
        "%lld\n",
        static_cast<long long>(t.adopted_refusals));
  }
  if (run.truncated) std::printf("the log ends in a cut event (truncated file)\n");
  return verdict(o, t);
}

int run(const Options& o) {
  ikinqp::config::Scenario sc = load(o);
  // No time cap of its own: the live run's are in the log (STATUS.time_cap_*) and are given
  // back; a replay on a busy machine must not cut a solve the live daemon finished.
  sc.controller.qp_max_time = ikinqp::kNoSolveTimeCap;
  const LoggedRun logged = read_log(o.log, sc.lcm);
  if (logged.statuses.empty()) throw Failure(o.log + ": no STATUS in the log");
  ikinqp::daemon::Options dopt;
  dopt.config = o.config;
  dopt.lcm_url = "memq://";
  dopt.lockstep = o.lockstep.value_or(detect_lockstep(logged));
  std::unique_ptr<Daemon> d;
  try {
    d = std::make_unique<Daemon>(sc, dopt);
  } catch (const std::exception& e) {
    throw Failure(e.what());
  }
  std::unique_ptr<lcm::LogFile> out;
  if (!o.out.empty()) {
    out = std::make_unique<lcm::LogFile>(o.out, "w");
    if (!out->good()) throw Failure(o.out + ": cannot write");
  }
  Daemon::ClockReadings clock;
  d->replay_clock(&clock);
  Feeder states(logged.inputs[0], LcmIo::Channel::kState, "STATE", LcmIo::kStateQueue);
  Feeder waypoints(logged.inputs[1], LcmIo::Channel::kWaypoint, "WAYPOINT", 1 << 30);
  Feeder obstacles(logged.inputs[2], LcmIo::Channel::kObstacle, "OBSTACLE", 1 << 30);
  Tally t;
  std::int64_t updates = 0;
  for (const Status& s : logged.statuses) {
    const ikinqp::status_t& m = s.msg;
    if (m.updates < updates)
      throw Failure("STATUS out of order at cycle " + std::to_string(m.cycle));
    updates = m.updates;
    states.feed(*d, m.state_seq, m.state_hash, m.cycle);
    waypoints.feed(*d, m.waypoint_seq, m.waypoint_hash, m.cycle);
    obstacles.feed(*d, m.obstacle_seq, m.obstacle_hash, m.cycle);
    clock_readings(m, o.sets.empty(), clock);
    d->read();
    replay_one(*d, s, logged, sc.lcm, out.get(), t);
  }
  t.adopted_refusals = d->adopted_refusals();
  if (logged.truncated) {
    std::fprintf(stderr, "ikinqp-replay: %s: truncated after cycle %lld (a cut last event)\n",
                 o.log.c_str(), static_cast<long long>(logged.statuses.back().msg.cycle));
  }
  const int rc = o.quiet ? verdict(o, t) : report(o, t, logged);
  return logged.truncated ? 2 : rc;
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
    std::fprintf(stderr, "ikinqp-replay: %s\n", e.what());
    return 2;
  }
}
