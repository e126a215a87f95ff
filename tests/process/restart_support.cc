#include "restart_support.h"

#include <dirent.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "ikinqp/kinematics.h"

namespace restart {

// ---- Child

Child::Child(std::string name, std::vector<std::string> argv) : name_(std::move(name)) {
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  const pid_t parent = getpid();
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("fork failed for " + name_);
  if (pid_ == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // the driver died before the prctl
    execv(args[0], args.data());
    std::fprintf(stderr, "restart_driver: cannot exec %s\n", args[0]);
    _exit(127);
  }
}

Child::~Child() {
  if (!reaped_) kill9();
}

bool Child::exited() {
  if (reaped_) return true;
  if (waitpid(pid_, &status_, WNOHANG) == pid_) reaped_ = true;
  return reaped_;
}

void Child::kill9() {
  if (reaped_) return;
  kill(pid_, SIGKILL);
  while (waitpid(pid_, &status_, 0) < 0 && errno == EINTR) {
  }
  reaped_ = true;
}

bool Child::stop(std::string& why) {
  if (exited()) {
    const bool ok = WIFEXITED(status_) && WEXITSTATUS(status_) == 0;
    if (!ok) why = name_ + " had ended on its own, status " + std::to_string(status_);
    return ok;
  }
  kill(pid_, SIGTERM);
  for (int i = 0; i < 30 && !exited(); ++i) usleep(100000);
  if (!exited()) {
    why = name_ + " ignored SIGTERM for 3 s";
    kill9();
    return false;
  }
  const bool ok = WIFEXITED(status_) && WEXITSTATUS(status_) == 0;
  if (!ok) why = name_ + " exited with status " + std::to_string(status_) + " on SIGTERM";
  return ok;
}

// ---- Monitor

const double* Stream::q_at(std::int64_t step) const {
  if (step < 0 || step >= static_cast<std::int64_t>(heard.size())) return nullptr;
  if (!heard[static_cast<std::size_t>(step)]) return nullptr;
  return q.data() + step * static_cast<std::int64_t>(first_q.size());
}

double Stream::worst_speed_in(std::int64_t from, std::int64_t to) const {
  double worst = 0.0;
  for (std::int64_t k = std::max<std::int64_t>(0, from);
       k <= to && k < static_cast<std::int64_t>(speed.size()); ++k) {
    worst = std::max(worst, static_cast<double>(speed[static_cast<std::size_t>(k)]));
  }
  return worst;
}

Monitor::Monitor(lcm::LCM& lcm, const ikinqp::config::Scenario& sc, std::vector<double> v_max)
    : lcm_(lcm), sc_(sc), v_max_(std::move(v_max)), dt_(1.0 / sc.rate) {
  for (const ikinqp::config::ArmConfig& a : sc.arms) {
    offset_.push_back(dof_);
    dof_ += static_cast<int>(a.q_init.size());
  }
  // LCM drops what a subscription queues beyond its capacity (30 by default): a monitor starved
  // for 30 ms on a loaded machine would lose STATE.
  lcm_.subscribe(sc.lcm.state_channel, &Monitor::handle_state, this)->setQueueCapacity(100000);
  lcm_.subscribe(sc.lcm.status_channel, &Monitor::handle_status, this)->setQueueCapacity(100000);
  lcm_.subscribe(sc.lcm.command_channel, &Monitor::handle_command, this)->setQueueCapacity(100000);
}

bool Monitor::spin(double seconds, const std::function<bool()>& done) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    lcm_.handleTimeout(10);
    if (done && done()) return true;
  }
  return false;
}

void Monitor::trace_to(const std::string& dir) {
  const char* names[3] = {"states", "commands", "statuses"};
  for (int k = 0; k < 3; ++k) {
    trace_[k] = std::fopen((dir + "/" + names[k] + ".csv").c_str(), "w");
    if (trace_[k] == nullptr) throw std::runtime_error("cannot write traces to " + dir);
  }
  std::fprintf(trace_[0], "wall,sender,step,command_cycle,holding,contacts,q...,qd...,tau...\n");
  std::fprintf(trace_[1], "wall,cycle,state_step,q_ref...,qd_ref...\n");
  std::fprintf(trace_[2], "wall,cycle,outcome,resyncs,state_sender,tracking_deviation,state_age\n");
}

namespace {
double wall_s() {
  static const Clock::time_point start = Clock::now();
  return std::chrono::duration<double>(Clock::now() - start).count();
}
}  // namespace

