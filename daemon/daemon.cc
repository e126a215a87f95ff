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
#include "ikinqp_protocol/names.h"
#include "ikinqp_protocol/wire_values.h"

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

}  // namespace

void Daemon::request_stop() noexcept {
  g_stop.store(true);
}

Daemon::Daemon(const config::Scenario& scenario, const Options& options)
    : scenario_(scenario),
      options_(options),
      lockstep_(options.lockstep || scenario.daemon.lockstep),
      pacer_(1.0 / scenario.rate),
      stream_(scenario.daemon.state_timeout, scenario.daemon.sender_handover) {
  const std::string& where = scenario_.path;
  if (options_.paper_mode)
    scenario_.controller = ControllerSettings::paper_mode(scenario_.controller);
  if (!options_.dump_qp.empty()) scenario_.controller.dump_qp = options_.dump_qp;
  // Lockstep has no deadline: no solve is cut by time, so every cycle is reproducible.
  if (lockstep_) scenario_.controller.qp_max_time = kNoSolveTimeCap;
  try {
    controller_ = config::make_controller(scenario_);
  } catch (const std::exception& e) {
    throw SetupError(where + ": controller: " + e.what());
  }
  const std::string url = config::lcm_url(scenario_, options_.lcm_url);
  try {
    io_ = std::make_unique<LcmIo>(url, scenario_);
  } catch (const std::exception& e) {
    throw SetupError(where + ": " + e.what());
  }
  if (!scenario_.controller.dump_qp.empty()) {
    dump_.open(scenario_.controller.dump_qp, std::ios::out | std::ios::trunc);
    if (!dump_) throw SetupError(scenario_.controller.dump_qp + ": cannot write the QP dump");
  }

  const int arms = controller_->num_arms();
  q_measured_ = Eigen::VectorXd::Zero(controller_->dof());
  const auto slots = static_cast<std::size_t>(std::max(0, scenario_.controller.obstacle_capacity));
  obstacle_ids_.assign(slots, ObstacleId{});
  slot_moved_.assign(slots, false);
  set_moved_.assign(static_cast<std::size_t>(std::max(0, scenario_.controller.obstacle_sets)),
                    false);
  last_obstacle_jump_.reserve(kStringCapacity);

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
  status_.num_refusal_codes = protocol::kNumRefusals;
  status_.refusals.assign(static_cast<std::size_t>(protocol::kNumRefusals), 0);
  // Encoding buffer: the larger message with every string at its full capacity.
  const auto n = static_cast<std::size_t>(arms);
  status_.waypoint_id.assign(n, 0);
  status_.waypoint_progress.assign(n, 0.0);
  status_.goal_search.assign(n, std::int8_t{ikinqp::status_t::GOAL_NONE});
  status_.joint_leg.assign(n, 0);
  status_.inside_buffer.assign(n, 0);
  status_.waypoint_ends.assign(n, 0);
  status_.ended_id.assign(n, 0);
  status_.waypoint_outcome.assign(n, std::int8_t{ikinqp::status_t::WAYPOINT_NONE});
  status_.ended_distance.assign(n, 0.0);
  status_.ended_pair.assign(n, std::string());
  std::vector<std::string*> strings = {&status_.reason, &status_.min_pair, &status_.last_rejection,
                                       &status_.last_obstacle_jump};
  for (std::string& s : status_.ended_pair) strings.push_back(&s);
  for (std::string* s : strings) s->assign(kStringCapacity, 'x');
  set_time_caps(kMaxSolvesPerCycle);  // sized once: the cycle resizes within the capacity
  buffer_.resize(
      static_cast<std::size_t>(std::max(status_.getEncodedSize(), command_.getEncodedSize())));
  for (std::string* s : strings) s->clear();
  set_time_caps(0);

  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) {
    watchdog_interval_ns_ = static_cast<std::int64_t>(usec) * 1000 / 2;
  }
}

Daemon::~Daemon() {
  if (io_) io_->stop();
}

void Daemon::reject(const Rejection& why) noexcept {
  ++rejected_;
  ++refusals_[static_cast<std::size_t>(protocol::wire(why.code))];
  set_last_rejection(why.view());
}

void Daemon::set_last_rejection(std::string_view text) noexcept {
  const std::size_t n = std::min(text.size(), last_rejection_.size() - 1);
  std::memcpy(last_rejection_.data(), text.data(), n);
  last_rejection_[n] = '\0';
}

