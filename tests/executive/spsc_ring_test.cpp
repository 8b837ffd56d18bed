// SpscRing: single-thread semantics (empty, full, wrap, drop policy of the caller) and a
// two-thread stress test checking order and checksum (also run under ThreadSanitizer).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

#include "executive/spsc_ring.hpp"

namespace kestrel {
namespace {

TEST(SpscRing, RejectsCapacitiesThatAreNotPowersOfTwo) {
  EXPECT_THROW(SpscRing<int>(0), std::invalid_argument);
  EXPECT_THROW(SpscRing<int>(3), std::invalid_argument);
  EXPECT_THROW(SpscRing<int>(100), std::invalid_argument);
  EXPECT_NO_THROW(SpscRing<int>(1));
  EXPECT_NO_THROW(SpscRing<int>(128));
}

TEST(SpscRing, EmptyRingHasNothingToPop) {
  SpscRing<int> ring(4);
  int v = -1;
  EXPECT_FALSE(ring.try_pop(v));
  EXPECT_EQ(ring.front(), nullptr);
  EXPECT_EQ(ring.peek(0), nullptr);
  EXPECT_EQ(v, -1);
  EXPECT_EQ(ring.size_approx(), 0u);
}

TEST(SpscRing, FullRingRefusesPushAndKeepsWhatItHas) {
  SpscRing<int> ring(4);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.try_push(i));
  EXPECT_FALSE(ring.try_push(99));  // full: refused, nothing overwritten
  EXPECT_EQ(ring.size_approx(), 4u);
  for (int i = 0; i < 4; ++i) {
    int v = -1;
    ASSERT_TRUE(ring.try_pop(v));
    EXPECT_EQ(v, i);
  }
  int v = -1;
  EXPECT_FALSE(ring.try_pop(v));
}

TEST(SpscRing, WrapsAroundManyTimesInOrder) {
  SpscRing<std::uint64_t> ring(8);
  std::uint64_t next_in = 0, next_out = 0;
  // Push 5, pop 3 repeatedly: the indices wrap the 8 slots hundreds of times.
  for (int round = 0; round < 1000; ++round) {
    for (int i = 0; i < 5 && ring.try_push(next_in); ++i) ++next_in;
    for (int i = 0; i < 3; ++i) {
      std::uint64_t v = 0;
      if (!ring.try_pop(v)) break;
      ASSERT_EQ(v, next_out++);
    }
  }
  std::uint64_t v = 0;
  while (ring.try_pop(v)) ASSERT_EQ(v, next_out++);
  EXPECT_EQ(next_out, next_in);
  EXPECT_EQ(ring.pushed_count(), next_in);
  EXPECT_EQ(ring.popped_count(), next_out);
}

TEST(SpscRing, PeekSeesQueuedValuesWithoutRemovingThem) {
  SpscRing<int> ring(4);
  ring.try_push(10);
  ring.try_push(11);
  ring.try_push(12);
  ASSERT_NE(ring.peek(2), nullptr);
  EXPECT_EQ(*ring.peek(0), 10);
  EXPECT_EQ(*ring.peek(2), 12);
  EXPECT_EQ(ring.peek(3), nullptr);
  EXPECT_EQ(ring.size_approx(), 3u);
}

TEST(SpscRing, DropNewestPolicyKeepsAnUnbrokenPrefix) {
  // The channel's overflow policy: a push into a full ring is dropped and counted.
  SpscRing<int> ring(4);
  int dropped = 0;
  for (int i = 0; i < 10; ++i)
    if (!ring.try_push(i)) ++dropped;
  EXPECT_EQ(dropped, 6);
  for (int expected = 0; expected < 4; ++expected) {
    int v = -1;
    ASSERT_TRUE(ring.try_pop(v));
    EXPECT_EQ(v, expected);
  }
}

TEST(SpscRing, DestroysValuesItPopsAndValuesLeftInside) {
  auto token = std::make_shared<int>(7);
  {
    SpscRing<std::shared_ptr<int>> ring(4);
    ring.try_push(token);
    ring.try_push(token);
    ring.try_push(token);
    EXPECT_EQ(token.use_count(), 4);
    std::shared_ptr<int> out;
    ASSERT_TRUE(ring.try_pop(out));
    out.reset();
    EXPECT_EQ(token.use_count(), 3);  // the popped slot no longer holds a copy
  }
  EXPECT_EQ(token.use_count(), 1);  // the destructor released the two left inside
}

TEST(SpscRing, LayoutSeparatesProducerAndConsumerLines) {
  EXPECT_EQ(sizeof(SpscRing<int>), 3 * kCacheLineBytes);
  EXPECT_EQ(alignof(SpscRing<int>), kCacheLineBytes);
}

// 10 million items in both builds (about 1 s here, 7 s under ThreadSanitizer).
constexpr std::uint64_t kStressItems = 10'000'000;

TEST(SpscRing, TwoThreadStressKeepsOrderAndChecksum) {
  SpscRing<std::uint64_t> ring(1024);
  auto value_of = [](std::uint64_t i) { return i * 0x9e3779b97f4a7c15ull + 1; };
  std::uint64_t producer_sum = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kStressItems; ++i) {
      const std::uint64_t v = value_of(i);
      while (!ring.try_push(v)) std::this_thread::yield();
      producer_sum += v;
    }
  });
  std::uint64_t consumer_sum = 0, received = 0;
  bool in_order = true;
  while (received < kStressItems) {
    std::uint64_t v = 0;
    if (!ring.try_pop(v)) {
      std::this_thread::yield();
      continue;
    }
    in_order = in_order && v == value_of(received);
    consumer_sum += v;
    ++received;
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(received, kStressItems);
  EXPECT_EQ(consumer_sum, producer_sum);
  std::uint64_t v = 0;
  EXPECT_FALSE(ring.try_pop(v));
}

}  // namespace
}  // namespace kestrel
