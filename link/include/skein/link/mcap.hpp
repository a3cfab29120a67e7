// A writer of MCAP, the container robotics tools replay (Foxglove, Lichtblick, PlotJuggler,
// rosbag2), written from its public specification (mcap.dev/spec, version 0):
//
//   magic  \x89 M C A P 0 \r \n
//   Header                                    profile, library
//   Chunk*   (each followed by its Message Index records, one per channel in it)
//            Schema, Channel and Message records, compressed (zstd by default, lz4 or
//            none), CRC-32 of the records before compression
//   Metadata*                                 name, string map
//   Data End                                  CRC-32 of everything before it
//   summary: Schema*, Channel*, Statistics, Chunk Index*, Metadata Index*
//   Summary Offset*                           where each group of the summary starts
//   Footer                                    summary start, summary offset start, CRC-32
//   magic
// Every record is opcode (1 byte), length (uint64) and content, little-endian; a string is
// uint32 length and bytes, a map uint32 byte length and its entries. With the chunk and
// summary indexes a reader seeks to any time without reading the file through.
#pragma once

#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace skein::mcap {

/// CRC-32 (ISO-HDLC, the zlib polynomial), continued from crc (0 to start).
std::uint32_t crc32(std::string_view bytes, std::uint32_t crc = 0);

/// How a chunk's records are stored: the spec's names, "zstd" (Zstandard, level 3: a
/// recording shrinks about tenfold at some 300 MB/s a core), "lz4" (LZ4 frames: faster,
/// less small) or "" (as they are).
enum class Compression { None, Zstd, Lz4 };
/// "zstd", "lz4" or "none"; throws std::invalid_argument naming the choices.
Compression parse_compression(const std::string& name);
const char* to_string(Compression c);  // the name parse_compression reads

class Writer {
 public:
  /// Opens path for writing; throws std::runtime_error naming it when it cannot.
  /// chunk_bytes: a chunk is closed once its records reach this size.
  explicit Writer(const std::string& path, std::string profile = "", std::size_t chunk_bytes = 1 << 20,
                  Compression compression = Compression::Zstd);
  ~Writer();  // finishes the file if close() was not called (errors then go unreported)
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// A schema (its id, from 1). encoding: "omgidl", "jsonschema", ...; data: the schema text.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  /// A channel (its id, from 0) of a schema (0: none). message_encoding: "cdr", "json", ...
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// One message; times in ns (log_time orders the file's index).
  void write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns, std::string_view data);
  /// A metadata record (written after the data, indexed in the summary).
  void add_metadata(const std::string& name, const std::map<std::string, std::string>& entries);
  /// Writes the last chunk, the summary and the footer; throws std::runtime_error when the
  /// file could not be written whole.
  void close();

 private:
  struct ChunkIndex {
    std::uint64_t start_ns, end_ns, offset, length, index_length, records_size, stored_size;
    const char* compression;  // as in the chunk: "zstd", "lz4" or ""
    std::map<std::uint16_t, std::uint64_t> index_offsets;
  };
  void flush_chunk();
  void put(const std::string& record);  // to the file, counted in the data CRC

  std::ofstream out_;
  std::string path_;
  std::size_t chunk_bytes_;
  Compression compression_;
  std::string packed_;  // the open chunk compressed (its buffer kept from chunk to chunk)
  bool closed_ = false;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  std::vector<std::string> schemas_, channels_;  // their records, for chunks and the summary
  std::vector<bool> schema_in_chunk_, channel_in_chunk_;
  std::vector<std::uint16_t> channel_schema_;
  std::string chunk_;                             // the open chunk's records
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;  // channel -> (time, offset)
  std::vector<ChunkIndex> chunks_;
  struct MetadataIndex {
    std::uint64_t offset, length;
    std::string name;
  };
  std::vector<MetadataIndex> metadata_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t message_count_ = 0, first_ns_ = 0, last_ns_ = 0;
  std::vector<std::uint32_t> sequence_;
};

}  // namespace skein::mcap
