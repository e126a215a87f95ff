#include "daemon.h"

#include <systemd/sd-daemon.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "ikinqp/qp_io.h"
#include "ikinqp/so3.h"
#include "ikinqp_common/controller_setup.h"
#include "ikinqp_common/obstacle_time.h"

namespace ikinqp::daemon {

namespace {

std::atomic<bool> g_stop{false};

// Capacity reserved for every string field of STATUS: assignments up to it do not allocate.
constexpr std::size_t kStringCapacity = 255;

std::int64_t realtime_us() noexcept {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000 + t.tv_nsec / 1000;
}

void assign_bounded(std::string& out, const char* text) noexcept {
  out.assign(text, std::min(std::strlen(text), kStringCapacity));
}

std::int8_t to_status(CycleOutcome outcome) noexcept {
  switch (outcome) {
    case CycleOutcome::kOk:
      return ikinqp::status_t::OK;
    case CycleOutcome::kAccelerationRelaxed:
      return ikinqp::status_t::ACCELERATION_RELAXED;
    case CycleOutcome::kSoftened:
      return ikinqp::status_t::SOFTENED;
    case CycleOutcome::kHeld:
      return ikinqp::status_t::HELD;
  }
  return ikinqp::status_t::HELD;
}

std::vector<ArmInfo> arm_infos(const Controller& c) {
  std::vector<ArmInfo> arms;
  for (int k = 0; k < c.num_arms(); ++k) {
    ArmInfo a;
    a.name = c.arm_name(k);
    a.dof = c.arm_dof(k);
    const ArmModel& model = c.arm_model(k);
    for (int l = 0; l < model.num_links(); ++l) a.links.push_back(model.link_name(l));
    arms.push_back(std::move(a));
  }
  return arms;
}

}  // namespace

void Daemon::request_stop() noexcept {
  g_stop.store(true);
}

Daemon::Daemon(const config::Scenario& scenario, const Options& options)
    : scenario_(scenario),
      options_(options),
      lockstep_(options.lockstep || scenario.daemon.lockstep),
      pacer_(1.0 / scenario.rate) {
  const std::string& where = scenario_.path;
  if (options_.paper_mode)
    scenario_.controller = ControllerSettings::paper_mode(scenario_.controller);
  if (!options_.dump_qp.empty()) scenario_.controller.dump_qp = options_.dump_qp;
  try {
    controller_ = config::make_controller(scenario_);
  } catch (const std::exception& e) {
    throw SetupError(where + ": controller: " + e.what());
  }
  const std::string url = options_.lcm_url.empty() ? scenario_.lcm.url : options_.lcm_url;
  // The same rule as the scenario loader: multicast never leaves the host.
  if (url.rfind("udpm://", 0) == 0 && url.find("ttl=0") == std::string::npos) {
    throw SetupError("--lcm-url '" + url + "': a udpm URL needs ttl=0");
  }
  try {
    io_ = std::make_unique<LcmIo>(url, scenario_.lcm, arm_infos(*controller_));
  } catch (const std::exception& e) {
    throw SetupError(where + ": " + e.what());
  }
  if (!scenario_.controller.dump_qp.empty()) {
    dump_.open(scenario_.controller.dump_qp, std::ios::out | std::ios::trunc);
    if (!dump_) throw SetupError(scenario_.controller.dump_qp + ": cannot write the QP dump");
  }

  const int arms = controller_->num_arms();
  q_measured_ = Eigen::VectorXd::Zero(controller_->dof());
  obstacle_ids_.assign(
      static_cast<std::size_t>(std::max(0, scenario_.controller.obstacle_capacity)), ObstacleId{});

  command_.utime = 0;
  command_.cycle = 0;
  command_.state_step = -1;
  command_.num_arms = arms;
  command_.arms.resize(static_cast<std::size_t>(arms));
  for (int k = 0; k < arms; ++k) {
    ikinqp::arm_command_t& a = command_.arms[static_cast<std::size_t>(k)];
    a.name = controller_->arm_name(k);
    a.dof = controller_->arm_dof(k);
    a.q_ref.assign(static_cast<std::size_t>(a.dof), 0.0);
    a.qd_ref.assign(static_cast<std::size_t>(a.dof), 0.0);
    a.qdd_ref.assign(static_cast<std::size_t>(a.dof), 0.0);
  }

  status_ = ikinqp::status_t{};
  status_.num_arms = arms;
  status_.tracking_position_error.assign(static_cast<std::size_t>(arms), 0.0);
  status_.tracking_orientation_error.assign(static_cast<std::size_t>(arms), 0.0);
  status_.waypoints_queued.assign(static_cast<std::size_t>(arms), 0);
  // Encoding buffer: the larger message with every string at its full capacity.
  for (std::string* s : {&status_.reason, &status_.min_pair, &status_.last_rejection}) {
    s->assign(kStringCapacity, 'x');
  }
  buffer_.resize(
      static_cast<std::size_t>(std::max(status_.getEncodedSize(), command_.getEncodedSize())));
  for (std::string* s : {&status_.reason, &status_.min_pair, &status_.last_rejection}) s->clear();

  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) {
    watchdog_interval_ns_ = static_cast<std::int64_t>(usec) * 1000 / 2;
  }
}

