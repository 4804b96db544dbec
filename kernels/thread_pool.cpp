// The pool behind parallel_for (parallel_for.h): workers that start on their own share of a
// call's tasks and then take what is left of the others'.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <system_error>
#include <thread>

#include "omni/kernels/parallel_for.h"

namespace omni::kernels {
namespace {

using Clock = std::chrono::steady_clock;

// How long a worker that has just run tasks polls for the next call before it sleeps: one
// kernel's loops follow each other within microseconds, a model's kernels within tens; between
// runs of a model the workers sleep. And how long a caller whose own tasks are done polls
// for the workers still running theirs before it sleeps.
constexpr auto kIdlePoll = std::chrono::microseconds(200);
constexpr auto kFinishPoll = std::chrono::microseconds(50);

// Polls word until done(value) holds: for `poll`, yielding the core between looks (on the
// 2-core machines we measure on, a pause loop slows the thread on the other core by up to
// 25% at times, and under a busy machine it keeps the core from the thread with the work),
// then sleeping until the word changes.
template <class Done>
uint64_t wait_for(const std::atomic<uint64_t>& word, std::chrono::microseconds poll, Done&& done) {
  const auto poll_end = Clock::now() + poll;
  for (int looks = 1;; ++looks) {
    const uint64_t value = word.load(std::memory_order_acquire);
    if (done(value)) return value;
    if (looks % 16 != 0 || Clock::now() < poll_end) {
      std::this_thread::yield();
    } else {
      word.wait(value, std::memory_order_acquire);
    }
  }
}

// A runner's tasks [begin, end) in one word, taken from the front by their runner and from
// the back by the others, by compare-exchange.
uint64_t pack(int64_t begin, int64_t end) { return static_cast<uint64_t>(begin) | static_cast<uint64_t>(end) << 32; }
int64_t begin_of(uint64_t range) { return static_cast<int64_t>(range & 0xffffffffu); }
int64_t end_of(uint64_t range) { return static_cast<int64_t>(range >> 32); }

class Pool {
 public:
  // Never destroyed: a worker may still be waiting when the process exits.
  static Pool& instance() {
    static Pool* pool = new Pool;
    return *pool;
  }

  bool try_acquire() { return !busy_.exchange(true, std::memory_order_acquire); }
  void release() { busy_.store(false, std::memory_order_release); }

  // The caller holds the pool (try_acquire).
  void run(int runners, int64_t count, const int64_t* bounds, TaskFn fn, void* context) {
    for (; workers_ < runners - 1; ++workers_) {
      try {
        std::thread(&Pool::work_forever, this, workers_ + 1).detach();
      } catch (const std::system_error&) {
        break;  // no more threads to be had: fewer runners, the shares of the rest taken as usual
      }
    }
    // No worker is inside the pool now (the last call waited for all to leave), so these
    // writes race with nobody; the ticket's store publishes them.
    fn_ = fn;
    context_ = context;
    grain_ = std::max<int64_t>(1, count / runners / 8);
    for (int r = 0; r < runners; ++r) shares_[r].range.store(pack(bounds[r], bounds[r + 1]), std::memory_order_relaxed);
    const uint64_t call = (ticket_.load(std::memory_order_relaxed) >> kCallShift) + 1;
    ticket_.store(call << kCallShift | static_cast<uint64_t>(runners) << kRunnersShift, std::memory_order_release);
    ticket_.notify_all();
    run_tasks(0, runners);
    // Every task is taken: close the call to workers not in it yet, wait for those inside.
    ticket_.fetch_or(kClosed, std::memory_order_acq_rel);
    wait_for(ticket_, kFinishPoll, [](uint64_t ticket) { return (ticket & kInside) == 0; });
  }

 private:
  // ticket_: the call's number, how many runners it wants, whether it is closed to workers
  // that have not joined it, and how many workers are inside it.
  static constexpr int kCallShift = 32, kRunnersShift = 24;
  static constexpr uint64_t kClosed = uint64_t{1} << 23, kInside = kClosed - 1;

  struct alignas(64) Share {
    std::atomic<uint64_t> range{0};
  };

  // Takes up to grain_ tasks off the front (or the back) of runner's share.
  bool take(int runner, bool front, int64_t& begin, int64_t& end) {
    std::atomic<uint64_t>& share = shares_[runner].range;
    uint64_t range = share.load(std::memory_order_relaxed);
    for (;;) {
      const int64_t b = begin_of(range), e = end_of(range);
      if (b >= e) return false;
      const int64_t cut = front ? std::min(e, b + grain_) : std::max(b, e - grain_);
      if (share.compare_exchange_weak(range, front ? pack(cut, e) : pack(b, cut), std::memory_order_relaxed)) {
        begin = front ? b : cut;
        end = front ? cut : e;
        return true;
      }
    }
  }

  // Runner `slot`'s part of a call: its own share from the front, then the others' from the back.
  void run_tasks(int slot, int runners) {
    int64_t begin = 0, end = 0;
    for (int k = 0; k < runners; ++k) {
      const int runner = (slot + k) % runners;
      while (take(runner, runner == slot, begin, end)) {
        for (int64_t i = begin; i < end; ++i) fn_(context_, i, slot);
      }
    }
  }

  void work_forever(int slot) {
    uint64_t seen = 0;  // the last call this worker joined or passed over
    std::chrono::microseconds poll{0};
    for (;;) {
      uint64_t ticket = wait_for(ticket_, poll, [&](uint64_t ticket) { return ticket >> kCallShift != seen; });
      poll = std::chrono::microseconds{0};
      const int runners = static_cast<int>(ticket >> kRunnersShift & 0xff);
      if ((ticket & kClosed) || slot >= runners) {
        seen = ticket >> kCallShift;
        continue;
      }
      if (!ticket_.compare_exchange_strong(ticket, ticket + 1, std::memory_order_acquire)) continue;
      seen = ticket >> kCallShift;
      run_tasks(slot, runners);
      ticket_.fetch_sub(1, std::memory_order_release);
      ticket_.notify_all();  // the caller may be asleep waiting for the last worker
      poll = kIdlePoll;
    }
  }

  std::atomic<uint64_t> ticket_{0};
  std::atomic<bool> busy_{false};
  int workers_ = 0;
  // The call in progress: written by its caller while no worker is inside.
  TaskFn fn_ = nullptr;
  void* context_ = nullptr;
  int64_t grain_ = 1;
  Share shares_[kMaxThreads];
};

}  // namespace

void run_parallel(int threads, int64_t count, const int64_t* bounds, TaskFn fn, void* context) noexcept {
  Pool& pool = Pool::instance();
  if (threads <= 1 || count > INT32_MAX || !pool.try_acquire()) {
    for (int64_t i = 0; i < count; ++i) fn(context, i, 0);
    return;
  }
  pool.run(std::min(threads, kMaxThreads), count, bounds, fn, context);
  pool.release();
}

}  // namespace omni::kernels
