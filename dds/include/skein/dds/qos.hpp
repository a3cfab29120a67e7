// The swarm's topics and their QoS, in one table (docs/architecture.md has the reasons):
//   topic              type                lockstep                 realtime
//   skein_state_<id>   VehicleState        reliable, keep-all       best-effort, keep-last 16
//                      (CompactVehicleState under dds.compact_states)
//   skein_ref_<id>     FormationReference  reliable, keep-all       best-effort, keep-last 4
//   skein_traj         LeaderTrajectory    reliable, keep-all       best-effort, keep-last 4
//   skein_states       StateBatch          reliable, keep-all       best-effort, keep-last 16
//   skein_presence     Presence            reliable, transient-local, keep-last 1 (per process)
//   skein_mission      MissionCommand      reliable, transient-local, keep-last 1
// One topic per vehicle, so a process receives only what it reads: the leader reads no
// state, a follower its consensus neighbours' and its own reference, the monitor all.
// skein_states is the relay's (skein-relay): many vehicles' states in one sample, for the
// agents started with --relay; the same under either naming.
//
// Under the scenario's dds.naming: ros2, the names are rmw_cyclonedds' (docs/ros2.md):
//   rt/skein/vehicle_<id>/state      skein_msgs::msg::dds_::VehicleState_        (keyless)
//   rt/skein/vehicle_<id>/reference  skein_msgs::msg::dds_::FormationReference_  (keyless)
//   rt/skein/trajectory              skein_msgs::msg::dds_::LeaderTrajectory_    (keyless)
//   rt/skein/presence                skein_msgs::msg::dds_::Presence_            (keyed, as above)
//   rt/skein/mission                 skein_msgs::msg::dds_::MissionCommand_      (keyed)
// with the same fields in the same order (the same bytes, the same C layout), and every
// writer offers reliable delivery, which a default ROS 2 subscriber asks for; skein's own
// best-effort readers are still served best effort.
#pragma once

#include <cstdint>
#include <string>

#include "skein/dds/entity.hpp"
#include "skein/mission/scenario.hpp"

namespace skein::dds {

enum class ClockMode : std::uint8_t { Lockstep = 0, Realtime = 1 };
const char* to_string(ClockMode m);

enum class Naming : std::uint8_t { Skein = 0, Ros2 = 1 };
/// The naming of this process's topics and types: set once by start() (from the scenario's
/// dds.naming) before any entity is made; Skein until then.
void set_naming(Naming n);
Naming naming();
inline Naming naming_of(const Scenario& sc) { return sc.ros2_naming ? Naming::Ros2 : Naming::Skein; }
/// Whether this process's states travel as CompactVehicleState (the scenario's
/// dds.compact_states) on the same topics: set once by start() with the naming; false until
/// then. state_type() follows it, and a state's writer and readers take its C type.
void set_compact_states(bool on);
bool compact_states();

std::string state_topic(int vehicle_id, Naming n = naming());
std::string ref_topic(int follower_id, Naming n = naming());
/// The leaders' trajectories (controller.reference_mode: trajectory): one topic for every leader.
std::string trajectory_topic(Naming n = naming());
std::string presence_topic(Naming n = naming());
std::string mission_topic(Naming n = naming());
std::string batch_topic();
/// Every state topic, every reference topic, every topic of the swarm, as DDS Security
/// permissions and statistics name them (fnmatch patterns).
std::string state_topics(Naming n = naming());
std::string ref_topics(Naming n = naming());
std::string all_topics(Naming n = naming());
/// The IDL type of each topic under the naming (the C layout is the same in both).
const dds_topic_descriptor_t* state_type();
const dds_topic_descriptor_t* ref_type();
const dds_topic_descriptor_t* trajectory_type();
const dds_topic_descriptor_t* presence_type();
const dds_topic_descriptor_t* mission_type();
const dds_topic_descriptor_t* batch_type();

Qos state_qos(ClockMode m);
Qos ref_qos(ClockMode m);
Qos control_qos();  // presence and mission
/// A writer's QoS from its topic's: under ROS 2 naming, reliable (see above).
Qos offered(Qos q);

/// A scenario hash as every log and message prints it (16 hex digits).
std::string hash_text(std::uint64_t hash);

}  // namespace skein::dds
