// The MCAP writer's framing (executive/flight/mcap_writer.hpp): the CRC-32 check value,
// magic at both ends, the footer pointing at the summary, Data End's CRC over the bytes
// before it, log times that go back refused. The full read-back by an independent reader
// is cli_export_mcap (@mcap/core).
#include "executive/flight/mcap_writer.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

namespace kestrel::flight {
namespace {

std::uint64_t u64_at(const std::string& s, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<std::uint8_t>(s[at + i]);
  return v;
}
std::uint32_t u32_at(const std::string& s, std::size_t at) {
  return static_cast<std::uint32_t>(u64_at(s + std::string(4, '\0'), at) & 0xffffffffu);
}

TEST(McapWriter, Crc32IsTheIsoHdlcOne) {
  EXPECT_EQ(mcap_crc32("123456789"), 0xCBF43926u);  // the standard check value
  EXPECT_EQ(mcap_crc32(""), 0u);
}

TEST(McapWriter, FramesTheFileAndChecksItsSections) {
  McapWriter w("", "test", 64);  // tiny chunks: several
  const auto schema = w.add_schema("foxglove.PoseInFrame", "jsonschema", "{}");
  const auto channel = w.add_channel(schema, "/pose", "json");
  for (int i = 0; i < 10; ++i)
    w.add_message(channel, 1000u * i, "{\"i\": " + std::to_string(i) + "}");
  EXPECT_EQ(w.message_count(), 10u);
  const std::string f = w.finish();
  EXPECT_GT(w.chunk_count(), 2u);
  const std::string magic("\x89MCAP0\r\n", 8);
  ASSERT_GT(f.size(), 2 * magic.size() + 29);
  EXPECT_EQ(f.substr(0, 8), magic);
  EXPECT_EQ(f.substr(f.size() - 8), magic);
  // Footer: opcode 0x02, length 20, summary_start, summary_offset_start, summary_crc.
  const std::size_t footer = f.size() - 8 - 29;
  EXPECT_EQ(f[footer], '\x02');
  EXPECT_EQ(u64_at(f, footer + 1), 20u);
  const std::uint64_t summary_start = u64_at(f, footer + 9);
  const std::uint64_t offsets_start = u64_at(f, footer + 17);
  ASSERT_LT(summary_start, offsets_start);
  EXPECT_EQ(u32_at(f, footer + 25), mcap_crc32(f, summary_start, footer + 25));
  // Data End (0x0F, length 4) just before the summary, with the CRC of all before it.
  const std::size_t data_end = summary_start - 13;
  EXPECT_EQ(f[data_end], '\x0f');
  EXPECT_EQ(u32_at(f, data_end + 9), mcap_crc32(f, 0, data_end));
  // The summary starts with the schema group (0x03).
  EXPECT_EQ(f[summary_start], '\x03');
}

TEST(McapWriter, RefusesTimeGoingBackAndUnknownChannels) {
  McapWriter w("", "test");
  const auto channel = w.add_channel(w.add_schema("s", "jsonschema", "{}"), "/t", "json");
  w.add_message(channel, 5, "{}");
  w.add_message(channel, 5, "{}");  // equal is fine
  EXPECT_THROW(w.add_message(channel, 4, "{}"), std::logic_error);
  EXPECT_THROW(w.add_message(7, 6, "{}"), std::logic_error);
  w.finish();
  EXPECT_THROW(w.add_message(channel, 9, "{}"), std::logic_error);
}

}  // namespace
}  // namespace kestrel::flight
