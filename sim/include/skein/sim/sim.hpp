// The single-process swarm: every vehicle of a scenario stepped in one process through the
// in-memory bus, deterministically (same scenario, same bytes).
#pragma once

#include <functional>
#include <ostream>

#include "skein/mission/scenario.hpp"
#include "skein/monitor/metrics.hpp"

namespace skein::sim {

/// Called now and then with (step, total steps).
using Progress = std::function<void(std::int64_t, std::int64_t)>;

/// Runs the scenario; writes the time series to csv when given. Returns the summary.
monitor::Summary run(const skein::Scenario& sc, std::ostream* csv, const Progress& progress = {});

}  // namespace skein::sim
