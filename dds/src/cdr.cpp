#include "skein/dds/cdr.hpp"

#include <stdexcept>

namespace skein::dds {

namespace {

/// Cyclone's serializer into os (its buffer kept and reused), after the encapsulation header.
std::string serialize(dds_ostreamLE_t* os, const dds_topic_descriptor_t* desc, const void* sample) {
  // Cyclone (0.10) writes a final type's data in XCDR1, which needs no DHEADERs; its
  // encapsulation header is CDR_LE (0x0001) with zero options.
  if (dds_stream_minimum_xcdr_version(desc->m_ops) != 1)
    throw std::logic_error(std::string("CDR: ") + desc->m_typename + " needs XCDR2, which this encoder does not write");
  os->x.m_index = 0;
  dds_stream_writeLE(os, static_cast<const char*>(sample), desc->m_ops);
  std::string out;
  out.reserve(4 + os->x.m_index);
  out.append("\x00\x01\x00\x00", 4);
  out.append(reinterpret_cast<const char*>(os->x.m_buffer), os->x.m_index);
  return out;
}

}  // namespace

std::string to_cdr(const dds_topic_descriptor_t* desc, const void* sample) {
  dds_ostreamLE_t os;
  dds_ostreamLE_init(&os, 0, 1);
  std::string out;
  try {
    out = serialize(&os, desc, sample);
  } catch (...) {
    dds_ostreamLE_fini(&os);
    throw;
  }
  dds_ostreamLE_fini(&os);
  return out;
}

CdrEncoder::CdrEncoder(int knot_steps, bool compact_states)
    : ref_(512), traj_(512, 1000), knot_steps_(knot_steps), compact_states_(compact_states) {
  dds_ostreamLE_init(&os_, 1024, 1);
}

CdrEncoder::~CdrEncoder() { dds_ostreamLE_fini(&os_); }

std::string CdrEncoder::state(const skein::VehicleStateMsg& m, const WireStamp& s) {
  if (compact_states_) {
    to_wire(m, s, &compact_);
    return serialize(&os_, &skein_msg_CompactVehicleState_desc, &compact_);
  }
  to_wire(m, s, &state_);
  return serialize(&os_, &skein_msg_VehicleState_desc, &state_);
}

std::string CdrEncoder::reference(const skein::FormationRefMsg& m, const WireStamp& s) {
  to_wire(m, s, ref_.get(), knot_steps_);
  return serialize(&os_, &skein_msg_FormationReference_desc, ref_.get());
}

std::string CdrEncoder::trajectory(const skein::LeaderTrajectoryMsg& m, const WireStamp& s) {
  to_wire(m, s, traj_.get(), knot_steps_);
  return serialize(&os_, &skein_msg_LeaderTrajectory_desc, traj_.get());
}

}  // namespace skein::dds
