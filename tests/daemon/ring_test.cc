#include "spsc_ring.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <thread>
#include <vector>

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

// Buffers beside a ring: a buffer is reused only once released; every payload arrives intact
// through two threads, the ring value carrying the buffer's index.
TEST(SpscBuffers, FullUntilReleasedAndIntactAcrossThreads) {
  SpscBuffers<std::int64_t> buffers(3, 100);
  for (std::int64_t k = 0; k < 3; ++k) {
    ASSERT_EQ(buffers.next(), k);
    buffers.commit();
  }
  EXPECT_EQ(buffers.next(), -1);
  buffers.release(1);  // the first two
  EXPECT_EQ(buffers.next(), 3);
  buffers.release(2);

  struct Index {
    std::int64_t buffer = -1, seq = 0;
  };
  SpscRing<Index, 4> ring;
  constexpr std::int64_t kCount = 20000;
  std::thread producer([&] {
    for (std::int64_t i = 0; i < kCount;) {
      const std::int64_t b = buffers.next();
      if (b < 0) continue;
      std::vector<std::int64_t>& v = buffers.at(b);
      for (std::int64_t& x : v) x = i;
      if (!ring.push({b, i})) continue;
      buffers.commit();
      ++i;
    }
  });
  Index in;
  for (std::int64_t expected = 0; expected < kCount;) {
    if (!ring.pop(in)) continue;
    ASSERT_EQ(in.seq, expected);
    for (std::int64_t x : buffers.at(in.buffer)) ASSERT_EQ(x, expected);
    buffers.release(in.buffer);
    ++expected;
  }
  producer.join();
}

}  // namespace
}  // namespace ikinqp::daemon