void Daemon::measure() noexcept {
  Eigen::Index k = 0;
  for (int a = 0; a < controller_->num_arms(); ++a) {
    for (int j = 0; j < controller_->arm_dof(a); ++j) {
      q_measured_[k++] = state_.q[static_cast<std::size_t>(a)][static_cast<std::size_t>(j)];
    }
  }
}

void Daemon::read_states() noexcept {
  StateInput s;
  bool got_state = false;
  while (io_->pop_state(s)) {
    switch (stream_.accept(s.sender, s.step, s.received_ns)) {
      case StateStream::Verdict::kRefuse: {
        Rejection why;
        protocol::refuse(
            why, protocol::Refusal::kOtherSender, "STATE: sender %lld while following %lld",
            static_cast<long long>(s.sender), static_cast<long long>(stream_.sender()));
        reject(why);
        continue;
      }
      case StateStream::Verdict::kRestart:
        resync_ = started_;  // the first STATE resets instead (below)
        break;
      case StateStream::Verdict::kFollow:
        break;
    }
    state_ = s;  // the newest wins; older ones are superseded
    state_tag_ = io_->popped(LcmIo::Channel::kState);
    got_state = true;
  }
  if (got_state) {
    new_state_ = state_.step != cycled_step_ || resync_;
    if (!started_) {
      measure();
      controller_->reset(q_measured_);
      started_ = true;
    }
  }
  if (!started_) {
    state_age_ = -1.0;
  } else {
    state_age_ = replay_clock_ != nullptr
                     ? replay_clock_->state_age
                     : 1e-9 * static_cast<double>(monotonic_ns() - state_.received_ns);
  }
}

void Daemon::read_rejections() noexcept {
  Rejection r;
  while (io_->pop_rejection(r)) reject(r);
  // Count the rejections whose reasons did not fit the ring (they are not lost from the count).
  for (int c = 0; c < protocol::kNumRefusals; ++c) {
    const auto i = static_cast<std::size_t>(c);
    const std::int64_t lost = io_->rejections_lost(c);
    rejected_ += lost - lost_seen_[i];
    refusals_[i] += lost - lost_seen_[i];
    lost_seen_[i] = lost;
  }
}

void Daemon::read_waypoints() noexcept {
  WaypointInput w;
  while (io_->pop_waypoint(w)) {
    const WaypointError e = controller_->add_waypoint(w.arm, w.waypoint);
    if (e != WaypointError::kNone) {
      Rejection why;
      protocol::refuse(why,
                       e == WaypointError::kQueueFull ? protocol::Refusal::kFull
                                                      : protocol::Refusal::kOutOfRange,
                       "WAYPOINT %lld: %s", static_cast<long long>(w.waypoint.id), to_string(e));
      reject(why);
    }
  }
}

void Daemon::read() noexcept {
  read_states();
  read_rejections();
  // Lockstep: inputs wait for the read of the cycle they go into (not one woken by a repeated
  // STATE), so an obstacle's lead is always to that cycle's STATE, as a replay applies it.
  if (!lockstep_ || !started_ || new_state_) read_inputs();
  if (replay_clock_ != nullptr) adopt_full_refusals();
}

// After this read's own refusals, so that those a replay makes as the live run did (the
// controller's full waypoint queue) are not counted twice. The text is the live one: it is the
// last rejection whichever came last.
void Daemon::adopt_full_refusals() noexcept {
  const auto full = static_cast<std::size_t>(protocol::wire(protocol::Refusal::kFull));
  const std::int64_t missing = replay_clock_->full_refusals - refusals_[full];
  if (missing <= 0) return;
  refusals_[full] += missing;
  rejected_ += missing;
  adopted_refusals_ += missing;
  set_last_rejection(replay_clock_->last_rejection);
}

void Daemon::read_inputs() noexcept {
  // Waypoints wait in their ring until the controller has a state to start from: reset() would
  // forget them.
  if (started_) read_waypoints();
  ObstacleInput o;
  while (io_->pop_obstacle(o)) {
    if (o.action == protocol::ObstacleAction::kSet) {
      apply_set(o, io_->popped_set());
      io_->release_set();
    } else {
      apply_obstacle(o);
    }
  }
}

void Daemon::apply_set(const ObstacleInput& o, std::span<Shape> shapes) noexcept {
  // Moved on from the time it holds at to the newest STATE, as the sim does (in place: the
  // buffer is released after this).
  const Eigen::Vector3d lead = config::obstacle_lead(o.utime, state_.utime) * o.velocity;
  for (Shape& s : shapes) s.pose.translation() += lead;
  const ObstacleStatus result =
      controller_->collision_world().set_obstacle_set(o.id, shapes, o.velocity);
  if (result == ObstacleStatus::kOk) {
    set_moved_[static_cast<std::size_t>(o.id)] = true;
  } else {
    Rejection why;
    protocol::refuse(why,
                     result == ObstacleStatus::kBadSet ? protocol::Refusal::kUnknownId
                                                       : protocol::Refusal::kBadSize,
                     "OBSTACLE SET %d: %s", o.id, obstacle_status_name(result));
    reject(why);
  }
}