Daemon::~Daemon() {
  if (io_) io_->stop();
}

void Daemon::reject(std::string_view reason) noexcept {
  ++rejected_;
  const std::size_t n = std::min(reason.size(), last_rejection_.size() - 1);
  std::memcpy(last_rejection_.data(), reason.data(), n);
  last_rejection_[n] = '\0';
}

void Daemon::read() noexcept {
  StateInput s;
  bool got_state = false;
  while (io_->pop_state(s)) {
    state_ = s;  // the newest wins; older ones are superseded
    got_state = true;
  }
  if (got_state) {
    new_state_ = state_.step != cycled_step_;
    if (!started_) {
      Eigen::Index k = 0;
      for (int a = 0; a < controller_->num_arms(); ++a) {
        for (int j = 0; j < controller_->arm_dof(a); ++j) {
          q_measured_[k++] = state_.q[static_cast<std::size_t>(a)][static_cast<std::size_t>(j)];
        }
      }
      controller_->reset(q_measured_);
      started_ = true;
    }
  }
  state_age_ = started_ ? 1e-9 * static_cast<double>(monotonic_ns() - state_.received_ns) : -1.0;

  Rejection r;
  while (io_->pop_rejection(r)) reject(r.view());
  // Count the rejections whose reasons did not fit the ring (they are not lost from the count).
  const std::int64_t lost = io_->rejections_lost();
  rejected_ += lost - lost_seen_;
  lost_seen_ = lost;

  // Waypoints wait in their ring until the controller has a state to start from: reset() would
  // forget them.
  if (started_) {
    WaypointInput w;
    while (io_->pop_waypoint(w)) {
      Waypoint wp;
      wp.position = Eigen::Vector3d(w.position[0], w.position[1], w.position[2]);
      wp.orientation = Eigen::Quaterniond(w.orientation[0], w.orientation[1], w.orientation[2],
                                          w.orientation[3]);
      wp.duration = w.duration;
      wp.replace = w.replace;
      wp.id = w.id;
      const WaypointError e = controller_->add_waypoint(w.arm, wp);
      if (e != WaypointError::kNone) {
        Rejection why;
        set_reason(why, "WAYPOINT %lld: %s", static_cast<long long>(w.id), to_string(e));
        reject(why.view());
      }
    }
  }
  ObstacleInput o;
  while (io_->pop_obstacle(o)) apply_obstacle(o);
}

Daemon::ObstacleId* Daemon::find_obstacle(int sender) noexcept {
  for (ObstacleId& e : obstacle_ids_) {
    if (e.sender == sender) return &e;
  }
  return nullptr;
}

