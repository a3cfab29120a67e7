#include "skein/link/mcap.hpp"

#include <array>
#include <stdexcept>

#include <lz4frame.h>
#include <zstd.h>

namespace skein::mcap {
namespace {

constexpr char kMagic[] = "\x89MCAP0\r\n";
constexpr std::size_t kMagicSize = 8;

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian fields, appended.
template <class T>
void le(std::string* b, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) b->push_back(static_cast<char>((static_cast<std::uint64_t>(v) >> (8 * i)) & 0xFF));
}
void str(std::string* b, std::string_view s) {
  le<std::uint32_t>(b, static_cast<std::uint32_t>(s.size()));
  b->append(s.data(), s.size());
}
void string_map(std::string* b, const std::map<std::string, std::string>& m) {
  std::string entries;
  for (const auto& [k, v] : m) {
    str(&entries, k);
    str(&entries, v);
  }
  str(b, entries);  // a map is its byte length, then its entries
}
std::string record(Op op, const std::string& content) {
  std::string r;
  r.push_back(static_cast<char>(op));
  le<std::uint64_t>(&r, content.size());
  return r + content;
}

}  // namespace

std::uint32_t crc32(std::string_view bytes, std::uint32_t crc) {
  // Slicing by 8: t[0] is the byte-wise table, t[k][n] the CRC of byte n followed by k zero
  // bytes, so eight bytes take eight look-ups and no serial dependence between them (every
  // byte of a recording passes twice: its chunk's CRC and the data section's).
  static const std::array<std::array<std::uint32_t, 256>, 8> t = [] {
    std::array<std::array<std::uint32_t, 256>, 8> tab{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      tab[0][n] = c;
    }
    for (std::uint32_t n = 0; n < 256; ++n)
      for (int k = 1; k < 8; ++k) tab[k][n] = (tab[k - 1][n] >> 8) ^ tab[0][tab[k - 1][n] & 0xFF];
    return tab;
  }();
  crc = ~crc;
  const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data());
  std::size_t n = bytes.size();
  for (; n >= 8; n -= 8, p += 8) {
    const std::uint32_t lo = crc ^ (static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
                                    static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24);
    crc = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^ t[3][p[4]] ^
          t[2][p[5]] ^ t[1][p[6]] ^ t[0][p[7]];
  }
  for (; n > 0; --n, ++p) crc = t[0][(crc ^ *p) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

Compression parse_compression(const std::string& name) {
  if (name == "zstd") return Compression::Zstd;
  if (name == "lz4") return Compression::Lz4;
  if (name == "none") return Compression::None;
  throw std::invalid_argument("unknown compression '" + name + "' (zstd, lz4 or none)");
}

const char* to_string(Compression c) { return c == Compression::Zstd ? "zstd" : c == Compression::Lz4 ? "lz4" : "none"; }

Writer::Writer(const std::string& path, std::string profile, std::size_t chunk_bytes, Compression compression)
    : out_(path, std::ios::binary | std::ios::trunc), path_(path), chunk_bytes_(chunk_bytes), compression_(compression) {
  if (!out_) throw std::runtime_error(path + ": cannot write the MCAP file");
  std::string magic(kMagic, kMagicSize);
  put(magic);
  std::string h;
  str(&h, profile);
  str(&h, "skein");
  put(record(kHeader, h));
}

Writer::~Writer() {
  if (closed_) return;
  try {
    close();
  } catch (const std::exception&) {
    // A destructor cannot report it; close() is how a caller learns of it.
  }
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  std::string c;
  le<std::uint16_t>(&c, id);
  str(&c, name);
  str(&c, encoding);
  str(&c, data);
  schemas_.push_back(record(kSchema, c));
  schema_in_chunk_.push_back(false);
  return id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  if (schema_id > schemas_.size()) throw std::invalid_argument("mcap: channel " + topic + ": no schema " + std::to_string(schema_id));
  const auto id = static_cast<std::uint16_t>(channels_.size());
  std::string c;
  le<std::uint16_t>(&c, id);
  le<std::uint16_t>(&c, schema_id);
  str(&c, topic);
  str(&c, message_encoding);
  string_map(&c, metadata);
  channels_.push_back(record(kChannel, c));
  channel_in_chunk_.push_back(false);
  channel_schema_.push_back(schema_id);
  sequence_.push_back(0);
  return id;
}

void Writer::write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns, std::string_view data) {
  if (channel_id >= channels_.size()) throw std::invalid_argument("mcap: no channel " + std::to_string(channel_id));
  // A chunk holds the schema and channel of every message in it: each chunk reads alone.
  const std::uint16_t schema = channel_schema_[channel_id];
  if (chunk_.capacity() < chunk_bytes_ + (64 << 10)) chunk_.reserve(chunk_bytes_ + (64 << 10));
  if (schema > 0 && !schema_in_chunk_[schema - 1u]) {
    chunk_ += schemas_[schema - 1u];
    schema_in_chunk_[schema - 1u] = true;
  }
  if (!channel_in_chunk_[channel_id]) {
    chunk_ += channels_[channel_id];
    channel_in_chunk_[channel_id] = true;
  }
  if (chunk_index_.empty()) chunk_start_ns_ = chunk_end_ns_ = log_time_ns;
  chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  chunk_index_[channel_id].emplace_back(log_time_ns, chunk_.size());
  // The record straight into the chunk: opcode, length, channel, sequence, times, data.
  chunk_.push_back(static_cast<char>(kMessage));
  le<std::uint64_t>(&chunk_, 2 + 4 + 8 + 8 + data.size());
  le<std::uint16_t>(&chunk_, channel_id);
  le<std::uint32_t>(&chunk_, ++sequence_[channel_id]);
  le<std::uint64_t>(&chunk_, log_time_ns);
  le<std::uint64_t>(&chunk_, publish_time_ns);
  chunk_.append(data.data(), data.size());
  if (message_count_ == 0) first_ns_ = last_ns_ = log_time_ns;
  first_ns_ = std::min(first_ns_, log_time_ns);
  last_ns_ = std::max(last_ns_, log_time_ns);
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= chunk_bytes_) flush_chunk();
}

