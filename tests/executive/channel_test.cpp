// Channels: what a job sees (latch at release), fifo order and drop-newest overflow,
// latest-value sampling, fan-out, and the type-mismatch message.
#include <gtest/gtest.h>

#include "executive/channel.hpp"
#include "executive/plugin.hpp"
#include "plugins/test_plugins/sample.hpp"

namespace kestrel {
namespace {

using test_plugins::Sample;

struct Other {
  int x = 0;
};

}  // namespace
}  // namespace kestrel
KESTREL_MESSAGE(kestrel::Other, "kestrel.test.Other");

namespace kestrel {
namespace {

Sample sample(std::int64_t seq) {
  Sample s;
  s.sequence = seq;
  return s;
}

struct Wire {
  OutputPort<Sample> out{"out", 8};
  InputPort<Sample> in{"in"};
  std::unique_ptr<ChannelBase> channel;
  Wire(ChannelKind kind, std::size_t capacity) {
    channel = connect_ports(out, in, kind, capacity, "src.out", "dst.in");
  }
  void job_publishes(std::initializer_list<std::int64_t> seqs) {
    for (auto s : seqs) out.publish(sample(s));
  }
  void deadline() {
    channel->commit();
    out.discard_staged();
  }
};

TEST(FifoChannel, AJobSeesOnlyWhatWasCommittedBeforeItsRelease) {
  Wire w(ChannelKind::kFifo, 8);
  w.job_publishes({0, 1});
  w.deadline();
  w.channel->latch();  // consumer release
  w.job_publishes({2});
  w.deadline();  // committed while the consumer's job runs: invisible to it
  Sample s;
  ASSERT_TRUE(w.in.pop(s));
  EXPECT_EQ(s.sequence, 0);
  ASSERT_TRUE(w.in.pop(s));
  EXPECT_EQ(s.sequence, 1);
  EXPECT_FALSE(w.in.pop(s));
  w.channel->latch();  // next release
  ASSERT_TRUE(w.in.pop(s));
  EXPECT_EQ(s.sequence, 2);
  EXPECT_FALSE(w.in.pop(s));
}

TEST(FifoChannel, StagedValuesAreInvisibleUntilCommitted) {
  Wire w(ChannelKind::kFifo, 8);
  w.job_publishes({0});
  w.channel->latch();
  Sample s;
  EXPECT_FALSE(w.in.pop(s));
  EXPECT_EQ(w.in.latest(), nullptr);
}

TEST(FifoChannel, LatestIsTheNewestVisibleValueEvenAfterPoppingIt) {
  Wire w(ChannelKind::kFifo, 8);
  w.job_publishes({0, 1, 2});
  w.deadline();
  w.channel->latch();
  ASSERT_NE(w.in.latest(), nullptr);
  EXPECT_EQ(w.in.latest()->sequence, 2);
  Sample s;
  while (w.in.pop(s)) {}
  ASSERT_NE(w.in.latest(), nullptr);
  EXPECT_EQ(w.in.latest()->sequence, 2);
  w.channel->latch();  // nothing new
  EXPECT_EQ(w.in.latest()->sequence, 2);
}

TEST(FifoChannel, OverflowDropsTheNewestAndCountsIt) {
  Wire w(ChannelKind::kFifo, 4);
  w.job_publishes({0, 1, 2, 3, 4, 5});
  w.deadline();
  EXPECT_EQ(w.channel->dropped(), 2u);
  EXPECT_EQ(w.in.dropped(), 2u);
  EXPECT_EQ(w.channel->committed(), 6u);
  w.channel->latch();
  Sample s;
  for (int expected = 0; expected < 4; ++expected) {
    ASSERT_TRUE(w.in.pop(s));
    EXPECT_EQ(s.sequence, expected);
  }
  EXPECT_FALSE(w.in.pop(s));
}

TEST(LatestChannel, AJobSeesTheNewestValueCommittedBeforeItsRelease) {
  Wire w(ChannelKind::kLatest, 1);
  w.channel->latch();
  EXPECT_EQ(w.in.latest(), nullptr);
  w.job_publishes({0, 1});
  w.deadline();
  w.job_publishes({2});
  w.deadline();
  w.channel->latch();
  w.job_publishes({3});
  w.deadline();  // after the release: not seen by this job
  ASSERT_NE(w.in.latest(), nullptr);
  EXPECT_EQ(w.in.latest()->sequence, 2);
  Sample s;
  ASSERT_TRUE(w.in.pop(s));  // pop yields each new value once
  EXPECT_EQ(s.sequence, 2);
  EXPECT_FALSE(w.in.pop(s));
  w.channel->latch();
  EXPECT_EQ(w.in.latest()->sequence, 3);
  EXPECT_EQ(w.in.dropped(), 0u);
}

TEST(Channel, OneOutputFeedsSeveralChannels) {
  OutputPort<Sample> out("out", 4);
  InputPort<Sample> a("a"), b("b");
  auto ca = connect_ports(out, a, ChannelKind::kFifo, 4, "src.out", "x.a");
  auto cb = connect_ports(out, b, ChannelKind::kLatest, 1, "src.out", "y.b");
  out.publish(sample(7));
  ca->commit();
  cb->commit();
  out.discard_staged();
  ca->latch();
  cb->latch();
  Sample s;
  ASSERT_TRUE(a.pop(s));
  EXPECT_EQ(s.sequence, 7);
  ASSERT_NE(b.latest(), nullptr);
  EXPECT_EQ(b.latest()->sequence, 7);
}

TEST(Channel, DifferentMessageTypesAreAConfigErrorNamingBothEnds) {
  OutputPort<Sample> out("depth", 1);
  InputPort<Other> in("state");
  try {
    connect_ports(out, in, ChannelKind::kLatest, 1, "camera.depth", "mpc.state");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(
        e.what(),
        "cannot connect camera.depth (kestrel.test.Sample) -> mpc.state (kestrel.test.Other): "
        "the message types differ");
  }
}

TEST(Channel, WrongDirectionsAndCapacitiesAreConfigErrors) {
  OutputPort<Sample> out("out", 1);
  InputPort<Sample> in("in");
  EXPECT_THROW(connect_ports(in, out, ChannelKind::kFifo, 4, "a.in", "b.out"), ConfigError);
  try {
    connect_ports(out, in, ChannelKind::kFifo, 6, "a.out", "b.in");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("fifo capacity must be a power of two (got 6)"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace kestrel
