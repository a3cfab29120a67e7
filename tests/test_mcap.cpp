// The MCAP writer (link/mcap.hpp) against the specification's arithmetic: CRC-32's check
// value, the file's frame (magic at both ends, the footer's offsets landing on the records
// they name, the summary's CRC), and each chunk's CRC, compression (zstd, lz4, none: undone
// with the libraries' own decoders) and index. The samples it writes (SKEIN_MCAP_SAMPLE=P:
// P-zstd.mcap, P-lz4.mcap, P-none.mcap) are what tests/tools/mcap/read.cjs, an independent
// reader, checks: three channels on two schemas, a message every 20 ms for 40 s on each,
// small chunks, and one metadata record.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <lz4frame.h>
#include <zstd.h>

#include "skein/link/mcap.hpp"

namespace {

std::uint64_t u64(const std::string& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<std::uint8_t>(b[at + static_cast<std::size_t>(i)]);
  return v;
}
std::uint32_t u32(const std::string& b, std::size_t at) { return static_cast<std::uint32_t>(u64(b + std::string(4, '\0'), at) & 0xFFFFFFFFu); }

std::string write_sample(const std::string& path, skein::mcap::Compression compression) {
  skein::mcap::Writer w(path, "", 4096, compression);
  const std::uint16_t json = w.add_schema("skein.Sample", "jsonschema", R"({"type":"object"})");
  const std::uint16_t other = w.add_schema("skein.Other", "jsonschema", R"({"type":"object"})");
  const std::uint16_t a = w.add_channel(json, "/skein/a", "json");
  const std::uint16_t b = w.add_channel(json, "/skein/b", "json", {{"vehicle", "1"}});
  const std::uint16_t c = w.add_channel(other, "/skein/c", "json");
  for (std::uint64_t k = 0; k < 2000; ++k) {
    const std::uint64_t t = k * 20000000ull;
    for (const auto& [ch, topic] : {std::pair{a, "/skein/a"}, {b, "/skein/b"}, {c, "/skein/c"}})
      w.write(ch, t, t, std::string(R"({"topic":")") + topic + R"(","t_ns":)" + std::to_string(t) + "}");
  }
  w.add_metadata("scenario", {{"name", "sample"}, {"yaml", "name: sample\n"}});
  w.close();
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST(Mcap, Crc32IsTheStandardOne) {
  EXPECT_EQ(skein::mcap::crc32("123456789"), 0xCBF43926u);  // the CRC-32/ISO-HDLC check value
  EXPECT_EQ(skein::mcap::crc32("6789", skein::mcap::crc32("12345")), 0xCBF43926u);  // continued
  EXPECT_EQ(skein::mcap::crc32(""), 0u);
}

/// A chunk's records as stored, restored with the libraries' own decoders.
std::string unpack(const std::string& compression, const std::string& stored, std::size_t size) {
  std::string out(size, '\0');
  if (compression == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), stored.data(), stored.size());
    EXPECT_FALSE(ZSTD_isError(n));
    EXPECT_EQ(n, size);
  } else if (compression == "lz4") {
    LZ4F_dctx* d = nullptr;
    EXPECT_FALSE(LZ4F_isError(LZ4F_createDecompressionContext(&d, LZ4F_VERSION)));
    std::size_t written = out.size(), read = stored.size();
    EXPECT_EQ(LZ4F_decompress(d, out.data(), &written, stored.data(), &read, nullptr), 0u) << "one whole frame";
    EXPECT_EQ(written, size);
    LZ4F_freeDecompressionContext(d);
  } else {
    EXPECT_EQ(compression, "");
    out = stored;
  }
  return out;
}

class McapCompressed : public ::testing::TestWithParam<skein::mcap::Compression> {};

TEST_P(McapCompressed, TheFrameTheFooterAndEveryChunkAreWhatTheSpecificationSays) {
  // The sample for the independent reader: SKEIN_MCAP_SAMPLE=P writes P-zstd.mcap,
  // P-lz4.mcap and P-none.mcap.
  const char* env = std::getenv("SKEIN_MCAP_SAMPLE");
  const std::string name = to_string(GetParam());
  const std::string path = (env ? std::string(env) : (std::filesystem::temp_directory_path() / "skein-test").string()) +
                           "-" + name + ".mcap";
  const std::string f = write_sample(path, GetParam());
  const std::string magic("\x89MCAP0\r\n", 8);
  ASSERT_GT(f.size(), 64u);
  EXPECT_EQ(f.substr(0, 8), magic);
  EXPECT_EQ(f.substr(f.size() - 8), magic);
  // Footer: opcode 0x02, length 20, summary start, summary offset start, CRC.
  const std::size_t footer = f.size() - 8 - 29;
  ASSERT_EQ(static_cast<std::uint8_t>(f[footer]), 0x02);
  EXPECT_EQ(u64(f, footer + 1), 20u);
  const std::uint64_t summary = u64(f, footer + 9), offsets = u64(f, footer + 17);
  ASSERT_LT(summary, offsets);
  ASSERT_LT(offsets, footer);
  EXPECT_EQ(u32(f, footer + 25), skein::mcap::crc32(f.substr(summary, footer + 25 - summary)));
  // The record before the summary ends the data: Data End, with the CRC of all before it.
  const std::size_t data_end = summary - 13;
  ASSERT_EQ(static_cast<std::uint8_t>(f[data_end]), 0x0F);
  EXPECT_EQ(u32(f, data_end + 9), skein::mcap::crc32(f.substr(0, data_end)));
  // Each Summary Offset names a group whose first record has that opcode; the chunk index
  // group's records each land on a chunk whose records' CRC is the one it holds.
  int chunks = 0;
  for (std::size_t at = offsets; at < footer;) {
    ASSERT_EQ(static_cast<std::uint8_t>(f[at]), 0x0E);
    const std::uint8_t op = static_cast<std::uint8_t>(f[at + 9]);
    const std::uint64_t start = u64(f, at + 10), length = u64(f, at + 18);
    EXPECT_EQ(static_cast<std::uint8_t>(f[start]), op);
    if (op == 0x08)
      for (std::size_t r = start; r < start + length; r += 9 + u64(f, r + 1)) {
        const std::uint64_t chunk = u64(f, r + 1 + 8 + 16);
        ASSERT_EQ(static_cast<std::uint8_t>(f[chunk]), 0x06);
        // start, end, uncompressed size, CRC of the uncompressed records, compression,
        // stored size, then the records as stored
        const std::uint64_t size = u64(f, chunk + 9 + 16);
        const std::uint32_t crc = u32(f, chunk + 9 + 24);
        const std::uint32_t n = u32(f, chunk + 9 + 28);
        const std::string compression = f.substr(chunk + 9 + 32, n);
        const std::uint64_t stored = u64(f, chunk + 9 + 32 + n);
        EXPECT_EQ(compression, GetParam() == skein::mcap::Compression::None ? "" : name);
        if (GetParam() != skein::mcap::Compression::None) {
          EXPECT_LT(stored, size / 2) << "JSON text compresses well";
        }
        const std::string records = unpack(compression, f.substr(chunk + 9 + 40 + n, stored), size);
        EXPECT_EQ(crc, skein::mcap::crc32(records));
        EXPECT_EQ(static_cast<std::uint8_t>(records[0]), 0x03) << "a chunk starts with its schema";
        // The chunk index agrees: its compression and both sizes, after the message index
        // offsets (a uint32 byte length, then 10 bytes each) and the index length.
        const std::size_t after = r + 9 + 32 + 4 + u32(f, r + 9 + 32) + 8;
        const std::uint32_t in = u32(f, after);
        EXPECT_EQ(f.substr(after + 4, in), compression);
        EXPECT_EQ(u64(f, after + 4 + in), stored);
        EXPECT_EQ(u64(f, after + 12 + in), size);
        ++chunks;
      }
    at += 9 + u64(f, at + 1);
  }
  EXPECT_GT(chunks, 10) << "4 KiB chunks over 6000 messages";
}

INSTANTIATE_TEST_SUITE_P(Mcap, McapCompressed,
                         ::testing::Values(skein::mcap::Compression::Zstd, skein::mcap::Compression::Lz4,
                                           skein::mcap::Compression::None),
                         [](const ::testing::TestParamInfo<skein::mcap::Compression>& p) {
                           return std::string(to_string(p.param));
                         });

TEST(Mcap, TheCompressionIsNamedAsTheSpecificationNamesIt) {
  using skein::mcap::Compression;
  for (const Compression c : {Compression::Zstd, Compression::Lz4, Compression::None})
    EXPECT_EQ(skein::mcap::parse_compression(skein::mcap::to_string(c)), c);
  EXPECT_THROW(skein::mcap::parse_compression("gzip"), std::invalid_argument);
}

TEST(Mcap, AnUnwritableFileIsRefusedNamingIt) {
  try {
    skein::mcap::Writer w("/nonexistent-dir/x.mcap");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.mcap"), std::string::npos);
  }
}
