// A single-producer / single-consumer ring of preallocated slots: the hand-off between two
// loop threads (capture -> policy, policy -> command). The producer fills a slot in place
// (write_slot / publish) and the consumer reads it in place (read_slot / release), so a
// hand-off copies nothing and allocates nothing once the slots have their buffers.
//
// With one thread playing both roles (the simulated scheduler) it is an ordinary FIFO.
#pragma once

#include <atomic>
#include <cstddef>
#include <utility>
#include <vector>

#include "omni/error.h"

namespace omni::robot {

template <typename T>
class SpscQueue {
 public:
  // `capacity` slots, each a copy of `prototype` (so their buffers are allocated here).
  SpscQueue(std::size_t capacity, const T& prototype) : slots_(capacity + 1, prototype) {
    check(capacity > 0, "SpscQueue: capacity must be positive");
  }

  std::size_t capacity() const { return slots_.size() - 1; }

  // Producer: the next free slot, or nullptr when the queue is full. Fill it, then publish().
  T* write_slot() {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (next(head) == tail_.load(std::memory_order_acquire)) return nullptr;
    return &slots_[head];
  }
  void publish() { head_.store(next(head_.load(std::memory_order_relaxed)), std::memory_order_release); }

  // Consumer: the oldest filled slot, or nullptr when empty. Read it, then release().
  T* read_slot() {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return nullptr;
    return &slots_[tail];
  }
  void release() { tail_.store(next(tail_.load(std::memory_order_relaxed)), std::memory_order_release); }

  // Consumer: drops every filled slot but the newest and returns it (nullptr when empty):
  // a stage that only wants the latest data skips the backlog.
  T* read_latest() {
    T* slot = read_slot();
    if (!slot) return nullptr;
    while (true) {
      const std::size_t tail = tail_.load(std::memory_order_relaxed);
      if (next(tail) == head_.load(std::memory_order_acquire)) return slot;
      release();
      slot = read_slot();
    }
  }

  // Consumer-side count of filled slots (a snapshot).
  std::size_t size() const {
    const std::size_t head = head_.load(std::memory_order_acquire), tail = tail_.load(std::memory_order_acquire);
    return head >= tail ? head - tail : head + slots_.size() - tail;
  }

 private:
  std::size_t next(std::size_t i) const { return i + 1 == slots_.size() ? 0 : i + 1; }

  std::vector<T> slots_;
  // Each index on its own cache line: the two threads write different ones.
  alignas(64) std::atomic<std::size_t> head_{0};  // written by the producer
  alignas(64) std::atomic<std::size_t> tail_{0};  // written by the consumer
};

}  // namespace omni::robot
