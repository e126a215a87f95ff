#include "lcm_io.h"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "ikinqp_protocol/lcm_url.h"

namespace ikinqp::daemon {

std::int64_t monotonic_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

void InputTag::add(const void* data, int size) noexcept {
  ++seq;
  const auto* p = static_cast<const unsigned char*>(data);
  for (int i = 0; i < size; ++i) hash = (hash ^ p[i]) * 1099511628211ULL;
}

LcmIo::LcmIo(const std::string& url, const config::Scenario& scenario)
    : sets_(kSetBuffers,
            static_cast<std::size_t>(std::max(0, scenario.controller.obstacle_set_capacity))),
      channels_(scenario.lcm),
      lcm_(url),
      decoder_(scenario) {
  if (!lcm_.good()) throw std::runtime_error("cannot start LCM on '" + url + "'");
  // LCM's default queue would drop a burst unseen (ikinqp_protocol/lcm_url.h).
  for (lcm::Subscription* sub :
       {lcm_.subscribeFunction(channels_.state_channel, &LcmIo::on_state, this),
        lcm_.subscribeFunction(channels_.waypoint_channel, &LcmIo::on_waypoint, this),
        lcm_.subscribeFunction(channels_.obstacle_channel, &LcmIo::on_obstacle, this)}) {
    sub->setQueueCapacity(protocol::kLcmQueueCapacity);
  }
}

LcmIo::~LcmIo() {
  stop();
}

void LcmIo::start() {
  running_.store(true);
  thread_ = std::thread([this] { receive_loop(); });
}

void LcmIo::stop() noexcept {
  running_.store(false);
  if (thread_.joinable()) thread_.join();
}

void LcmIo::receive_loop() noexcept {
  while (running_.load(std::memory_order_relaxed)) {
    if (lcm_.handleTimeout(50) < 0) {
      if (!failed_.exchange(true)) std::fprintf(stderr, "ikinqp-daemon: LCM receive failed\n");
      return;
    }
  }
}

void LcmIo::on_state(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmIo* self) {
  self->on_packet(Channel::kState, rbuf->data, static_cast<int>(rbuf->data_size));
}
void LcmIo::on_waypoint(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmIo* self) {
  self->on_packet(Channel::kWaypoint, rbuf->data, static_cast<int>(rbuf->data_size));
}
void LcmIo::on_obstacle(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmIo* self) {
  self->on_packet(Channel::kObstacle, rbuf->data, static_cast<int>(rbuf->data_size));
}

void LcmIo::reject(const Rejection& why) noexcept {
  if (!rejections_.push(why)) {
    lost_[static_cast<std::size_t>(protocol::wire(why.code))].fetch_add(1,
                                                                        std::memory_order_relaxed);
  }
}

void LcmIo::on_packet(Channel channel, const void* data, int size) noexcept {
  using protocol::Refusal;
  using protocol::refuse;
  Rejection why;
  InputTag& tag = received_[static_cast<int>(channel)];
  tag.add(data, size);
  switch (channel) {
    case Channel::kState: {
      Tagged<StateInput> s{{}, tag};
      if (!decoder_.decode_state(data, size, s.value, why)) break;
      s.value.received_ns = monotonic_ns();
      if (!states_.push(s)) {
        refuse(why, Refusal::kFull, "STATE: queue full (cycle thread stalled), step %lld dropped",
               static_cast<long long>(s.value.step));
        break;
      }
      state_arrived_.release();
      return;
    }
    case Channel::kWaypoint: {
      Tagged<WaypointInput> w{{}, tag};
      if (!decoder_.decode_waypoint(data, size, w.value, why)) break;
      if (!waypoints_.push(w)) {
        refuse(why, Refusal::kFull, "WAYPOINT %lld: queue full",
               static_cast<long long>(w.value.waypoint.id));
        break;
      }
      return;
    }
    case Channel::kObstacle: {
      Tagged<ObstacleInput> o{{}, tag};
      if (!decoder_.decode_obstacle(data, size, o.value, why)) break;
      const bool set = o.value.action == protocol::ObstacleAction::kSet;
      if (set) {
        o.set_buffer = sets_.next();
        if (o.set_buffer < 0) {
          refuse(why, Refusal::kFull, "OBSTACLE SET %d: %zu sets already queued", o.value.id,
                 kSetBuffers);
          break;
        }
        const std::span<const Shape> shapes = decoder_.set_shapes(o.value.set_size);
        std::copy(shapes.begin(), shapes.end(), sets_.at(o.set_buffer).begin());
      }
      if (!obstacles_.push(o)) {
        refuse(why, Refusal::kFull, "OBSTACLE %d: queue full", o.value.id);
        break;
      }
      if (set) sets_.commit();
      return;
    }
  }
  reject(why);
}

bool LcmIo::pop_obstacle(ObstacleInput& out) noexcept {
  if (!obstacles_.pop(popped_obstacle_)) return false;
  out = popped_obstacle_.value;
  popped_[static_cast<int>(Channel::kObstacle)] = popped_obstacle_.tag;
  return true;
}

std::span<Shape> LcmIo::popped_set() noexcept {
  if (popped_obstacle_.set_buffer < 0) return {};
  return {sets_.at(popped_obstacle_.set_buffer).data(),
          static_cast<std::size_t>(popped_obstacle_.value.set_size)};
}

void LcmIo::release_set() noexcept {
  if (popped_obstacle_.set_buffer >= 0) sets_.release(popped_obstacle_.set_buffer);
  popped_obstacle_.set_buffer = -1;
}

bool LcmIo::wait_state(double timeout_s) noexcept {
  return state_arrived_.try_acquire_for(std::chrono::duration<double>(timeout_s));
}

bool LcmIo::publish(const std::string& channel, const std::uint8_t* data, int size) noexcept {
  return lcm_.publish(channel, data, static_cast<unsigned int>(size)) == 0;
}

}  // namespace ikinqp::daemon