void Daemon::apply_obstacle(const ObstacleInput& o) noexcept {
  using O = ikinqp::obstacle_t;
  CollisionWorld& world = controller_->collision_world();
  const Eigen::Vector3d velocity(o.velocity[0], o.velocity[1], o.velocity[2]);
  // Moved on from the time it holds at to the newest STATE, as the sim does.
  const double lead = config::obstacle_lead(o.utime, state_.utime);
  const Eigen::Isometry3d pose =
      Eigen::Translation3d(Eigen::Vector3d(o.position[0], o.position[1], o.position[2]) +
                           lead * velocity) *
      Eigen::Quaterniond(o.orientation[0], o.orientation[1], o.orientation[2], o.orientation[3]);
  ObstacleId* known = find_obstacle(o.id);
  ObstacleStatus result = ObstacleStatus::kOk;
  if (o.action == O::CLEAR) {
    for (ObstacleId& e : obstacle_ids_) {
      if (e.sender >= 0) world.remove_obstacle(e.world);
      e = ObstacleId{};
    }
    return;
  }
  if (o.action == O::ADD) {
    // ADD of an id in use replaces that obstacle: a sender may repeat its ADD safely.
    if (known != nullptr) {
      world.remove_obstacle(known->world);
      *known = ObstacleId{};
    }
    ObstacleId* slot = find_obstacle(-1);
    const Eigen::Isometry3d at_origin = Eigen::Isometry3d::Identity();
    Shape shape;
    switch (o.shape) {
      case O::SPHERE:
        shape = Shape::sphere(Eigen::Vector3d::Zero(), o.size[0]);
        break;
      case O::CAPSULE:
        shape = Shape::capsule(Eigen::Vector3d(0, 0, -o.size[1]), Eigen::Vector3d(0, 0, o.size[1]),
                               o.size[0]);
        break;
      case O::BOX:
        shape = Shape::box(at_origin, Eigen::Vector3d(o.size[0], o.size[1], o.size[2]));
        break;
      default:
        shape = Shape::cylinder(at_origin, o.size[0], o.size[1]);
        break;
    }
    int id = -1;
    result =
        slot == nullptr ? ObstacleStatus::kFull : world.add_obstacle(shape, pose, velocity, id);
    if (result == ObstacleStatus::kOk) *slot = ObstacleId{o.id, id};
  } else if (known == nullptr) {
    result = ObstacleStatus::kUnknownId;
  } else if (o.action == O::MOVE) {
    result = world.move_obstacle(known->world, pose, velocity);
  } else if (o.action == O::REMOVE) {
    result = world.remove_obstacle(known->world);
    *known = ObstacleId{};
  } else if (o.action == O::ATTACH) {
    result = world.attach_obstacle(known->world, o.arm, o.link);
  } else if (o.action == O::DETACH) {
    result = world.detach_obstacle(known->world);
  }
  if (result != ObstacleStatus::kOk) {
    Rejection why;
    set_reason(why, "OBSTACLE %d: %s", o.id, obstacle_status_name(result));
    reject(why.view());
  }
}

void Daemon::update() noexcept {
  ++updates_;
  reason_ = "";
  controller_ran_ = false;
  if (!started_) {
    status_outcome_ = ikinqp::status_t::NO_STATE;
    reason_ = "no STATE received yet";
    return;
  }
  // Real time only: in lockstep every cycle is triggered by a STATE, so none is stale.
  if (!lockstep_ && state_age_ > scenario_.daemon.state_timeout) {
    if (!stale_) {
      std::fprintf(stderr,
                   "ikinqp-daemon: STATE is %.3f s old (timeout %.3f s): holding the reference\n",
                   state_age_, scenario_.daemon.state_timeout);
    }
    stale_ = true;
    status_outcome_ = ikinqp::status_t::STALE_STATE;
    reason_ = "STATE stale: reference held";
    return;
  }
  if (stale_) {
    std::fprintf(stderr, "ikinqp-daemon: STATE fresh again: tracking resumes\n");
    stale_ = false;
  }
  outcome_ = controller_->update();
  controller_ran_ = true;
  ++cycle_;
  cycled_step_ = state_.step;
  new_state_ = false;
  status_outcome_ = to_status(outcome_);
  reason_ = controller_->stats().reason;
  if (dump_.is_open()) {
    char comment[64];
    std::snprintf(comment, sizeof(comment), "cycle %lld %s", static_cast<long long>(cycle_),
                  to_string(outcome_));
    try {
      write_qp(dump_, controller_->qp(), comment);
    } catch (const std::exception&) {
      // A debug aid: a failing dump must not stop control.
    }
  }
}

void Daemon::fill_command() noexcept {
  const bool hold = status_outcome_ == ikinqp::status_t::STALE_STATE;
  const Eigen::VectorXd& q = controller_->q();
  const Eigen::VectorXd& v = controller_->v();
  const Eigen::VectorXd& a = controller_->a();
  command_.utime = lockstep_ ? state_.utime : realtime_us();
  command_.cycle = cycle_;
  command_.state_step = state_.step;
  for (int k = 0; k < controller_->num_arms(); ++k) {
    ikinqp::arm_command_t& c = command_.arms[static_cast<std::size_t>(k)];
    const int offset = controller_->arm_offset(k);
    for (int j = 0; j < c.dof; ++j) {
      const auto i = static_cast<std::size_t>(j);
      c.q_ref[i] = q[offset + j];
      c.qd_ref[i] = hold ? 0.0 : v[offset + j];
      c.qdd_ref[i] = hold ? 0.0 : a[offset + j];
    }
  }
}

