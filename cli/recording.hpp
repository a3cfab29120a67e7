// flight.mcap written from a flight's messages rather than from the wire: skein sim's, and
// skein run's rebuilt from the black boxes after a monitor was lost. Each state, reference
// and trajectory is serialized as skein-agent puts it on the wire (dds/cdr.hpp).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "skein/dds/cdr.hpp"
#include "skein/link/mcap.hpp"
#include "skein/monitor/flight_mcap.hpp"
#include "skein/sim/sim.hpp"
#include "skein_idl_text.hpp"

namespace skein::cli {

class McapRecording {
 public:
  /// origin_ns: the wall clock of step 0 (0: flight time only, skein sim); compression: of
  /// its chunks.
  McapRecording(const std::string& path, const skein::Scenario& sc, std::int64_t origin_ns = 0,
                mcap::Compression compression = mcap::Compression::Zstd)
      : sc_(sc),
        writer_(path, "skein", 1 << 20, compression),
        flight_(&writer_, sc, skein::idl::kText, origin_ns),
        enc_(sc.controller.reference_knot_steps, sc.compact_states) {}
  void step(const skein::sim::StepRecord& r) {
    using skein::monitor::FlightMcap;
    // No writer's clock: a sample's source time is its step's time.
    const skein::dds::WireStamp stamp{sc_.hash, static_cast<std::int64_t>(flight_.log_ns(r.k))};
    for (const auto& s : r.states) flight_.state(s.vehicle_id, s.step, FlightMcap::kNoPublishTime, enc_.state(s, stamp));
    for (const auto& f : r.references)
      if (flight_.records_reference(f.issue_step))
        flight_.reference(f.follower_id, f.issue_step, FlightMcap::kNoPublishTime, enc_.reference(f, stamp));
    for (const auto& t : r.trajectories)
      if (flight_.records_reference(t.issue_step))
        flight_.trajectory(t.leader_id, t.issue_step, FlightMcap::kNoPublishTime, enc_.trajectory(t, stamp));
    flight_.row(r.k, r.states, r.row, r.judged);
  }
  /// The metadata, and the file closed (throws when it could not be written whole).
  void finish(const std::string& scenario_text, const nlohmann::json& summary) {
    flight_.finish(scenario_text, summary);
    writer_.close();
  }

 private:
  const skein::Scenario& sc_;
  skein::mcap::Writer writer_;
  skein::monitor::FlightMcap flight_;
  skein::dds::CdrEncoder enc_;
};

}  // namespace skein::cli
