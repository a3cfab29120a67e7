// The single-process swarm: every vehicle of a scenario stepped in one process through the
// in-memory bus, deterministically (same scenario, same bytes).
#pragma once

#include <functional>
#include <ostream>

#include "skein/control/formation_reference.hpp"
#include "skein/mission/scenario.hpp"
#include "skein/monitor/metrics.hpp"

namespace skein::sim {

/// Called now and then with (step, total steps).
using Progress = std::function<void(std::int64_t, std::int64_t)>;

/// What one step carried, for a recorder beside the CSV (skein sim's flight.mcap): the
/// states recorded, the references and trajectories the vehicles published, and the row
/// as the recorder judged it.
struct StepRecord {
  std::int64_t k;
  const std::vector<skein::VehicleStateMsg>& states;
  const std::vector<skein::FormationRefMsg>& references;
  const std::vector<skein::LeaderTrajectoryMsg>& trajectories;
  const monitor::RowSummary& row;
  const std::map<int, monitor::FollowerCells>& judged;
};
using Observer = std::function<void(const StepRecord&)>;

/// Runs the scenario; writes the time series to csv when given. Returns the summary.
/// The vehicles step on `threads` threads (sim/workers.hpp); the result is the same at any
/// number. stop, asked once a step after the step is recorded: true ends the flight there,
/// and the summary judges what was flown (the caller labels it).
monitor::Summary run(const skein::Scenario& sc, std::ostream* csv, const Progress& progress = {},
                     const Observer& observer = {}, int threads = 1, const std::function<bool()>& stop = {});

}  // namespace skein::sim
