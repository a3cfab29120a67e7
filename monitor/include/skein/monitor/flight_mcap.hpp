// flight.mcap: one flight as robotics tools replay it (Foxglove, Lichtblick, PlotJuggler,
// the MCAP CLI). Its channels:
//
//   /skein/vehicle_<id>/state       skein::msg::VehicleState        cdr   each state sample
//   /skein/vehicle_<id>/reference   skein::msg::FormationReference  cdr   references (per_follower mode)
//   /skein/leader_<id>/trajectory   skein::msg::LeaderTrajectory    cdr   trajectories (trajectory mode)
//   /skein/scene                    foxglove.SceneUpdate            json  the 3-D view
// How often each is written: RecordingOptions.
//
// The CDR schemas are the project's IDL, verbatim (schema encoding omgidl); the payloads
// are the caller's: the bytes that travelled (skein-monitor) or the same serialization of
// the same values (skein sim). The scene draws each vehicle (coloured by role and mode)
// with its safe-radius sphere (red while it avoids), its trail, its slot and the line to
// it, the pairs avoiding each other and the closest pair. Metadata records: "scenario"
// (its name, hash and file) and "summary" (summary.json).
//
// Times: a message's log time is its step's flight time, origin_ns + step * control_dt_s
// (origin: the mission's start on the wall clock in skein run, 0 in skein sim), so files
// of one scenario line up; its publish time is the writer's clock at publication
// (source_time_ns), or the log time where there is none (skein sim).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "skein/link/mcap.hpp"
#include "skein/mission/scenario.hpp"
#include "skein/monitor/metrics.hpp"

namespace skein::monitor {

/// What is recorded how often, in flight time (each at most once per control step).
struct RecordingOptions {
  double scene_hz = 10.0;     // scene updates
  double trail_s = 4.0;       // how much of each vehicle's past its trail shows,
  double trail_hz = 5.0;      // sampled this often
  double reference_hz = 2.0;  // references and trajectories: those issued on these steps.
                              // Each is a whole horizon (~5 kB), so all of them would
                              // outweigh the rest of the file tenfold.
  /// What a swarm of this size records: the above up to kLargeSwarm vehicles; beyond, a
  /// scene a second without trails and references every 5 s (a thousand vehicles' scene
  /// is some 1.7 MB, their references 5 MB a time). The states are all kept.
  static RecordingOptions for_swarm(std::size_t vehicles);
  static constexpr std::size_t kLargeSwarm = 100;
};

class FlightMcap {
 public:
  /// Channels are added as their first message comes; out outlives this object and is
  /// closed by its owner after finish().
  /// options: RecordingOptions::for_swarm of the scenario's size unless given.
  FlightMcap(mcap::Writer* out, const skein::Scenario& sc, std::string_view idl, std::int64_t origin_ns = 0,
             std::optional<RecordingOptions> options = std::nullopt);
  static constexpr std::int64_t kNoPublishTime = -1;
  /// A step's log time: origin_ns + step * control_dt_s, in ns.
  std::uint64_t log_ns(std::int64_t step) const;
  void state(int vehicle_id, std::int64_t step, std::int64_t publish_ns, std::string_view cdr);
  /// Whether a reference or trajectory issued at issue_step is recorded (the others are
  /// dropped by reference() and trajectory(): a caller may skip serializing them).
  bool records_reference(std::int64_t issue_step) const { return issue_step % reference_every_ == 0; }
  void reference(int follower_id, std::int64_t issue_step, std::int64_t publish_ns, std::string_view cdr);
  void trajectory(int leader_id, std::int64_t issue_step, std::int64_t publish_ns, std::string_view cdr);
  /// The row of step k as the recorder judged it (FlightRecorder::add, ::judged): the scene.
  void row(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states, const RowSummary& rs,
           const std::map<int, FollowerCells>& judged);
  /// The metadata records.
  void finish(const std::string& scenario_file_text, const nlohmann::json& summary);

  /// The scene update of one row (foxglove.SceneUpdate as JSON), as written; valid until
  /// the next call.
  const std::string& scene(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states, const RowSummary& rs,
                           const std::map<int, FollowerCells>& judged);

 private:
  /// The channel /skein/<kind>_<id>/<what>, added on first use.
  std::uint16_t channel(std::map<int, std::uint16_t>* channels, std::uint16_t schema, const char* kind, const char* what,
                        int id);
  void write(std::uint16_t channel, std::int64_t step, std::int64_t publish_ns, std::string_view data);

  mcap::Writer* out_;
  const skein::Scenario& sc_;
  std::int64_t origin_ns_;
  std::int64_t scene_every_, trail_every_, reference_every_;
  std::size_t trail_points_;
  std::uint16_t state_schema_, reference_schema_, trajectory_schema_, scene_schema_;
  std::map<int, std::uint16_t> state_channels_, reference_channels_, trajectory_channels_;
  std::uint16_t scene_channel_;
  std::map<int, std::deque<Eigen::Vector3d>> trails_;
  // The scene's scratch, reused.
  std::string scene_;
  std::map<int, const skein::VehicleStateMsg*> by_id_;
  std::vector<Eigen::Vector3d> avoiding_;
};

}  // namespace skein::monitor
