// The swarm's topics and their QoS, in one table (docs/architecture.md has the reasons):
//   topic              type                lockstep                 realtime
//   skein_state_<id>   VehicleState        reliable, keep-all       best-effort, keep-last 16
//   skein_ref_<id>     FormationReference  reliable, keep-all       best-effort, keep-last 4
//   skein_traj         LeaderTrajectory    reliable, keep-all       best-effort, keep-last 4
//   skein_presence     Presence            reliable, transient-local, keep-last 1 (per process)
//   skein_mission      MissionCommand      reliable, transient-local, keep-last 1
// One topic per vehicle, so a process receives only what it reads: the leader reads no
// state, a follower its consensus neighbours' and its own reference, the monitor all.
#pragma once

#include <cstdint>
#include <string>

#include "skein/dds/entity.hpp"

namespace skein::dds {

enum class ClockMode : std::uint8_t { Lockstep = 0, Realtime = 1 };
const char* to_string(ClockMode m);

std::string state_topic(int vehicle_id);
std::string ref_topic(int follower_id);
/// The leaders' trajectories (controller.reference_mode: trajectory): one topic, keyed by leader.
const char* trajectory_topic();
Qos state_qos(ClockMode m);
Qos ref_qos(ClockMode m);
Qos control_qos();  // presence and mission

/// A scenario hash as every log and message prints it (16 hex digits).
std::string hash_text(std::uint64_t hash);

}  // namespace skein::dds