Daemon::ObstacleId* Daemon::find_obstacle(int sender) noexcept {
  for (ObstacleId& e : obstacle_ids_) {
    if (e.sender == sender) return &e;
  }
  return nullptr;
}

void Daemon::add_obstacle(const ObstacleInput& o, ObstacleId* known) noexcept {
  CollisionWorld& world = controller_->collision_world();
  // ADD of an id in use replaces that obstacle: a sender may repeat its ADD safely.
  if (known != nullptr) {
    world.remove_obstacle(known->world);
    *known = ObstacleId{};
  }
  // Moved on from the time it holds at to the newest STATE, as the sim does.
  Eigen::Isometry3d pose = o.pose;
  pose.translation() += config::obstacle_lead(o.utime, state_.utime) * o.velocity;
  int id = -1;
  const ObstacleStatus result = world.add_obstacle(o.shape, pose, o.velocity, id);
  Rejection why;
  if (result == ObstacleStatus::kOk) {
    const auto slot = static_cast<std::size_t>(id) % obstacle_ids_.size();
    obstacle_ids_[slot] = ObstacleId{o.id, id};
    slot_moved_[slot] = true;
  } else if (result == ObstacleStatus::kFull) {
    protocol::refuse(why, protocol::Refusal::kFull, "OBSTACLE %d: all %zu slots in use", o.id,
                     obstacle_ids_.size());
    reject(why);
  } else {
    protocol::refuse(why, protocol::Refusal::kBadSize, "OBSTACLE %d: %s", o.id,
                     obstacle_status_name(result));
    reject(why);
  }
}

