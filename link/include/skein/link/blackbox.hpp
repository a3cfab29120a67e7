// A vehicle process's black box: one CSV line per control step of its own flight (its
// state record, link/record.hpp, then the ages of its inputs and the step's wall time),
// each line handed to the kernel with one write(2) as soon as it is formed, so that a
// SIGKILL loses at most the step under way and a reader never sees half a line (a write
// that is interrupted short is completed before the next). docs/faults.md.
// Read back, the black boxes rebuild a flight's record when its monitor missed part of it.
#pragma once

#include <cstdint>
#include <istream>
#include <map>
#include <string>
#include <vector>

#include "skein/link/messages.hpp"

namespace skein {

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
  bool write(const skein::VehicleStateMsg& m, const StepInputs& in);
  const std::string& path() const { return path_; }

  /// The header line (no newline).
  static std::string header();

 private:
  std::string path_;
  int fd_ = -1;
  std::string line_;
};

/// Every vehicle's state per step, as the black boxes hold them.
struct BlackBoxFlight {
  std::map<std::int64_t, std::vector<VehicleStateMsg>> by_step;
  std::int64_t records = 0;  // lines read into by_step
  std::int64_t skipped = 0;  // lines that were not whole records (none unless a disk filled)
};

/// Adds one black box (its text, header first) to *flight; a vehicle's later record of a
/// step replaces an earlier one. Throws std::runtime_error naming `name` when the header is
/// not a black box's.
void read_black_box(std::istream& in, const std::string& name, BlackBoxFlight* flight);

}  // namespace skein
