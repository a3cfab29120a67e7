// The process base: a log line holds its whole message, however long.
#include <gtest/gtest.h>

#include <string>

#include "skein/process/process.hpp"

TEST(Log, ALongMessageIsWrittenWhole) {
  const std::string word(5000, 'x');
  skein::process::set_log_name("test");
  testing::internal::CaptureStderr();
  skein::process::log("error: %s.end", word.c_str());
  const std::string line = testing::internal::GetCapturedStderr();
  EXPECT_NE(line.find("test: error: " + word + ".end\n"), std::string::npos) << line.size() << " bytes";
  testing::internal::CaptureStderr();
  skein::process::log("short %d", 7);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("test: short 7\n"), std::string::npos);
}
