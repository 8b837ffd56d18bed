#pragma once
// A small MCAP writer, from the MCAP format specification (mcap.dev/spec, major version 0;
// no MCAP C++ library is packaged for Debian). What `kestrel export --format mcap` writes.
//
// Layout (chunked, uncompressed, indexed, so readers can seek by time):
//   magic, Header,
//   data section:  Chunk (Schema, Channel and Message records), its Message Index records
//                  (one per channel in the chunk), ... , Data End (CRC32 of every byte
//                  before it, magic included);
//   summary:       Schema group, Channel group, Chunk Index group, Statistics;
//   summary offsets: one Summary Offset record per group;
//   Footer (CRC32 of the summary through the footer's offsets), magic.
// Each chunk record carries the CRC32 of its records. Schemas and channels are written in
// the chunk that is open when they are added, before any message that uses them.
//
// The file is built in memory (a run folder's log is a few tens of MB at most).
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace kestrel::flight {

// CRC-32 (ISO-HDLC, the zlib one) that MCAP uses.
std::uint32_t mcap_crc32(const std::string& bytes, std::size_t begin = 0,
                         std::size_t end = std::string::npos);

class McapWriter {
 public:
  // `profile` and `library` go into the Header; a chunk is closed once its records reach
  // `chunk_bytes`.
  McapWriter(const std::string& profile, const std::string& library,
             std::size_t chunk_bytes = 1u << 20);

  // Ids count from 1. Throws std::logic_error after finish().
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  // Log times must not decrease (std::logic_error otherwise); publish time = log time; the
  // sequence number counts the channel's messages from 0.
  void add_message(std::uint16_t channel_id, std::uint64_t log_time_ns, const std::string& data);

  // Closes the last chunk, writes Data End, the summary, the offsets and the footer; returns
  // the whole file.
  std::string finish();

  std::uint64_t message_count() const { return message_count_; }
  std::uint32_t chunk_count() const { return static_cast<std::uint32_t>(chunk_indexes_.size()); }

 private:
  struct ChunkIndex {
    std::uint64_t start_time = 0, end_time = 0, offset = 0, length = 0, records_size = 0;
    std::map<std::uint16_t, std::uint64_t> message_index_offsets;
    std::uint64_t message_index_length = 0;
  };
  void close_chunk();
  void check_open() const;

  std::string out_;
  std::size_t chunk_bytes_;
  std::string chunk_;  // the open chunk's records
  std::uint64_t chunk_start_time_ = 0, chunk_end_time_ = 0;
  bool chunk_has_messages_ = false;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::vector<std::string> schema_records_, channel_records_;  // copies for the summary
  std::vector<ChunkIndex> chunk_indexes_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::map<std::uint16_t, std::uint32_t> sequence_;
  std::uint64_t message_count_ = 0, first_time_ = 0, last_time_ = 0;
  bool finished_ = false;
};

}  // namespace kestrel::flight