void Monitor::trace_state(const ikinqp::state_t& m) {
  std::FILE* f = trace_[0];
  std::fprintf(f, "%.6f,%lld,%lld,%lld,%d,%d", wall_s(), static_cast<long long>(m.sender),
               static_cast<long long>(m.step), static_cast<long long>(m.command_cycle),
               m.holding ? 1 : 0, m.num_contacts);
  for (const auto& a : m.arms)
    for (double x : a.q) std::fprintf(f, ",%.6f", x);
  for (const auto& a : m.arms)
    for (double x : a.qd) std::fprintf(f, ",%.5f", x);
  for (const auto& a : m.arms)
    for (double x : a.tau) std::fprintf(f, ",%.3f", x);
  std::fprintf(f, "\n");
}

void Monitor::trace_command(const ikinqp::command_t& m) {
  std::FILE* f = trace_[1];
  std::fprintf(f, "%.6f,%lld,%lld", wall_s(), static_cast<long long>(m.cycle),
               static_cast<long long>(m.state_step));
  for (double x : flat(m)) std::fprintf(f, ",%.6f", x);
  for (double x : flat(m, true)) std::fprintf(f, ",%.5f", x);
  std::fprintf(f, "\n");
}

const Stream* Monitor::stream(std::int64_t sender) const {
  const auto it = streams.find(sender);
  return it == streams.end() ? nullptr : &it->second;
}

void Monitor::handle_state(const lcm::ReceiveBuffer*, const std::string&,
                           const ikinqp::state_t* m) {
  if (m->sender == fake_sender && fake_sender != 0) {
    ++fake_states;
    return;
  }
  if (trace_[0] != nullptr) trace_state(*m);
  Stream& s = streams[m->sender];
  if (s.states == 0) {
    s.sender = m->sender;
    s.first_step = m->step;
    s.first_seen = Clock::now();
  }
  log_state(s, *m);
  state = *m;
}

void Monitor::log_state(Stream& s, const ikinqp::state_t& m) {
  std::vector<double> q(static_cast<std::size_t>(dof_), 0.0);
  double max_speed = 0.0, max_ratio = 0.0;
  for (const ikinqp::arm_state_t& a : m.arms) {
    const int k = sc_.arm_index(a.name);
    if (k < 0) continue;
    for (int j = 0; j < a.dof; ++j) {
      const auto i = static_cast<std::size_t>(offset_[static_cast<std::size_t>(k)] + j);
      q[i] = a.q[static_cast<std::size_t>(j)];
      const double speed = std::abs(a.qd[static_cast<std::size_t>(j)]);
      max_speed = std::max(max_speed, speed);
      max_ratio = std::max(max_ratio, speed / v_max_[i]);
      if (speed / v_max_[i] > s.worst_speed) {
        s.worst_speed = speed / v_max_[i];
        s.worst_joint = static_cast<int>(i);
        s.worst_step = m.step;
        s.worst_lag = command ? std::abs(flat(*command)[i] - q[i]) : 0.0;
        s.worst_relaxed = relaxed_at_ < 0 ? -1 : statuses - relaxed_at_;
      }
    }
  }
  if (s.states++ == 0) s.first_q = q;
  if (m.step >= 0 && m.step < 10'000'000) {
    const auto step = static_cast<std::size_t>(m.step);
    if (s.heard.size() <= step) {
      s.heard.resize(step + 1, 0);
      s.speed.resize(step + 1, 0.0f);
      s.q.resize((step + 1) * static_cast<std::size_t>(dof_), 0.0);
    }
    s.heard[step] = 1;
    s.speed[step] = static_cast<float>(max_ratio);
    std::copy(q.begin(), q.end(), s.q.begin() + static_cast<std::ptrdiff_t>(step * dof_));
  }
  s.last_step = m.step;
  s.max_speed = max_speed;
  s.contact_steps = std::max(s.contact_steps, m.contact_steps);
  s.max_contacts = std::max(s.max_contacts, m.num_contacts);
  if (m.holding && s.hold_step < 0) s.hold_step = m.step;
  s.holding = m.holding;
  if (m.command_cycle != s.command_cycle) {
    s.command_cycle = m.command_cycle;
    s.command_step = m.step;
  }
}

