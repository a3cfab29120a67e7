// The MCAP writer (link/mcap.hpp) against the specification's arithmetic: CRC-32's check
// value, the file's frame (magic at both ends, the footer's offsets landing on the records
// they name, the summary's CRC), and each chunk's CRC and message index. The sample it
// writes (SKEIN_MCAP_SAMPLE=path) is what tests/tools/mcap/read.cjs, an independent reader,
// checks: three channels on two schemas, a message every 20 ms for 40 s on each, small
// chunks, and one metadata record.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "skein/link/mcap.hpp"

namespace {

std::uint64_t u64(const std::string& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<std::uint8_t>(b[at + static_cast<std::size_t>(i)]);
  return v;
}
std::uint32_t u32(const std::string& b, std::size_t at) { return static_cast<std::uint32_t>(u64(b + std::string(4, '\0'), at) & 0xFFFFFFFFu); }

std::string write_sample(const std::string& path) {
  skein::mcap::Writer w(path, "", 4096);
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

TEST(Mcap, TheFrameTheFooterAndEveryChunkAreWhatTheSpecificationSays) {
  const char* env = std::getenv("SKEIN_MCAP_SAMPLE");
  const std::string path = env ? env : (std::filesystem::temp_directory_path() / "skein-test.mcap").string();
  const std::string f = write_sample(path);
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
        const std::uint64_t size = u64(f, chunk + 9 + 16);
        const std::uint32_t crc = u32(f, chunk + 9 + 24);
        // compression "" (4 bytes), records length (8), then the records
        EXPECT_EQ(u64(f, chunk + 9 + 32), size);
        EXPECT_EQ(crc, skein::mcap::crc32(f.substr(chunk + 9 + 40, size)));
        ++chunks;
      }
    at += 9 + u64(f, at + 1);
  }
  EXPECT_GT(chunks, 10) << "4 KiB chunks over 6000 messages";
}

TEST(Mcap, AnUnwritableFileIsRefusedNamingIt) {
  try {
    skein::mcap::Writer w("/nonexistent-dir/x.mcap");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.mcap"), std::string::npos);
  }
}