void Daemon::apply_obstacle(const ObstacleInput& o) noexcept {
  using A = protocol::ObstacleAction;
  CollisionWorld& world = controller_->collision_world();
  if (o.action == A::kClear) {
    for (ObstacleId& e : obstacle_ids_) {
      if (e.sender >= 0) world.remove_obstacle(e.world);
      e = ObstacleId{};
    }
    for (int set = 0; set < world.num_obstacle_sets(); ++set) {
      world.set_obstacle_set(set, {}, Eigen::Vector3d::Zero());
    }
    return;
  }
  ObstacleId* known = find_obstacle(o.id);
  if (o.action == A::kAdd) return add_obstacle(o, known);
  ObstacleStatus result = ObstacleStatus::kUnknownId;
  if (known == nullptr) {
    result = ObstacleStatus::kUnknownId;
  } else if (o.action == A::kMove) {
    Eigen::Isometry3d pose = o.pose;
    pose.translation() += config::obstacle_lead(o.utime, state_.utime) * o.velocity;
    result = world.move_obstacle(known->world, pose, o.velocity);
    if (result == ObstacleStatus::kOk) {
      slot_moved_[static_cast<std::size_t>(known->world) % obstacle_ids_.size()] = true;
    }
  } else if (o.action == A::kRemove) {
    result = world.remove_obstacle(known->world);
    *known = ObstacleId{};
  } else if (o.action == A::kAttach) {
    result = world.attach_obstacle(known->world, o.arm, o.link);
  } else if (o.action == A::kDetach) {
    result = world.detach_obstacle(known->world);
  }
  if (result != ObstacleStatus::kOk) {
    const protocol::Refusal code = result == ObstacleStatus::kUnknownId
                                       ? protocol::Refusal::kUnknownId
                                       : protocol::Refusal::kAttachment;
    Rejection why;
    protocol::refuse(why, code, "OBSTACLE %d: %s", o.id, obstacle_status_name(result));
    reject(why);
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
  measure();
  if (stale_ || resync_) {
    // The arm may have moved while nobody listened (a restart, an e-stop, hand-guiding).
    std::fprintf(stderr, "ikinqp-daemon: %s: reference resynced to the measured joints\n",
                 stale_ ? "STATE fresh again" : "new STATE stream");
    controller_->resync(q_measured_);
    ++resyncs_;
    stale_ = resync_ = false;
  }
  CycleInput input;
  new (&input.q_measured) Eigen::Map<const Eigen::VectorXd>(q_measured_.data(), q_measured_.size());
  if (replay_clock_ != nullptr) {
    input.time_caps = std::span(replay_clock_->time_caps)
                          .first(static_cast<std::size_t>(replay_clock_->num_time_caps));
  }
  outcome_ = controller_->update(input);
  if (outcome_ == CycleOutcome::kTrackingFault) ++resyncs_;
  controller_ran_ = true;
  ++cycle_;
  cycled_step_ = state_.step;
  new_state_ = false;
  status_outcome_ = protocol::wire(outcome_);
  reason_ = controller_->stats().reason;
  note_obstacle_jumps();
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

void Daemon::note_obstacle_jumps() noexcept {
  const CollisionWorld& world = controller_->collision_world();
  const double d_buff = controller_->settings().d_buff;
  int worst = -1;  // the deepest pair an obstacle update (ADD, MOVE, SET) took below d_buff
  for (int k = 0; k < world.num_pairs(); ++k) {
    const PairState& p = world.pair(k);
    const double d = p.distance;
    const double last = p.previous_distance;  // +inf: not near at the last cycle
    const auto moved = [&](const BodyRef& b) {
      const auto i = static_cast<std::size_t>(b.index);
      return (b.kind == BodyKind::kObstacle && slot_moved_[i]) ||
             (b.kind == BodyKind::kObstacleSet && set_moved_[i]);
    };
    if (d < d_buff && !(last < d_buff) && (moved(p.body_a) || moved(p.body_b)) &&
        (worst < 0 || d < world.pair(worst).distance)) {
      worst = k;
    }
  }
  if (worst >= 0) {
    ++obstacle_jumps_;
    pair_name(worst, last_obstacle_jump_);
  }
  std::fill(slot_moved_.begin(), slot_moved_.end(), false);
  std::fill(set_moved_.begin(), set_moved_.end(), false);
}

void Daemon::pair_name(int k, std::string& out) const noexcept {
  const PairState& p = controller_->collision_world().pair(k);
  pair_name(p.body_a, p.body_b, out);
}

void Daemon::pair_name(const BodyRef& a, const BodyRef& b, std::string& out) const noexcept {
  char text[2 * protocol::kMaxNameLength + 2];
  std::size_t n = 0;
  const auto side = [&](const BodyRef& body, std::string_view name) {
    const std::size_t room = sizeof(text) - n;
    const int sender = body.kind == BodyKind::kObstacle
                           ? obstacle_ids_[static_cast<std::size_t>(body.index)].sender
                           : -1;
    const int w =
        body.kind == BodyKind::kObstacle && sender >= 0
            ? protocol::obstacle_name(text + n, room, sender)
        : body.kind == BodyKind::kObstacleSet
            ? protocol::obstacle_set_name(text + n, room, body.index, body.element)
            : std::snprintf(text + n, room, "%.*s", static_cast<int>(name.size()), name.data());
    n = std::min(sizeof(text) - 1, n + static_cast<std::size_t>(std::max(0, w)));
  };
  side(a, controller_->body_name(a));
  if (n + 1 < sizeof(text)) text[n++] = '|';
  text[n] = '\0';
  side(b, controller_->body_name(b));
  assign_bounded(out, text);
}

void Daemon::fill_command() noexcept {
  const Eigen::VectorXd& q = controller_->q();
  const Eigen::VectorXd& v = controller_->v();
  const Eigen::VectorXd& a = controller_->a();
  command_.utime = lockstep_ ? state_.utime : write_utime_;
  command_.cycle = cycle_;
  command_.state_step = state_.step;
  for (int k = 0; k < controller_->num_arms(); ++k) {
    ikinqp::arm_command_t& c = command_.arms[static_cast<std::size_t>(k)];
    const int offset = controller_->arm_offset(k);
    for (int j = 0; j < c.dof; ++j) {
      const auto i = static_cast<std::size_t>(j);
      c.q_ref[i] = q[offset + j];
      c.qd_ref[i] = v[offset + j];
      c.qdd_ref[i] = a[offset + j];
    }
  }
}

void Daemon::fill_status() noexcept {
  const CycleStats& st = controller_->stats();
  const bool ran = controller_ran_;
  status_.utime = lockstep_ && started_ ? state_.utime : write_utime_;
  status_.cycle = cycle_;
  status_.outcome = status_outcome_;
  assign_bounded(status_.reason, reason_);
  const QpStatus qp = st.outcome == CycleOutcome::kOk ? st.qp_status : st.fallback_status;
  status_.qp_status = protocol::wire(qp);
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
  status_.pairs_dropped = ran ? st.pairs_dropped : 0;
  status_.min_distance = ran ? st.min_distance : std::numeric_limits<double>::infinity();
  if (ran && st.min_pair >= 0) {
    pair_name(st.min_pair, status_.min_pair);
  } else {
    status_.min_pair.clear();
  }
  status_.deadline_misses = pacer_.misses();
  status_.rejected_inputs = rejected_;
  assign_bounded(status_.last_rejection, last_rejection_.data());
  std::copy(refusals_.begin(), refusals_.end(), status_.refusals.begin());
  status_.state_age = state_age_;
  status_.state_sender = stream_.sender();
  status_.tracking_deviation = ran ? st.tracking_deviation : 0.0;
  status_.resyncs = resyncs_;
  status_.obstacle_jumps = obstacle_jumps_;
  assign_bounded(status_.last_obstacle_jump, last_obstacle_jump_.c_str());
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
  fill_waypoint_outcomes();
  fill_replay_record();
}

void Daemon::fill_waypoint_outcomes() noexcept {
  status_.pairs_inside_buffer = controller_ran_ ? controller_->stats().pairs_inside_buffer : 0;
  for (int k = 0; k < controller_->num_arms(); ++k) {
    const auto i = static_cast<std::size_t>(k);
    const WaypointProgress& p = controller_->waypoint_progress(k);
    status_.waypoint_id[i] = p.id;
    status_.waypoint_progress[i] = p.progress;
    status_.goal_search[i] = protocol::wire(p.goal);
    status_.joint_leg[i] = protocol::leg_wire(p);
    status_.inside_buffer[i] = p.inside_buffer ? 1 : 0;
    status_.waypoint_ends[i] = p.outcomes;
    status_.ended_id[i] = p.outcome_id;
    status_.waypoint_outcome[i] = protocol::wire(p.outcome);
    status_.ended_distance[i] = p.outcome_distance;
    if (p.blocked_by_pair) {
      pair_name(p.blocking_a, p.blocking_b, status_.ended_pair[i]);
    } else {
      status_.ended_pair[i].clear();
    }
  }
}

void Daemon::fill_replay_record() noexcept {
  const auto tag = [&](LcmIo::Channel c) { return io_->popped(c); };
  status_.updates = updates_;
  status_.state_seq = state_tag_.seq;
  status_.state_hash = static_cast<std::int64_t>(state_tag_.hash);
  status_.state_step = started_ ? state_.step : -1;
  status_.waypoint_seq = tag(LcmIo::Channel::kWaypoint).seq;
  status_.waypoint_hash = static_cast<std::int64_t>(tag(LcmIo::Channel::kWaypoint).hash);
  status_.obstacle_seq = tag(LcmIo::Channel::kObstacle).seq;
  status_.obstacle_hash = static_cast<std::int64_t>(tag(LcmIo::Channel::kObstacle).hash);
  // Solves stopped by their time cap: the one thing in a cycle that depends on the machine.
  const CycleStats& st = controller_->stats();
  set_time_caps(controller_ran_ ? st.num_time_caps : 0);
  for (int i = 0; i < status_.num_time_caps; ++i) {
    const SolveTimeCap& cap = st.time_caps[static_cast<std::size_t>(i)];
    status_.time_cap_solve[static_cast<std::size_t>(i)] = static_cast<std::int8_t>(cap.solve);
    status_.time_cap_step[static_cast<std::size_t>(i)] = cap.step;
  }
}

void Daemon::set_time_caps(int count) noexcept {
  status_.num_time_caps = static_cast<std::int8_t>(count);
  status_.time_cap_solve.resize(static_cast<std::size_t>(count));  // within the set-up capacity
  status_.time_cap_step.resize(static_cast<std::size_t>(count));
}

template <typename Message>
void Daemon::publish(const std::string& channel, const Message& msg) noexcept {
  const int size = msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
  if (size < 0 || !io_->publish(channel, buffer_.data(), size)) ++publish_failures_;
}

void Daemon::write() noexcept {
  write_utime_ = replay_clock_ != nullptr ? replay_clock_->utime : realtime_us();
  // No COMMAND while STATE is stale: the robot holds on its own once COMMAND stops (as when the
  // daemon dies), and a restarted one, heard but not adopted yet, must not be driven toward a
  // reference computed for the stream that died.
  if (started_ && status_outcome_ != ikinqp::status_t::STALE_STATE) {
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
    const std::int64_t taken = state_.received_ns;  // changes when read() takes a followed STATE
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
    } else if (woke && state_.received_ns != taken) {
      // The same STATE again (the sim repeats it while it waits): the COMMAND may have been
      // lost, so send it again rather than run a cycle the sim will not step for. A refused
      // STATE (another sender) is no reason to send.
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