void Monitor::handle_status(const lcm::ReceiveBuffer*, const std::string&,
                            const ikinqp::status_t* m) {
  status = *m;
  ++statuses;
  if (trace_[2] != nullptr) {
    std::fprintf(trace_[2], "%.6f,%lld,%d,%lld,%lld,%.5f,%.4f\n", wall_s(),
                 static_cast<long long>(m->cycle), m->outcome, static_cast<long long>(m->resyncs),
                 static_cast<long long>(m->state_sender), m->tracking_deviation, m->state_age);
  }
  if (m->outcome >= 0 && m->outcome < 8) ++outcomes[m->outcome];
  if (m->outcome == ikinqp::status_t::ACCELERATION_RELAXED) relaxed_at_ = statuses;
  stale_cycle_ = m->outcome == ikinqp::status_t::STALE_STATE ? m->cycle : -1;
  resyncs_at_[m->cycle] = m->resyncs;
  if (on_status) on_status(*m);
}

std::vector<double> Monitor::flat(const ikinqp::command_t& c, bool velocity) const {
  std::vector<double> q(static_cast<std::size_t>(dof_), 0.0);
  for (const ikinqp::arm_command_t& a : c.arms) {
    const int k = sc_.arm_index(a.name);
    if (k < 0) continue;
    for (int j = 0; j < a.dof; ++j) {
      q[static_cast<std::size_t>(offset_[static_cast<std::size_t>(k)] + j)] =
          velocity ? a.qd_ref[static_cast<std::size_t>(j)] : a.q_ref[static_cast<std::size_t>(j)];
    }
  }
  return q;
}

void Monitor::check_step(const ikinqp::command_t& m) {
  std::vector<double> q = flat(m);
  const std::vector<double> qd = flat(m, true);
  for (int j = 0; j < dof_; ++j) {
    const auto i = static_cast<std::size_t>(j);
    worst_qd_ref_ = std::max(worst_qd_ref_, std::abs(qd[i]) / v_max_[i]);
  }
  if (have_last_ && m.cycle < last_cycle_) {
    // A new daemon: its cycles start again, and its first reference is checked by the mode.
    ++epochs_;
    have_last_ = false;
    settle_jumps();
  }
  if (have_last_) {
    const double cycles = static_cast<double>(std::max<std::int64_t>(1, m.cycle - last_cycle_));
    for (int j = 0; j < dof_; ++j) {
      const auto i = static_cast<std::size_t>(j);
      const double ratio = std::abs(q[i] - last_q_[i]) / (v_max_[i] * dt_ * cycles);
      worst_ratio_ = std::max(worst_ratio_, ratio);
      // 1 % over v_max dt: the QP's bound tolerance and rounding, nothing a controller does.
      if (ratio > 1.01) jumps_.push_back({m.cycle, j, ratio, to_measured(q, m.state_step)});
    }
  }
  have_last_ = true;
  last_cycle_ = m.cycle;
  last_q_ = std::move(q);
}

double Monitor::to_measured(const std::vector<double>& q_ref, std::int64_t step) const {
  double best = std::nan("");
  for (const auto& [sender, s] : streams) {
    const double* q = s.q_at(step);
    if (q == nullptr) continue;
    double d = 0.0;
    for (std::size_t i = 0; i < q_ref.size(); ++i) d = std::max(d, std::abs(q_ref[i] - q[i]));
    if (!(d >= best)) best = d;
  }
  return best;
}

void Monitor::handle_command(const lcm::ReceiveBuffer*, const std::string&,
                             const ikinqp::command_t* m) {
  ++commands;
  // A stale cycle keeps its number; the resync that ends it runs the next one.
  if (m->cycle == stale_cycle_) ++stale_commands;
  if (trace_[1] != nullptr) trace_command(*m);
  check_step(*m);
  command = *m;
  if (on_command) on_command(*m);
}

void Monitor::settle_jumps() {
  for (const Jump& j : jumps_) {
    // The STATUS of the jump's cycle counts one more resync than the one before it.
    const auto at = resyncs_at_.find(j.cycle);
    const bool resynced =
        at != resyncs_at_.end() && at != resyncs_at_.begin() && std::prev(at)->second < at->second;
    (resynced ? resync_jumps_ : unexplained_).push_back(j);
  }
  jumps_.clear();
  resyncs_at_.clear();
}

std::vector<Jump> Monitor::unexplained_jumps() {
  settle_jumps();
  return unexplained_;
}

// ---- scenario helpers

std::vector<double> urdf_velocity_limits(const ikinqp::config::Scenario& sc) {
  std::vector<double> v;
  for (const ikinqp::config::ArmConfig& a : sc.arms) {
    const ikinqp::ArmModel m =
        ikinqp::ArmModel::from_urdf(a.urdf_xml, a.root_link, a.tip_link, a.base);
    for (int j = 0; j < m.dof(); ++j) v.push_back(m.velocity_limit()[j]);
  }
  return v;
}

