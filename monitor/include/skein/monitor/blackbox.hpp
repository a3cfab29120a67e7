// Reading the vehicles' black boxes (process/blackbox.hpp) back into state messages, to
// rebuild a flight's record when its monitor missed part of it (docs/faults.md).
#pragma once

#include <cstdint>
#include <istream>
#include <map>
#include <string>
#include <vector>

#include "skein/agent/messages.hpp"

namespace skein::monitor {

/// Every vehicle's state per step, as the black boxes hold them.
struct BlackBoxFlight {
  std::map<std::int64_t, std::vector<agent::VehicleStateMsg>> by_step;
  std::int64_t records = 0;  // lines read into by_step
  std::int64_t skipped = 0;  // lines that were not whole records (none unless a disk filled)
};

/// Adds one black box (its text, header first) to *flight; a vehicle's later record of a
/// step replaces an earlier one. Throws std::runtime_error naming `name` when the header is
/// not a black box's.
void read_black_box(std::istream& in, const std::string& name, BlackBoxFlight* flight);

}  // namespace skein::monitor