void Writer::add_metadata(const std::string& name, const std::map<std::string, std::string>& entries) {
  flush_chunk();  // a metadata record stands outside the chunks
  std::string c;
  str(&c, name);
  string_map(&c, entries);
  const std::string r = record(kMetadata, c);
  metadata_.push_back(MetadataIndex{offset_, r.size(), name});
  put(r);
}

void Writer::flush_chunk() {
  if (chunk_index_.empty()) return;
  // The records compressed; stored as they are when compression is off or would not pay.
  const char* name = "";
  const std::string* body = &chunk_;
  if (compression_ == Compression::Zstd) {
    packed_.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compress(packed_.data(), packed_.size(), chunk_.data(), chunk_.size(), 3);
    if (ZSTD_isError(n)) throw std::runtime_error(path_ + ": zstd: " + ZSTD_getErrorName(n));
    packed_.resize(n);
    name = "zstd";
  } else if (compression_ == Compression::Lz4) {
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.contentSize = chunk_.size();  // a reader may size its buffer from it
    packed_.resize(LZ4F_compressFrameBound(chunk_.size(), &prefs));
    const std::size_t n = LZ4F_compressFrame(packed_.data(), packed_.size(), chunk_.data(), chunk_.size(), &prefs);
    if (LZ4F_isError(n)) throw std::runtime_error(path_ + ": lz4: " + LZ4F_getErrorName(n));
    packed_.resize(n);
    name = "lz4";
  }
  if (*name && packed_.size() < chunk_.size()) body = &packed_;
  else name = "";
  ChunkIndex ix{chunk_start_ns_, chunk_end_ns_, offset_, 0, 0, chunk_.size(), body->size(), name, {}};
  std::string c;
  le<std::uint64_t>(&c, chunk_start_ns_);
  le<std::uint64_t>(&c, chunk_end_ns_);
  le<std::uint64_t>(&c, chunk_.size());
  le<std::uint32_t>(&c, crc32(chunk_));  // of the records, before compression
  str(&c, name);
  le<std::uint64_t>(&c, body->size());
  // The chunk record's head, then its records (no copy of the chunk).
  std::string head(1, static_cast<char>(kChunk));
  le<std::uint64_t>(&head, c.size() + body->size());
  ix.length = head.size() + c.size() + body->size();
  put(head + c);
  put(*body);
  for (const auto& [channel, entries] : chunk_index_) {
    std::string m;
    le<std::uint16_t>(&m, channel);
    le<std::uint32_t>(&m, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, at] : entries) {
      le<std::uint64_t>(&m, t);
      le<std::uint64_t>(&m, at);
    }
    const std::string mr = record(kMessageIndex, m);
    ix.index_offsets[channel] = offset_;
    ix.index_length += mr.size();
    put(mr);
  }
  chunks_.push_back(ix);
  chunk_.clear();
  chunk_index_.clear();
  schema_in_chunk_.assign(schema_in_chunk_.size(), false);
  channel_in_chunk_.assign(channel_in_chunk_.size(), false);
}

