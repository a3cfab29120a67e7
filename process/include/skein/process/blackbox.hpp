// A vehicle process's black box: one CSV line per control step of its own flight (its
// state record, agent/record.hpp, then the ages of its inputs and the step's wall time),
// each line handed to the kernel with one write(2) as soon as it is formed, so that a
// SIGKILL loses at most the step under way and a reader never sees half a line (a write
// that is interrupted short is completed before the next). docs/faults.md.
#pragma once

#include <cstdint>
#include <string>

#include "skein/agent/messages.hpp"

namespace skein::process {

/// What the vehicle used at a step beside its own state.
struct StepInputs {
  double reference_age_s = -1.0;  // followers: the flown reference's age; -1: none or leading
  double oldest_state_age_s = -1.0;  // the oldest neighbour state used; -1: none used
  int states_used = 0;
  std::int64_t wall_ns = 0;          // when the step was taken (realtime: its wall clock)
};

class BlackBox {
 public:
  /// Opens path (its folder created). append: keep what is there (a restarted vehicle
  /// continues its own black box); else start it afresh. Throws std::runtime_error naming
  /// the path when it cannot be written.
  BlackBox(const std::string& path, bool append);
  ~BlackBox();
  BlackBox(const BlackBox&) = delete;
  BlackBox& operator=(const BlackBox&) = delete;
  /// One step; false when the write failed (the flight goes on; the caller logs it once).
  bool write(const agent::VehicleStateMsg& m, const StepInputs& in);
  const std::string& path() const { return path_; }

  /// The header line (no newline).
  static std::string header();

 private:
  std::string path_;
  int fd_ = -1;
  std::string line_;
};

}  // namespace skein::process