void Daemon::fill_status() noexcept {
  const CycleStats& st = controller_->stats();
  const bool ran = controller_ran_;
  status_.utime = lockstep_ && started_ ? state_.utime : realtime_us();
  status_.cycle = cycle_;
  status_.outcome = status_outcome_;
  assign_bounded(status_.reason, reason_);
  const QpStatus qp = st.outcome == CycleOutcome::kOk ? st.qp_status : st.fallback_status;
  status_.qp_status = static_cast<std::int8_t>(qp);
  status_.profile = controller_->settings().profile == Profile::kVersine
                        ? ikinqp::status_t::VERSINE
                        : ikinqp::status_t::QUINTIC;
  status_.build_time = ran ? st.build_time : 0.0;
  status_.solve_time = ran ? st.solve_time : 0.0;
  status_.cycle_time = ran ? st.cycle_time : 0.0;
  status_.nwsr = ran ? st.nwsr : 0;
  status_.nac = ran ? st.nac : 0;
  status_.pairs_checked = ran ? st.pairs_checked : 0;
  status_.collision_rows = ran ? st.collision_rows : 0;
  status_.min_distance = ran ? st.min_distance : std::numeric_limits<double>::infinity();
  assign_bounded(status_.min_pair,
                 ran && st.min_pair >= 0 ? controller_->pair_name(st.min_pair).c_str() : "");
  status_.deadline_misses = pacer_.misses();
  status_.rejected_inputs = rejected_;
  assign_bounded(status_.last_rejection, last_rejection_.data());
  status_.state_age = state_age_;
  for (int k = 0; k < controller_->num_arms(); ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (!started_) {
      status_.tracking_position_error[i] = 0.0;
      status_.tracking_orientation_error[i] = 0.0;
      status_.waypoints_queued[i] = 0;
      continue;
    }
    const Eigen::Isometry3d& ref = controller_->tip_pose(k);
    const PoseSample& want = controller_->desired(k);
    status_.tracking_position_error[i] = (ref.translation() - want.position).norm();
    status_.tracking_orientation_error[i] =
        so3_log(want.rotation * ref.linear().transpose()).norm();
    status_.waypoints_queued[i] = controller_->waypoints_queued(k);
  }
}

template <typename Message>
void Daemon::publish(const std::string& channel, const Message& msg) noexcept {
  const int size = msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
  if (size < 0 || !io_->publish(channel, buffer_.data(), size)) ++publish_failures_;
}

void Daemon::write() noexcept {
  if (started_) {
    fill_command();
    publish(scenario_.lcm.command_channel, command_);
  }
  fill_status();
  publish(scenario_.lcm.status_channel, status_);
}

void Daemon::watchdog() noexcept {
  if (watchdog_interval_ns_ == 0) return;
  const std::int64_t now = monotonic_ns();
  if (now - watchdog_last_ns_ < watchdog_interval_ns_) return;
  watchdog_last_ns_ = now;
  sd_notify(0, "WATCHDOG=1");
}

void Daemon::run_lockstep() noexcept {
  while (!g_stop.load(std::memory_order_relaxed) && !io_->transport_failed() &&
         (options_.cycles == 0 || updates_ < options_.cycles)) {
    watchdog();
    const bool woke = io_->wait_state(0.1);
    read();
    if (!started_) {
      if (!woke) {
        update();  // NO_STATE, at 10 Hz while waiting
        write();
      }
      continue;
    }
    if (new_state_) {
      update();
      write();
    } else if (woke) {
      // The same STATE again (the sim repeats it while it waits): the COMMAND may have been
      // lost, so send it again rather than run a cycle the sim will not step for.
      write();
    }
  }
}

void Daemon::run_realtime() noexcept {
  pacer_.start();
  while (!g_stop.load(std::memory_order_relaxed) && !io_->transport_failed() &&
         (options_.cycles == 0 || updates_ < options_.cycles)) {
    read();
    update();
    write();
    watchdog();
    pacer_.finish();
    pacer_.wait_next();
  }
}

int Daemon::run() noexcept {
  io_->start();
  // After the receive thread exists, so only the cycle thread gets the priority and the CPU.
  apply_realtime(scenario_.daemon);
  sd_notify(0, "READY=1");
  if (lockstep_) {
    run_lockstep();
  } else {
    run_realtime();
  }
  sd_notify(0, "STOPPING=1");
  io_->stop();
  if (publish_failures_ > 0) {
    std::fprintf(stderr, "ikinqp-daemon: %lld messages failed to publish\n",
                 static_cast<long long>(publish_failures_));
  }
  return io_->transport_failed() ? 1 : 0;
}

}  // namespace ikinqp::daemon