namespace {

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

std::string base_name(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

void link_folder(const std::string& from, const std::string& to, const std::string& skip) {
  DIR* d = opendir(from.c_str());
  if (d == nullptr) throw std::runtime_error("cannot list " + from);
  while (const dirent* e = readdir(d)) {
    const std::string n = e->d_name;
    if (n == "." || n == ".." || n == skip) continue;
    const std::string target = from + "/" + n;
    const std::string link = to + "/" + n;
    unlink(link.c_str());
    if (symlink(target.c_str(), link.c_str()) != 0) {
      closedir(d);
      throw std::runtime_error("cannot link " + link);
    }
  }
  closedir(d);
}

std::string vector_text(const std::vector<double>& v) {
  std::ostringstream out;
  out.precision(9);
  out << "[";
  for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << v[i];
  out << "]";
  return out.str();
}

}  // namespace

TempDir::TempDir() {
  char dir[] = "/tmp/ikinqp-restart-XXXXXX";
  if (mkdtemp(dir) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = dir;
}

TempDir::~TempDir() {
  if (DIR* d = opendir(path_.c_str())) {
    while (const dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n != "." && n != "..") unlink((path_ + "/" + n).c_str());
    }
    closedir(d);
  }
  rmdir(path_.c_str());
}

std::string write_scenario_copy(const std::string& path, const std::string& dir,
                                const std::vector<std::vector<double>>& q_init) {
  char real[4096];
  if (realpath(path.c_str(), real) == nullptr) throw std::runtime_error("cannot resolve " + path);
  const std::string name = base_name(real);
  link_folder(folder_of(real), dir, name);
  std::ifstream in(real);
  std::ostringstream out;
  std::string line;
  std::size_t replaced = 0;
  while (std::getline(in, line)) {
    const std::size_t at = line.find("q_init:");
    if (at != std::string::npos && replaced < q_init.size()) {
      line = line.substr(0, at) + "q_init: " + vector_text(q_init[replaced++]);
    }
    out << line << "\n";
  }
  if (replaced != q_init.size()) {
    throw std::runtime_error(path + ": expected one 'q_init:' line per arm");
  }
  const std::string copy = dir + "/" + name;
  std::ofstream(copy) << out.str();
  return copy;
}

// ---- fake STATE publisher

namespace {

volatile std::sig_atomic_t g_fake_stop = 0;
void on_fake_signal(int) {
  g_fake_stop = 1;
}

ikinqp::state_t fake_message(const ikinqp::config::Scenario& sc, std::int64_t sender,
                             const std::vector<double>& offset) {
  ikinqp::state_t m{};
  m.sender = sender;
  m.command_cycle = -1;
  m.num_arms = static_cast<std::int32_t>(sc.arms.size());
  for (const ikinqp::config::ArmConfig& a : sc.arms) {
    ikinqp::arm_state_t s{};
    s.name = a.name;
    s.dof = static_cast<std::int32_t>(a.q_init.size());
    for (std::size_t j = 0; j < a.q_init.size(); ++j) {
      s.q.push_back(a.q_init[j] + (j < offset.size() ? offset[j] : 0.0));
    }
    s.qd.assign(a.q_init.size(), 0.0);
    s.tau.assign(a.q_init.size(), 0.0);
    m.arms.push_back(s);
  }
  m.num_contacts = 0;
  m.contact_steps = 0;
  m.holding = false;
  return m;
}

}  // namespace

int run_fake_state(const ikinqp::config::Scenario& sc, const std::string& url, std::int64_t sender,
                   const std::vector<double>& offset, double rate, std::int64_t first_step) {
  std::signal(SIGTERM, on_fake_signal);
  std::signal(SIGINT, on_fake_signal);
  lcm::LCM lcm(url);
  if (!lcm.good()) return 1;
  ikinqp::state_t m = fake_message(sc, sender, offset);
  const long period_ns = std::lround(1e9 / rate);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (std::int64_t step = first_step; g_fake_stop == 0; ++step) {
    timespec wall{};
    clock_gettime(CLOCK_REALTIME, &wall);
    m.utime = static_cast<std::int64_t>(wall.tv_sec) * 1000000 + wall.tv_nsec / 1000;
    m.step = step;
    lcm.publish(sc.lcm.state_channel, &m);
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1000000000L) next.tv_nsec -= 1000000000L, ++next.tv_sec;
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
  return 0;
}

}  // namespace restart
