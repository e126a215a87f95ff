#include "spsc_ring.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

namespace ikinqp::daemon {
namespace {

TEST(SpscRing, FifoFullAndEmpty) {
  SpscRing<int, 4> ring;
  int v = 0;
  EXPECT_FALSE(ring.pop(v));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.push(i));
  EXPECT_FALSE(ring.push(99));  // full: the value is not stored
  EXPECT_EQ(ring.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(ring.pop(v));
}

TEST(SpscRing, WrapsAroundManyTimes) {
  SpscRing<std::int64_t, 8> ring;
  std::int64_t v = 0;
  for (std::int64_t i = 0; i < 1000; ++i) {
    ASSERT_TRUE(ring.push(i));
    ASSERT_TRUE(ring.push(-i));
    ASSERT_TRUE(ring.pop(v));
    EXPECT_EQ(v, i);
    ASSERT_TRUE(ring.pop(v));
    EXPECT_EQ(v, -i);
  }
}

struct Payload {
  std::int64_t seq;
  double data[16];
};

// One producer, one consumer: every value arrives once, in order, intact.
TEST(SpscRing, TwoThreadsKeepOrderAndContent) {
  SpscRing<Payload, 16> ring;
  constexpr std::int64_t kCount = 50000;
  std::thread producer([&] {
    for (std::int64_t i = 0; i < kCount;) {
      Payload p{};
      p.seq = i;
      for (double& d : p.data) d = static_cast<double>(i);
      if (ring.push(p)) ++i;
    }
  });
  std::int64_t expected = 0;
  Payload p{};
  while (expected < kCount) {
    if (!ring.pop(p)) continue;
    ASSERT_EQ(p.seq, expected);
    for (double d : p.data) ASSERT_EQ(d, static_cast<double>(expected));
    ++expected;
  }
  producer.join();
  EXPECT_FALSE(ring.pop(p));
}

}  // namespace
}  // namespace ikinqp::daemon
