#include "skein/dds/qos.hpp"

#include <cstddef>
#include <cstdio>

#include "skein.h"
#include "skein_msgs.h"

namespace skein::dds {

std::string hash_text(std::uint64_t h) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

const char* to_string(ClockMode m) { return m == ClockMode::Lockstep ? "lockstep" : "realtime"; }

namespace {
Naming g_naming = Naming::Skein;
bool g_compact_states = false;
constexpr bool ros2(Naming n) { return n == Naming::Ros2; }
}  // namespace

void set_naming(Naming n) { g_naming = n; }
Naming naming() { return g_naming; }
void set_compact_states(bool on) { g_compact_states = on; }
bool compact_states() { return g_compact_states; }

std::string state_topic(int id, Naming n) {
  return ros2(n) ? "rt/skein/vehicle_" + std::to_string(id) + "/state" : "skein_state_" + std::to_string(id);
}
std::string ref_topic(int id, Naming n) {
  return ros2(n) ? "rt/skein/vehicle_" + std::to_string(id) + "/reference" : "skein_ref_" + std::to_string(id);
}
std::string trajectory_topic(Naming n) { return ros2(n) ? "rt/skein/trajectory" : "skein_traj"; }
std::string presence_topic(Naming n) { return ros2(n) ? "rt/skein/presence" : "skein_presence"; }
std::string mission_topic(Naming n) { return ros2(n) ? "rt/skein/mission" : "skein_mission"; }
std::string batch_topic() { return "skein_states"; }
std::string state_topics(Naming n) { return ros2(n) ? "rt/skein/vehicle_*/state" : "skein_state_*"; }
std::string ref_topics(Naming n) { return ros2(n) ? "rt/skein/vehicle_*/reference" : "skein_ref_*"; }
std::string all_topics(Naming n) { return ros2(n) ? "rt/skein/*" : "skein_*"; }

// Both IDLs make the same C structs (idl/ros2 is generated from idl/skein.idl with the
// same fields in the same order), so a sample of one is a sample of the other.
static_assert(sizeof(skein_msg_VehicleState) == sizeof(skein_msgs_msg_dds__VehicleState_));
static_assert(sizeof(skein_msg_CompactVehicleState) == sizeof(skein_msgs_msg_dds__CompactVehicleState_));
static_assert(offsetof(skein_msg_CompactVehicleState, truth_v_W_mps) ==
              offsetof(skein_msgs_msg_dds__CompactVehicleState_, truth_v_w_mps));
static_assert(sizeof(skein_msg_FormationReference) == sizeof(skein_msgs_msg_dds__FormationReference_));
static_assert(sizeof(skein_msg_LeaderTrajectory) == sizeof(skein_msgs_msg_dds__LeaderTrajectory_));
static_assert(sizeof(skein_msg_Presence) == sizeof(skein_msgs_msg_dds__Presence_));
static_assert(sizeof(skein_msg_MissionCommand) == sizeof(skein_msgs_msg_dds__MissionCommand_));
static_assert(offsetof(skein_msg_VehicleState, truth_v_W_mps) == offsetof(skein_msgs_msg_dds__VehicleState_, truth_v_w_mps));
static_assert(offsetof(skein_msg_LeaderTrajectory, slots) == offsetof(skein_msgs_msg_dds__LeaderTrajectory_, slots));
static_assert(offsetof(skein_msg_Presence, ready) == offsetof(skein_msgs_msg_dds__Presence_, ready));

const dds_topic_descriptor_t* state_type() {
  if (g_compact_states)
    return ros2(g_naming) ? &skein_msgs_msg_dds__CompactVehicleState__desc : &skein_msg_CompactVehicleState_desc;
  return ros2(g_naming) ? &skein_msgs_msg_dds__VehicleState__desc : &skein_msg_VehicleState_desc;
}
const dds_topic_descriptor_t* ref_type() {
  return ros2(g_naming) ? &skein_msgs_msg_dds__FormationReference__desc : &skein_msg_FormationReference_desc;
}
const dds_topic_descriptor_t* trajectory_type() {
  return ros2(g_naming) ? &skein_msgs_msg_dds__LeaderTrajectory__desc : &skein_msg_LeaderTrajectory_desc;
}
const dds_topic_descriptor_t* presence_type() {
  return ros2(g_naming) ? &skein_msgs_msg_dds__Presence__desc : &skein_msg_Presence_desc;
}
const dds_topic_descriptor_t* mission_type() {
  return ros2(g_naming) ? &skein_msgs_msg_dds__MissionCommand__desc : &skein_msg_MissionCommand_desc;
}

const dds_topic_descriptor_t* batch_type() { return &skein_msg_StateBatch_desc; }

Qos offered(Qos q) {
  if (ros2(g_naming)) q.reliable(DDS_SECS(1));
  return q;
}

Qos state_qos(ClockMode m) {
  Qos q;
  if (m == ClockMode::Lockstep)
    q.reliable(DDS_SECS(1)).keep_all();
  else
    q.best_effort().keep_last(16);
  return q;
}

Qos ref_qos(ClockMode m) {
  Qos q;
  if (m == ClockMode::Lockstep)
    q.reliable(DDS_SECS(1)).keep_all();
  else  // best effort: the newest wins, and nothing waits on a round trip (docs/architecture.md,
        // "Topics and QoS"); 4: an agent takes once a step, so a late reference is not
        // overwritten before it is taken
    q.best_effort().keep_last(4);
  return q;
}

Qos control_qos() {
  Qos q;
  q.reliable(DDS_SECS(1)).keep_last(1).transient_local();
  return q;
}

}  // namespace skein::dds
