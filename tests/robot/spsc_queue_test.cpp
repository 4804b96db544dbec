// The loop's single-producer/single-consumer hand-off: FIFO order, full and empty, the
// newest-only read, and a two-thread transfer that loses and reorders nothing.
#include <gtest/gtest.h>

#include <cstdint>
#include <thread>
#include <vector>

#include "loop/spsc_queue.h"

namespace omni::robot {
namespace {

TEST(SpscQueue, FifoFullAndEmpty) {
  SpscQueue<int> q(2, 0);
  EXPECT_EQ(q.capacity(), 2u);
  EXPECT_EQ(q.read_slot(), nullptr);
  *q.write_slot() = 1;
  q.publish();
  *q.write_slot() = 2;
  q.publish();
  EXPECT_EQ(q.write_slot(), nullptr);  // full
  EXPECT_EQ(q.size(), 2u);
  EXPECT_EQ(*q.read_slot(), 1);
  q.release();
  *q.write_slot() = 3;
  q.publish();
  EXPECT_EQ(*q.read_slot(), 2);
  q.release();
  EXPECT_EQ(*q.read_slot(), 3);
  q.release();
  EXPECT_EQ(q.read_slot(), nullptr);
  EXPECT_EQ(q.size(), 0u);
}

TEST(SpscQueue, ReadLatestSkipsTheBacklog) {
  SpscQueue<int> q(4, 0);
  EXPECT_EQ(q.read_latest(), nullptr);
  for (int v : {5, 6, 7}) {
    *q.write_slot() = v;
    q.publish();
  }
  int* newest = q.read_latest();
  ASSERT_NE(newest, nullptr);
  EXPECT_EQ(*newest, 7);
  q.release();
  EXPECT_EQ(q.read_slot(), nullptr);
}

TEST(SpscQueue, SlotsKeepTheirBuffers) {
  // Each slot starts as a copy of the prototype: filling one in place reuses its storage.
  SpscQueue<std::vector<float>> q(2, std::vector<float>(16, 0.f));
  std::vector<float>* slot = q.write_slot();
  const float* storage = slot->data();
  slot->assign(16, 1.f);
  EXPECT_EQ(slot->data(), storage);
  q.publish();
  EXPECT_EQ(q.read_slot()->data(), storage);
}

TEST(SpscQueue, TwoThreadsTransferInOrder) {
  constexpr std::uint64_t kCount = 200000;
  SpscQueue<std::uint64_t> q(8, 0);
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kCount;) {
      if (std::uint64_t* slot = q.write_slot()) {
        *slot = i++;
        q.publish();
      } else {
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t expected = 0, out_of_order = 0;
  while (expected < kCount) {
    if (std::uint64_t* slot = q.read_slot()) {
      if (*slot != expected) ++out_of_order;
      ++expected;
      q.release();
    } else {
      std::this_thread::yield();
    }
  }
  producer.join();
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(q.read_slot(), nullptr);
}

}  // namespace
}  // namespace omni::robot