void Writer::put(const std::string& bytes) {
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  data_crc_ = crc32(bytes, data_crc_);
  offset_ += bytes.size();
}

void Writer::close() {
  if (closed_) return;
  closed_ = true;
  flush_chunk();
  std::string end;
  le<std::uint32_t>(&end, data_crc_);
  put(record(kDataEnd, end));

  // The summary, group by group, each group's place remembered for its Summary Offset.
  const std::uint64_t summary_start = offset_;
  std::string summary;
  std::vector<std::pair<Op, std::pair<std::uint64_t, std::uint64_t>>> groups;
  auto group = [&](Op op, const std::vector<std::string>& records) {
    if (records.empty()) return;
    const std::uint64_t start = summary_start + summary.size();
    for (const std::string& r : records) summary += r;
    groups.push_back({op, {start, summary_start + summary.size() - start}});
  };
  group(kSchema, schemas_);
  group(kChannel, channels_);
  {
    std::string st;
    le<std::uint64_t>(&st, message_count_);
    le<std::uint16_t>(&st, static_cast<std::uint16_t>(schemas_.size()));
    le<std::uint32_t>(&st, static_cast<std::uint32_t>(channels_.size()));
    le<std::uint32_t>(&st, 0);  // attachments
    le<std::uint32_t>(&st, static_cast<std::uint32_t>(metadata_.size()));
    le<std::uint32_t>(&st, static_cast<std::uint32_t>(chunks_.size()));
    le<std::uint64_t>(&st, first_ns_);
    le<std::uint64_t>(&st, last_ns_);
    le<std::uint32_t>(&st, static_cast<std::uint32_t>(channel_counts_.size() * 10));
    for (const auto& [channel, n] : channel_counts_) {
      le<std::uint16_t>(&st, channel);
      le<std::uint64_t>(&st, n);
    }
    group(kStatistics, {record(kStatistics, st)});
  }
  std::vector<std::string> chunk_indexes;
  for (const ChunkIndex& ix : chunks_) {
    std::string c;
    le<std::uint64_t>(&c, ix.start_ns);
    le<std::uint64_t>(&c, ix.end_ns);
    le<std::uint64_t>(&c, ix.offset);
    le<std::uint64_t>(&c, ix.length);
    le<std::uint32_t>(&c, static_cast<std::uint32_t>(ix.index_offsets.size() * 10));
    for (const auto& [channel, at] : ix.index_offsets) {
      le<std::uint16_t>(&c, channel);
      le<std::uint64_t>(&c, at);
    }
    le<std::uint64_t>(&c, ix.index_length);
    str(&c, ix.compression);
    le<std::uint64_t>(&c, ix.stored_size);
    le<std::uint64_t>(&c, ix.records_size);
    chunk_indexes.push_back(record(kChunkIndex, c));
  }
  group(kChunkIndex, chunk_indexes);
  std::vector<std::string> metadata_indexes;
  for (const MetadataIndex& m : metadata_) {
    std::string c;
    le<std::uint64_t>(&c, m.offset);
    le<std::uint64_t>(&c, m.length);
    str(&c, m.name);
    metadata_indexes.push_back(record(kMetadataIndex, c));
  }
  group(kMetadataIndex, metadata_indexes);
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const auto& [op, at] : groups) {
    std::string c;
    le<std::uint8_t>(&c, op);
    le<std::uint64_t>(&c, at.first);
    le<std::uint64_t>(&c, at.second);
    summary += record(kSummaryOffset, c);
  }
  // The footer's CRC covers the summary and the footer up to the CRC itself.
  std::string footer;
  footer.push_back(static_cast<char>(kFooter));
  le<std::uint64_t>(&footer, 20);
  le<std::uint64_t>(&footer, summary_start);
  le<std::uint64_t>(&footer, summary_offset_start);
  le<std::uint32_t>(&footer, crc32(footer, crc32(summary)));
  out_.write(summary.data(), static_cast<std::streamsize>(summary.size()));
  out_.write(footer.data(), static_cast<std::streamsize>(footer.size()));
  out_.write(kMagic, kMagicSize);
  out_.close();
  if (!out_) throw std::runtime_error(path_ + ": the MCAP file could not be written whole");
}

}  // namespace skein::mcap
