// A sample's CDR bytes, as they travel: the 4-byte encapsulation header (representation
// identifier, options) and the body in the representation Cyclone writes for the type.
// Cyclone's own serializer makes them, so a sample encoded here is byte for byte what a
// DataWriter puts on the wire (tests/test_dds: CdrOfAWrittenSampleIsItsWireBytes). This
// is how skein sim's MCAP files carry the same payloads as skein run's.
#pragma once

#include <string>

#include "dds/ddsi/ddsi_cdrstream.h"
#include "skein.h"
#include "skein/dds/convert.hpp"

namespace skein::dds {

/// The serialized form of sample, of the IDL type desc describes.
std::string to_cdr(const dds_topic_descriptor_t* desc, const void* sample);

/// Domain messages to their wire bytes, through to_wire (convert.hpp); its buffers hold
/// the IDL's bounds (512 horizon samples, 1000 slots) and are reused.
class CdrEncoder {
 public:
  /// knot_steps: references and trajectories as the scenario's wire carries them (convert.hpp);
  /// compact_states: states as CompactVehicleState (dds.compact_states).
  explicit CdrEncoder(int knot_steps = 1, bool compact_states = false);
  ~CdrEncoder();
  CdrEncoder(const CdrEncoder&) = delete;
  CdrEncoder& operator=(const CdrEncoder&) = delete;
  std::string state(const skein::VehicleStateMsg& m, const WireStamp& s);
  std::string reference(const skein::FormationRefMsg& m, const WireStamp& s);
  std::string trajectory(const skein::LeaderTrajectoryMsg& m, const WireStamp& s);

 private:
  dds_ostreamLE_t os_;
  skein_msg_VehicleState state_{};
  skein_msg_CompactVehicleState compact_{};
  WireReference ref_;
  WireTrajectory traj_;
  int knot_steps_;
  bool compact_states_;
};

}  // namespace skein::dds
