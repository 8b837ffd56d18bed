// Pool/Handle: reference counting returns slots to the pool exactly when the last handle
// goes, and handles may be copied and dropped on several threads (run under TSan).
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "executive/base/pool.hpp"

namespace kestrel {
namespace {

TEST(Pool, SlotReturnsWhenTheLastHandleGoes) {
  Pool<int> pool(2);
  auto a = pool.acquire();
  ASSERT_TRUE(a);
  *a.value = 5;
  EXPECT_EQ(pool.in_use(), 1u);
  Handle<int> copy = a.handle;
  Handle<int> moved = std::move(a.handle);
  EXPECT_FALSE(a.handle);
  EXPECT_EQ(*copy, 5);
  EXPECT_EQ(pool.in_use(), 1u);
  copy.reset();
  EXPECT_EQ(pool.in_use(), 1u);  // `moved` still holds it
  moved.reset();
  EXPECT_EQ(pool.in_use(), 0u);
}

TEST(Pool, ExhaustedPoolSaysSoAndCounts) {
  Pool<int> pool(2);
  auto a = pool.acquire();
  auto b = pool.acquire();
  ASSERT_TRUE(a);
  ASSERT_TRUE(b);
  EXPECT_NE(a.handle.slot_index(), b.handle.slot_index());
  auto c = pool.acquire();
  EXPECT_FALSE(c);
  EXPECT_EQ(pool.exhausted_count(), 1u);
  a.handle.reset();
  auto d = pool.acquire();
  EXPECT_TRUE(d);  // the freed slot is reused
}

// LIFO: the slot released last is the next one handed out (its memory is the warmest),
// whichever order the slots were acquired in; never used slots go lowest index first.
TEST(Pool, MostRecentlyReleasedSlotComesBackFirst) {
  Pool<int> pool(4);
  std::vector<Pool<int>::Acquired> held;
  for (std::size_t i = 0; i < 4; ++i) {
    held.push_back(pool.acquire());
    ASSERT_TRUE(held.back());
    EXPECT_EQ(held.back().handle.slot_index(), i);
  }
  // Release 2, then 0, then 3 (1 stays held): expect 3, 0, 2 back, in that order.
  for (const std::size_t slot : {2u, 0u, 3u}) held[slot].handle.reset();
  for (const std::size_t expected : {3u, 0u, 2u}) {
    auto again = pool.acquire();
    ASSERT_TRUE(again);
    EXPECT_EQ(again.handle.slot_index(), expected);
    held[expected] = std::move(again);
  }
  EXPECT_FALSE(pool.acquire());  // all four held again
  // A slot counts as released when its LAST handle goes, not its first.
  Handle<int> copy = held[1].handle;
  held[1].handle.reset();                             // slot 1 still held by `copy`
  held[3].handle.reset();                             // slot 3 free now
  copy.reset();                                       // slot 1 free now: the most recent
  EXPECT_EQ(pool.acquire().handle.slot_index(), 1u);  // (and released again at once)
  // Acquired and dropped in a loop (a producer whose reader is done each time): always the
  // same slot, never the older free slot 3.
  for (int round = 0; round < 5; ++round) {
    auto a = pool.acquire();
    ASSERT_TRUE(a);
    EXPECT_EQ(a.handle.slot_index(), 1u);
  }
}

TEST(Pool, HandlesOutliveThePool) {
  Handle<int> kept;
  {
    Pool<int> pool(1);
    auto a = pool.acquire();
    *a.value = 42;
    kept = a.handle;
  }
  ASSERT_TRUE(kept);
  EXPECT_EQ(*kept, 42);
}

TEST(Pool, CopiesOnTwoThreadsReleaseTheSlotOnce) {
  Pool<std::vector<int>> pool(4, [](std::vector<int>& v) { v.assign(16, 0); });
  for (int round = 0; round < 500; ++round) {
    auto a = pool.acquire();
    ASSERT_TRUE(a);
    (*a.value)[0] = round;
    Handle<std::vector<int>> h1 = a.handle, h2 = a.handle;
    a.handle.reset();
    int seen1 = -1, seen2 = -1;
    std::thread t1([&] {
      Handle<std::vector<int>> local = std::move(h1);
      seen1 = (*local)[0];
    });
    std::thread t2([&] {
      Handle<std::vector<int>> local = std::move(h2);
      seen2 = (*local)[0];
    });
    t1.join();
    t2.join();
    ASSERT_EQ(seen1, round);
    ASSERT_EQ(seen2, round);
    ASSERT_EQ(pool.in_use(), 0u);
  }
}

}  // namespace
}  // namespace kestrel
