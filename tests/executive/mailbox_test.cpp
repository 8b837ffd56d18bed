// Mailbox (triple buffer): the reader gets the newest complete value, never a torn one,
// and generations only grow (also run under ThreadSanitizer).
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "executive/mailbox.hpp"

namespace kestrel {
namespace {

TEST(Mailbox, EmptyUntilTheFirstWrite) {
  Mailbox<int> box;
  EXPECT_FALSE(box.refresh());
  EXPECT_EQ(box.front(), nullptr);
  EXPECT_EQ(box.front_generation(), 0u);
}

TEST(Mailbox, ReaderSeesTheNewestValueAndItsGeneration) {
  Mailbox<int> box;
  box.write(1);
  box.write(2);
  box.write(3);
  EXPECT_TRUE(box.refresh());
  ASSERT_NE(box.front(), nullptr);
  EXPECT_EQ(*box.front(), 3);
  EXPECT_EQ(box.front_generation(), 3u);
  EXPECT_FALSE(box.refresh());  // nothing new: the front stays
  EXPECT_EQ(*box.front(), 3);
}

TEST(Mailbox, FrontIsStableWhileTheWriterGoesOn) {
  Mailbox<int> box;
  box.write(10);
  box.refresh();
  const int* held = box.front();
  for (int i = 0; i < 100; ++i) box.write(100 + i);  // never touches the reader's buffer
  EXPECT_EQ(*held, 10);
  box.refresh();
  EXPECT_EQ(*box.front(), 199);
  EXPECT_EQ(box.front_generation(), 101u);
}

struct Wide {  // a value that is torn if the reader ever sees half a write
  std::array<std::uint64_t, 16> words{};
};

// 10 M writes in the Release build (the stress the issue asks for); TSan runs ~20x
// slower, so its build checks the same interleavings on 1 M.
#if defined(__SANITIZE_THREAD__)
constexpr std::uint64_t kWrites = 1'000'000;
#else
constexpr std::uint64_t kWrites = 10'000'000;
#endif

TEST(Mailbox, TwoThreadsNeverTearAndNeverGoBack) {
  Mailbox<Wide> box;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= kWrites; ++i) {
      Wide w;
      for (auto& word : w.words) word = i;
      box.write(w);
    }
    done.store(true, std::memory_order_release);
  });
  std::uint64_t last_generation = 0, last_value = 0, refreshes = 0;
  bool torn = false, went_back = false;
  for (;;) {
    const bool finished = done.load(std::memory_order_acquire);
    if (box.refresh()) {
      ++refreshes;
      const Wide& w = *box.front();
      for (auto word : w.words) torn = torn || word != w.words[0];
      went_back =
          went_back || box.front_generation() <= last_generation || w.words[0] <= last_value;
      last_generation = box.front_generation();
      last_value = w.words[0];
      // The value written as the n-th write is n: generation and content agree.
      torn = torn || last_generation != last_value;
    }
    if (finished && !box.refresh()) break;
  }
  writer.join();
  box.refresh();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(went_back);
  EXPECT_GT(refreshes, 0u);
  EXPECT_EQ(box.front_generation(), kWrites);
  EXPECT_EQ(box.front()->words[0], kWrites);
}

}  // namespace
}  // namespace kestrel
