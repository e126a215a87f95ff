// A fixed-capacity single-producer/single-consumer ring of fixed-size values (plain data, Eigen
// fixed-size types): the receive thread pushes, the cycle thread pops; neither blocks nor
// allocates.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace ikinqp::daemon {

template <typename T, std::size_t Capacity>
class SpscRing {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity: a power of two");
  // Copies must not allocate: fixed-size values only (a std::string or a vector is not
  // trivially destructible; Eigen's fixed-size types are).
  static_assert(std::is_trivially_destructible_v<T>, "ring values are fixed-size data");

 public:
  static constexpr std::size_t capacity() noexcept { return Capacity; }

  // Producer side. False (value not stored) when the ring is full.
  bool push(const T& value) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) == Capacity) return false;
    slots_[head & (Capacity - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer side. False when the ring is empty.
  bool pop(T& value) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) == tail) return false;
    value = slots_[tail & (Capacity - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Approximate when the other side is running; exact when it is not.
  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

 private:
  std::array<T, Capacity> slots_{};
  // Separate cache lines: the two sides write different indices.
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

// Payloads too large for a ring value (the primitives of an obstacle set): `count` buffers of
// `size` values, allocated at set-up. The producer fills next() and passes its index along with
// the ring value it pushes (commit() once that push succeeded); the consumer reads at(index) and
// release()s it (and every earlier one) when done.
template <typename T>
class SpscBuffers {  // NOLINT(clang-analyzer-optin.performance.Padding): tail_ on its own line
 public:
  SpscBuffers(std::size_t count, std::size_t size) : buffers_(count, std::vector<T>(size)) {}

  // Producer side: the index of the buffer to fill, -1 when every one is in use.
  std::int64_t next() const noexcept {
    const auto in_use = static_cast<std::size_t>(head_ - tail_.load(std::memory_order_acquire));
    return in_use < buffers_.size() ? head_ : -1;
  }
  void commit() noexcept { ++head_; }

  // Either side, for an index from next() not yet released.
  std::vector<T>& at(std::int64_t index) noexcept {
    return buffers_[static_cast<std::size_t>(index) % buffers_.size()];
  }
  // Consumer side.
  void release(std::int64_t index) noexcept { tail_.store(index + 1, std::memory_order_release); }

 private:
  std::vector<std::vector<T>> buffers_;
  std::int64_t head_ = 0;  // producer only
  alignas(64) std::atomic<std::int64_t> tail_{0};
};

}  // namespace ikinqp::daemon
