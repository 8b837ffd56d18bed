#include "executive/flight/mcap_writer.hpp"

#include <array>
#include <stdexcept>

namespace kestrel::flight {
namespace {

constexpr char kMagic[] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian fields, as the specification's Serialization section says.
template <typename T>
void put(std::string& s, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i)
    s.push_back(static_cast<char>((static_cast<std::uint64_t>(v) >> (8 * i)) & 0xff));
}
void put_string(std::string& s, const std::string& text) {  // uint32 length + bytes
  put<std::uint32_t>(s, static_cast<std::uint32_t>(text.size()));
  s += text;
}
// <opcode><uint64 content length><content>
std::string record(Opcode op, const std::string& content) {
  std::string r;
  r.reserve(9 + content.size());
  r.push_back(static_cast<char>(op));
  put<std::uint64_t>(r, content.size());
  r += content;
  return r;
}

std::array<std::uint32_t, 256> crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

}  // namespace

std::uint32_t mcap_crc32(const std::string& bytes, std::size_t begin, std::size_t end) {
  static const std::array<std::uint32_t, 256> table = crc_table();
  if (end > bytes.size()) end = bytes.size();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = begin; i < end; ++i)
    c = table[(c ^ static_cast<std::uint8_t>(bytes[i])) & 0xff] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

McapWriter::McapWriter(const std::string& profile, const std::string& library,
                       std::size_t chunk_bytes)
    : chunk_bytes_(chunk_bytes) {
  out_.append(kMagic, sizeof kMagic);
  std::string header;
  put_string(header, profile);
  put_string(header, library);
  out_ += record(kHeader, header);
}

void McapWriter::check_open() const {
  if (finished_) throw std::logic_error("McapWriter: used after finish()");
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                     const std::string& data) {
  check_open();
  const auto id = static_cast<std::uint16_t>(schema_records_.size() + 1);
  std::string c;
  put<std::uint16_t>(c, id);
  put_string(c, name);
  put_string(c, encoding);
  put_string(c, data);  // uint32 length-prefixed bytes
  schema_records_.push_back(record(kSchema, c));
  chunk_ += schema_records_.back();
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  check_open();
  const auto id = static_cast<std::uint16_t>(channel_records_.size() + 1);
  std::string c;
  put<std::uint16_t>(c, id);
  put<std::uint16_t>(c, schema_id);
  put_string(c, topic);
  put_string(c, message_encoding);
  std::string map;
  for (const auto& [key, value] : metadata) {
    put_string(map, key);
    put_string(map, value);
  }
  put_string(c, map);  // Map: uint32 byte length + entries
  channel_records_.push_back(record(kChannel, c));
  chunk_ += channel_records_.back();
  channel_counts_[id] = 0;
  return id;
}

void McapWriter::add_message(std::uint16_t channel_id, std::uint64_t log_time_ns,
                             const std::string& data) {
  check_open();
  if (channel_id == 0 || channel_id > channel_records_.size())
    throw std::logic_error("McapWriter: message on unknown channel " + std::to_string(channel_id));
  if (message_count_ > 0 && log_time_ns < last_time_)
    throw std::logic_error("McapWriter: log time " + std::to_string(log_time_ns) +
                           " ns is before the previous message's " + std::to_string(last_time_));
  std::string c;
  put<std::uint16_t>(c, channel_id);
  put<std::uint32_t>(c, sequence_[channel_id]++);
  put<std::uint64_t>(c, log_time_ns);
  put<std::uint64_t>(c, log_time_ns);
  c += data;
  chunk_index_[channel_id].emplace_back(log_time_ns, chunk_.size());
  chunk_ += record(kMessage, c);
  if (!chunk_has_messages_) chunk_start_time_ = log_time_ns;
  chunk_end_time_ = log_time_ns;
  chunk_has_messages_ = true;
  if (message_count_ == 0) first_time_ = log_time_ns;
  last_time_ = log_time_ns;
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= chunk_bytes_) close_chunk();
}

