#include "skein/link/blackbox.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "skein/link/record.hpp"

namespace skein {
namespace {

bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

}  // namespace

std::string BlackBox::header() {
  return skein::state_record_header() + ",reference_age_s,oldest_state_age_s,states_used,wall_ns";
}

BlackBox::BlackBox(const std::string& path, bool append) : path_(path) {
  std::error_code ec;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | (append ? 0 : O_TRUNC), 0644);
  if (fd_ < 0) throw std::runtime_error("cannot write the black box " + path + ": " + std::strerror(errno));
  struct stat st{};
  if (fstat(fd_, &st) == 0 && st.st_size == 0) {
    const std::string h = header() + "\n";
    if (!write_all(fd_, h.data(), h.size()))
      throw std::runtime_error("cannot write the black box " + path + ": " + std::strerror(errno));
  }
  line_.reserve(1024);
}

BlackBox::~BlackBox() {
  if (fd_ >= 0) ::close(fd_);
}

bool BlackBox::write(const skein::VehicleStateMsg& m, const StepInputs& in) {
  line_.clear();
  skein::append_state_record(m, &line_);
  char tail[128];
  std::snprintf(tail, sizeof tail, ",%.6g,%.6g,%d,%lld\n", in.reference_age_s, in.oldest_state_age_s, in.states_used,
                static_cast<long long>(in.wall_ns));
  line_ += tail;
  return write_all(fd_, line_.data(), line_.size());
}

void read_black_box(std::istream& in, const std::string& name, BlackBoxFlight* flight) {
  std::string line;
  const std::string& want = state_record_header();
  if (!std::getline(in, line) || line.compare(0, want.size(), want) != 0)
    throw std::runtime_error(name + ": not a skein black box (its first line is not the record header)");
  while (std::getline(in, line)) {
    VehicleStateMsg m;
    if (in.eof() || !parse_state_record(line, &m)) {  // a last line without its newline is not whole
      ++flight->skipped;
      continue;
    }
    std::vector<VehicleStateMsg>& row = flight->by_step[m.step];
    bool replaced = false;
    for (VehicleStateMsg& r : row)
      if (r.vehicle_id == m.vehicle_id) {
        r = m;
        replaced = true;
      }
    if (!replaced) row.push_back(m);
    ++flight->records;
  }
}

}  // namespace skein
