// The kernels' one way to use several threads: parallel_for(threads, count, task) runs
// task(i) for every i in [0, count) on the calling thread and up to threads - 1 workers of a
// process-wide pool.
//
// Each runner starts on a contiguous share of the tasks (equal counts, or equal costs with
// parallel_for_balanced: a thread keeps the data it produced in the loop before) and, once
// its share is done, takes tasks from the end of the others'. So a runner the OS does not
// schedule (a busy machine) leaves its share to the others instead of holding everyone up,
// and the call returns as soon as every task has run: a worker that never woke up is not
// waited for. Idle workers poll for the next call for a bounded time, yielding the core,
// then sleep.
//
// What a task computes must not depend on which thread runs it or when: each task writes
// its own outputs, so results are bitwise the same at any thread count. A task may ask for
// its runner's slot (task(i, slot), slot in [0, threads)): two tasks running at the same
// time never share a slot, so per-slot scratch needs no locking. A call from inside a task,
// or while another thread's call holds the pool, runs its tasks on the calling thread alone.
// Tasks must not throw.
#pragma once

#include <algorithm>
#include <cstdint>
#include <type_traits>

#include "omni/kernels/balanced_share.h"

namespace omni::kernels {

using TaskFn = void (*)(void* context, int64_t task, int slot);

// Runs fn(context, i, slot) for i in [0, count). `bounds` holds threads + 1 increasing task
// numbers from 0 to count: runner r starts on [bounds[r], bounds[r + 1]).
void run_parallel(int threads, int64_t count, const int64_t* bounds, TaskFn fn, void* context) noexcept;

namespace detail {

template <class Task>
void call(Task& task, int64_t i, int slot) {
  if constexpr (std::is_invocable_v<Task&, int64_t, int>) {
    task(i, slot);
  } else {
    task(i);
  }
}

template <class Task>
void run_with_bounds(int threads, int64_t count, const int64_t* bounds, Task& task) {
  run_parallel(
      threads, count, bounds, [](void* context, int64_t i, int slot) { call(*static_cast<Task*>(context), i, slot); },
      &task);
}

}  // namespace detail

// The most runners one call uses (more threads are capped to this).
inline constexpr int kMaxThreads = 64;

template <class Task>
void parallel_for(int threads, int64_t count, Task&& task) {
  if (threads > kMaxThreads) threads = kMaxThreads;
  if (threads <= 1 || count <= 1) {
    for (int64_t i = 0; i < count; ++i) detail::call(task, i, 0);
    return;
  }
  int64_t bounds[kMaxThreads + 1];
  for (int r = 0; r <= threads; ++r) bounds[r] = count * r / threads;
  detail::run_with_bounds(threads, count, bounds, task);
}

// As parallel_for, with shares of about equal cost (balanced_share) instead of equal counts.
template <class Cost, class Task>
void parallel_for_balanced(int threads, int64_t count, Cost&& cost, Task&& task) {
  if (threads > kMaxThreads) threads = kMaxThreads;
  if (threads <= 1 || count <= 1) {
    for (int64_t i = 0; i < count; ++i) detail::call(task, i, 0);
    return;
  }
  int64_t bounds[kMaxThreads + 1];
  for (int r = 0; r < threads; ++r) bounds[r] = balanced_share(count, r, threads, cost).first;
  bounds[threads] = count;
  // A runner with no task of its own starts where the next one does.
  for (int r = threads - 1; r >= 0; --r) bounds[r] = std::min(bounds[r], bounds[r + 1]);
  detail::run_with_bounds(threads, count, bounds, task);
}

}  // namespace omni::kernels
