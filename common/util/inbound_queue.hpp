#pragma once
// The one hand-off from a callback thread (a DDS listener, a socket reader) to a service's own
// loop thread, used by every service instead of its own mutex + deque:
//
//   util::Doorbell bell;                               // one per consumer thread
//   util::InboundQueue<msg::TrunkAngle> trunk(64, &bell), ...;
//   on_sample = [&](const msg::TrunkAngle& s) { trunk.push(s); };      // callback thread
//   while (running) { bell.wait_for(period); trunk.drain(batch); ... }  // loop thread
//
// Bounded: a flood drops the oldest items (counted), it never grows memory or blocks the
// producer. The slots are allocated once, at construction. The lock is held only to move one
// item in or out: never across a DDS call, a log call or a wait of the producer's.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace ceac::util {

/// Wakes one consumer thread when any of its queues (or an event such as a missed deadline)
/// has something for it. A ring is kept until the next wait, so none is lost.
class Doorbell {
 public:
  /// Any thread.
  void ring() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      rung_ = true;
    }
    cv_.notify_one();
  }
  /// The consumer: returns true at once if rung since the last wait, else waits up to
  /// `timeout` for a ring. Clears the ring.
  template <typename Rep, typename Period>
  bool wait_for(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    const bool rung = cv_.wait_for(lock, timeout, [this] { return rung_; });
    rung_ = false;
    return rung;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool rung_ = false;
};

template <typename T>
class InboundQueue {
 public:
  /// `capacity` items at most are pending; `doorbell` (optional, outlives the queue) is rung
  /// on every push. Throws std::invalid_argument for a zero capacity.
  explicit InboundQueue(size_t capacity, Doorbell* doorbell = nullptr)
      : slots_(capacity), doorbell_(doorbell) {
    if (capacity == 0) throw std::invalid_argument("InboundQueue: capacity must be > 0");
  }
  InboundQueue(const InboundQueue&) = delete;
  InboundQueue& operator=(const InboundQueue&) = delete;

  /// Producer side. Never blocks beyond the move of one item. Returns false if the queue was
  /// full and the oldest pending item was dropped to make room (counted in dropped()).
  bool push(T item) {
    bool dropped = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (count_ == slots_.size()) {
        head_ = (head_ + 1) % slots_.size();
        --count_;
        dropped = true;
      }
      slots_[(head_ + count_) % slots_.size()] = std::move(item);
      ++count_;
    }
    pushed_.fetch_add(1, std::memory_order_relaxed);
    if (dropped) dropped_.fetch_add(1, std::memory_order_relaxed);
    if (doorbell_) doorbell_->ring();
    return !dropped;
  }

  /// Consumer side: appends every pending item to `out`, oldest first, and empties the queue.
  /// Returns how many were taken. Reserve `out` to capacity() to keep this allocation-free.
  size_t drain(std::vector<T>& out) {
    std::lock_guard<std::mutex> lock(mutex_);
    const size_t n = count_;
    for (size_t i = 0; i < n; ++i) out.push_back(std::move(slots_[(head_ + i) % slots_.size()]));
    head_ = (head_ + n) % slots_.size();
    count_ = 0;
    return n;
  }

  size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return count_;
  }
  size_t capacity() const { return slots_.size(); }
  uint64_t pushed() const { return pushed_.load(std::memory_order_relaxed); }
  uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  mutable std::mutex mutex_;
  std::vector<T> slots_;
  size_t head_ = 0;
  size_t count_ = 0;
  Doorbell* doorbell_;
  std::atomic<uint64_t> pushed_{0};
  std::atomic<uint64_t> dropped_{0};
};

}  // namespace ceac::util