void McapWriter::close_chunk() {
  if (chunk_.empty()) return;
  ChunkIndex index;
  index.start_time = chunk_has_messages_ ? chunk_start_time_ : 0;
  index.end_time = chunk_has_messages_ ? chunk_end_time_ : 0;
  index.offset = out_.size();
  index.records_size = chunk_.size();
  std::string c;
  put<std::uint64_t>(c, index.start_time);
  put<std::uint64_t>(c, index.end_time);
  put<std::uint64_t>(c, chunk_.size());       // uncompressed size
  put<std::uint32_t>(c, mcap_crc32(chunk_));  // uncompressed CRC
  put_string(c, "");                          // no compression
  put<std::uint64_t>(c, chunk_.size());       // records, uint64 length-prefixed
  c += chunk_;
  out_ += record(kChunk, c);
  index.length = out_.size() - index.offset;
  const std::size_t indexes_start = out_.size();
  for (const auto& [channel, entries] : chunk_index_) {
    std::string m;
    put<std::uint16_t>(m, channel);
    put<std::uint32_t>(m, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, offset] : entries) {
      put<std::uint64_t>(m, time);
      put<std::uint64_t>(m, offset);
    }
    index.message_index_offsets[channel] = out_.size();
    out_ += record(kMessageIndex, m);
  }
  index.message_index_length = out_.size() - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
}

std::string McapWriter::finish() {
  check_open();
  close_chunk();
  finished_ = true;
  std::string data_end;
  put<std::uint32_t>(data_end, mcap_crc32(out_));  // every byte before Data End
  out_ += record(kDataEnd, data_end);

  const std::uint64_t summary_start = out_.size();
  std::vector<std::pair<Opcode, std::pair<std::uint64_t, std::uint64_t>>> groups;
  const auto group = [&](Opcode op, const std::vector<std::string>& records) {
    if (records.empty()) return;
    const std::uint64_t start = out_.size();
    for (const auto& r : records) out_ += r;
    groups.push_back({op, {start, out_.size() - start}});
  };
  group(kSchema, schema_records_);
  group(kChannel, channel_records_);
  std::vector<std::string> chunk_index_records;
  for (const auto& i : chunk_indexes_) {
    std::string c;
    put<std::uint64_t>(c, i.start_time);
    put<std::uint64_t>(c, i.end_time);
    put<std::uint64_t>(c, i.offset);
    put<std::uint64_t>(c, i.length);
    std::string map;
    for (const auto& [channel, offset] : i.message_index_offsets) {
      put<std::uint16_t>(map, channel);
      put<std::uint64_t>(map, offset);
    }
    put_string(c, map);
    put<std::uint64_t>(c, i.message_index_length);
    put_string(c, "");
    put<std::uint64_t>(c, i.records_size);  // compressed size (= uncompressed: none)
    put<std::uint64_t>(c, i.records_size);
    chunk_index_records.push_back(record(kChunkIndex, c));
  }
  group(kChunkIndex, chunk_index_records);
  std::string stats;
  put<std::uint64_t>(stats, message_count_);
  put<std::uint16_t>(stats, static_cast<std::uint16_t>(schema_records_.size()));
  put<std::uint32_t>(stats, static_cast<std::uint32_t>(channel_records_.size()));
  put<std::uint32_t>(stats, 0);  // attachments
  put<std::uint32_t>(stats, 0);  // metadata
  put<std::uint32_t>(stats, static_cast<std::uint32_t>(chunk_indexes_.size()));
  put<std::uint64_t>(stats, message_count_ ? first_time_ : 0);
  put<std::uint64_t>(stats, message_count_ ? last_time_ : 0);
  std::string counts;
  for (const auto& [channel, n] : channel_counts_) {
    put<std::uint16_t>(counts, channel);
    put<std::uint64_t>(counts, n);
  }
  put_string(stats, counts);
  group(kStatistics, {record(kStatistics, stats)});

  const std::uint64_t summary_offset_start = out_.size();
  for (const auto& [op, where] : groups) {
    std::string c;
    put<std::uint8_t>(c, op);
    put<std::uint64_t>(c, where.first);
    put<std::uint64_t>(c, where.second);
    out_ += record(kSummaryOffset, c);
  }
  std::string footer;
  put<std::uint64_t>(footer, summary_start);
  put<std::uint64_t>(footer, summary_offset_start);
  std::string footer_record = record(kFooter, footer + std::string(4, '\0'));
  out_ += footer_record.substr(0, footer_record.size() - 4);
  // The summary CRC covers the summary through the footer's summary_offset_start field.
  const std::uint32_t summary_crc = mcap_crc32(out_, summary_start);
  put<std::uint32_t>(out_, summary_crc);
  out_.append(kMagic, sizeof kMagic);
  return std::move(out_);
}

}  // namespace kestrel::flight
