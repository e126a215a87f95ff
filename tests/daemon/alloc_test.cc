// The daemon's cycle does not allocate: every malloc of the test thread is counted (glibc's
// allocator is interposed) while read(), update() and write() run on memq://, with STATE,
// waypoints and obstacles arriving. Publishing through memq:// allocates inside LCM (it queues a
// copy); write() is allowed exactly what two bare publishes of the same sizes cost.
#include <gtest/gtest.h>

#include <cstdlib>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/waypoint_t.hpp>
#include <vector>

#include "daemon.h"
#include "daemon_test_util.h"
#include "ikinqp_common/scenario.h"
#include "sanitizers.h"

namespace {
thread_local bool t_counting = false;
thread_local long t_allocations = 0;
}  // namespace

// Under AddressSanitizer the allocator stays ASan's and the test skips itself (sanitizers.h).
#if !IKINQP_TEST_ASAN
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {
void count() noexcept {
  if (t_counting) ++t_allocations;
}
}  // namespace

// operator new goes through malloc, so these catch C++, Eigen and C allocations alike.
extern "C" void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
  count();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
extern "C" void* memalign(std::size_t alignment, std::size_t n) {
  count();
  return __libc_memalign(alignment, n);
}
extern "C" void* aligned_alloc(std::size_t alignment, std::size_t n) {
  count();
  return __libc_memalign(alignment, n);
}
extern "C" int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  count();
  *out = __libc_memalign(alignment, n);
  return *out == nullptr ? 12 /* ENOMEM */ : 0;
}
#endif  // !IKINQP_TEST_ASAN

namespace ikinqp::daemon {
namespace {

struct Counter {
  explicit Counter(long& out) : out_(out) {
    t_allocations = 0;
    t_counting = true;
  }
  ~Counter() {
    t_counting = false;
    out_ += t_allocations;
  }
  long& out_;
};

using testing::encode;

TEST(DaemonCycle, DoesNotAllocate) {
  IKINQP_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  config::Scenario sc =
      config::load_scenario(std::string(IKINQP_SOURCE_DIR) + "/config/scenario2_sphere.yaml");
  sc.controller.obstacle_sets = 1;
  sc.controller.obstacle_set_capacity = 64;
  Daemon d(sc, testing::memq_lockstep(sc));
  const config::ArmConfig& arm = sc.arms.front();

  ikinqp::state_t state = testing::resting_state(arm);

  // Obstacle sets of 1 .. 64 spheres beside the arm, replaced every 200 cycles.
  ikinqp::obstacle_t set{};
  set.action = ikinqp::obstacle_t::SET;
  set.orientation[0] = 1.0;
  set.velocity[2] = 0.01;
  const auto fill_set = [&set](int n, int c) {
    set.shapes.assign(static_cast<std::size_t>(n), std::int8_t{ikinqp::obstacle_t::SPHERE});
    set.positions.clear(), set.orientations.clear(), set.sizes.clear();
    for (int i = 0; i < n; ++i) {
      set.positions.insert(set.positions.end(), {0.7, -0.3 + 0.01 * i, 0.3 + 1e-5 * c});
      set.orientations.insert(set.orientations.end(), {1.0, 0.0, 0.0, 0.0});
      set.sizes.insert(set.sizes.end(), {0.02, 0.0, 0.0});
    }
    set.num_primitives = n;
    set.num_position_values = 3 * n;
    set.num_orientation_values = 4 * n;
    set.num_size_values = 3 * n;
  };

  ikinqp::waypoint_t wp;
  wp.utime = 0;
  wp.arm = arm.name;
  wp.orientation[0] = 1.0, wp.orientation[1] = wp.orientation[2] = wp.orientation[3] = 0.0;
  wp.duration = 0.2;
  wp.mode = ikinqp::waypoint_t::APPEND;

  ikinqp::obstacle_t ob{};
  ob.utime = 0;
  ob.id = 5;
  ob.shape = ikinqp::obstacle_t::SPHERE;
  ob.orientation[0] = 1.0, ob.orientation[1] = ob.orientation[2] = ob.orientation[3] = 0.0;
  for (int k = 0; k < 3; ++k) ob.velocity[k] = ob.size[k] = 0.0;
  ob.size[0] = 0.05;

  long reads = 0, updates = 0, writes = 0, bare = 0;
  int last_set = 0;  // primitives of the last SET sent
  constexpr int kCycles = 3000;
  for (int c = 0; c < kCycles; ++c) {
    // The receive path (normally the receive thread; allowed to allocate) feeds the rings.
    state.step = c;
    state.utime = 1000 * c;
    const auto sb = encode(state);
    d.io().on_packet(LcmIo::Channel::kState, sb.data(), static_cast<int>(sb.size()));
    if (c % 100 == 1) {
      wp.id = c;
      wp.position[0] = 0.45 + 0.001 * (c % 7), wp.position[1] = 0.1, wp.position[2] = 0.45;
      const auto wb = encode(wp);
      d.io().on_packet(LcmIo::Channel::kWaypoint, wb.data(), static_cast<int>(wb.size()));
      wp.arm = "nobody";  // and a rejected one, every time
      const auto bad = encode(wp);
      wp.arm = arm.name;
      d.io().on_packet(LcmIo::Channel::kWaypoint, bad.data(), static_cast<int>(bad.size()));
    }
    if (c % 250 == 3) {
      ob.action = c % 500 == 3 ? ikinqp::obstacle_t::ADD : ikinqp::obstacle_t::MOVE;
      ob.position[0] = 0.8, ob.position[1] = -0.5 + 1e-4 * c, ob.position[2] = 0.3;
      const auto obb = encode(ob);
      d.io().on_packet(LcmIo::Channel::kObstacle, obb.data(), static_cast<int>(obb.size()));
    }
    if (c % 200 == 7) {
      last_set = 1 + (c * 7) % 64;
      fill_set(last_set, c);
      const auto setb = encode(set);
      d.io().on_packet(LcmIo::Channel::kObstacle, setb.data(), static_cast<int>(setb.size()));
    }
    if (c == 0) {  // the first cycle sizes what it sizes: count from the second on
      d.read();
      d.update();
      d.write();
      continue;
    }
    {
      Counter n(reads);
      d.read();
    }
    {
      Counter n(updates);
      d.update();
    }
    {
      Counter n(writes);
      d.write();
    }
  }
  // What two bare memq publishes of the same sizes cost, over as many cycles.
  std::vector<std::uint8_t> command = encode(d.command());
  std::vector<std::uint8_t> status = encode(d.status());
  for (int c = 1; c < kCycles; ++c) {
    Counter n(bare);
    d.io().publish(sc.lcm.command_channel, command.data(), static_cast<int>(command.size()));
    d.io().publish(sc.lcm.status_channel, status.data(), static_cast<int>(status.size()));
  }
  EXPECT_EQ(d.status().outcome, +ikinqp::status_t::OK) << d.status().reason;
  EXPECT_GT(d.status().rejected_inputs, 0);
  EXPECT_EQ(d.status().cycle, kCycles);
  EXPECT_EQ(d.controller().collision_world().obstacle_set_size(0), last_set);
  EXPECT_EQ(reads, 0) << "read() allocated";
  EXPECT_EQ(updates, 0) << "update() (the controller's cycle) allocated";
  EXPECT_EQ(writes, bare) << "write() allocated beyond what LCM's memq transport does";
}

}  // namespace
}  // namespace ikinqp::daemon
