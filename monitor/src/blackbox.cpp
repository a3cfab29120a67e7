#include "skein/monitor/blackbox.hpp"

#include <stdexcept>

#include "skein/agent/record.hpp"

namespace skein::monitor {

void read_black_box(std::istream& in, const std::string& name, BlackBoxFlight* flight) {
  std::string line;
  const std::string& want = agent::state_record_header();
  if (!std::getline(in, line) || line.compare(0, want.size(), want) != 0)
    throw std::runtime_error(name + ": not a skein black box (its first line is not the record header)");
  while (std::getline(in, line)) {
    agent::VehicleStateMsg m;
    if (in.eof() || !agent::parse_state_record(line, &m)) {  // a last line without its newline is not whole
      ++flight->skipped;
      continue;
    }
    std::vector<agent::VehicleStateMsg>& row = flight->by_step[m.step];
    bool replaced = false;
    for (agent::VehicleStateMsg& r : row)
      if (r.vehicle_id == m.vehicle_id) {
        r = m;
        replaced = true;
      }
    if (!replaced) row.push_back(m);
    ++flight->records;
  }
}

}  // namespace skein::monitor
