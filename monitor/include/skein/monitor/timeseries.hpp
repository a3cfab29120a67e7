// timeseries.csv, declared once: its columns, in order, each with how its cell is written.
// The recorder writes rows through TimeseriesWriter; `skein plot` and every other reader name
// columns through the same declaration (vehicle_column, follower_column), so a column can be
// renamed or moved in one place only. docs/metrics.md describes them.
//
//   t_s, step
//   v<ID>_<name>   per vehicle (ascending id), kVehicleColumns: the state it reported
//   f<ID>_<name>   per follower (ascending id), kFollowerColumns: its formation error and
//                  desired point, judged against the leader of the row
//   kSwarmColumns  the scenario's reference, the altitude error, the closest pair, windows
// A vehicle absent from a row leaves its cells empty; so does a follower not judged.
#pragma once

#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "skein/link/messages.hpp"

namespace skein::monitor {

/// One row's cells as text, each after a comma (numbers as printf's %.10g writes them).
class CellWriter {
 public:
  void number(double v);
  void integer(long long v);
  void text(std::string_view v);
  void empty(int cells = 1);
  void end_row() { line_ += '\n'; }
  const std::string& line() const { return line_; }
  void clear() { line_.clear(); }
  void raw(const std::string& s) { line_ += s; }

 private:
  std::string line_;
};

struct VehicleColumn {
  const char* name;
  void (*write)(const VehicleStateMsg& s, CellWriter* w);
};
extern const std::vector<VehicleColumn> kVehicleColumns;

/// A follower's judgement at one row (FlightRecorder).
struct FollowerCells {
  Eigen::Vector3d error_m = Eigen::Vector3d::Zero();  // p - p_des (truth, world)
  Eigen::Vector3d desired_W_m = Eigen::Vector3d::Zero();
};
extern const std::vector<const char*> kFollowerColumns;

/// The swarm's cells of one row.
struct SwarmCells {
  Eigen::Vector2d path_ref_W_m = Eigen::Vector2d::Zero();
  double altitude_ref_m = 0.0;
  double altitude_error_m = 0.0;  // NaN: no leader in the row (empty cell)
  double min_separation_m = 0.0;
  int pair[2] = {-1, -1};         // -1: fewer than two vehicles (empty cells)
  bool steady = false, turn_window = false;
};
extern const std::vector<const char*> kSwarmColumns;

/// "v<id>_<name>" after checking that name is a declared vehicle column (std::logic_error
/// otherwise: a reader asking for a column the recorder does not write).
std::string vehicle_column(int id, const std::string& name);
/// "f<id>_<name>", checked the same way against kFollowerColumns.
std::string follower_column(int id, const std::string& name);
/// The ids of the vehicles (or followers) a header has columns for, in its order.
std::vector<int> vehicle_ids(const std::string& header);
std::vector<int> follower_ids(const std::string& header);

class TimeseriesWriter {
 public:
  /// Writes the header for these vehicles and followers (each ascending).
  TimeseriesWriter(std::ostream* os, std::vector<int> ids, std::vector<int> followers);
  /// One row, composed whole and written with one write and a flush, so that a reader (or a
  /// kill) never sees half a row. by_id: the row's vehicles; judged: the followers judged.
  void row(double t_s, std::int64_t k, const std::map<int, const VehicleStateMsg*>& by_id,
           const std::map<int, FollowerCells>& judged, const SwarmCells& swarm);

 private:
  std::ostream* os_;
  std::vector<int> ids_, followers_;
  CellWriter w_;
};

}  // namespace skein::monitor
