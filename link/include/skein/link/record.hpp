// A vehicle's state message as one line of CSV text, and back: the black-box record each
// agent writes of its own flight (docs/faults.md). Numbers are written as the shortest text
// that reads back as the same double, so that a message read back equals the one written,
// bit for bit; the launcher
// rebuilds a flight's record from these lines when a monitor missed part of it.
#pragma once

#include <string>
#include <string_view>

#include "skein/link/messages.hpp"

namespace skein {

/// The column names of a state record, comma-separated, no newline.
const std::string& state_record_header();
/// The number of columns of a state record.
int state_record_columns();
/// Appends m's record (comma-separated, no newline) to *line.
void append_state_record(const VehicleStateMsg& m, std::string* line);
/// Reads the first state_record_columns() cells of line into *m. False (and *m unchanged)
/// when a cell is missing or is not what its column holds.
bool parse_state_record(std::string_view line, VehicleStateMsg* m);

}  // namespace skein
