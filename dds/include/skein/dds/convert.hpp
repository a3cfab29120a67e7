// The one place where domain messages (link/messages.hpp) meet the IDL structs.
// from_wire() rejects malformed or non-finite samples: they are counted by the caller and
// never flown.
#pragma once

#include <cstdint>
#include <string>

#include "skein.h"
#include "skein/control/formation_reference.hpp"
#include "skein/link/messages.hpp"

namespace skein::dds {

struct WireStamp {
  std::uint64_t scenario_hash = 0;
  std::int64_t source_time_ns = 0;
};

void to_wire(const skein::VehicleStateMsg& m, const WireStamp& stamp, skein_msg_VehicleState* out);
/// In single precision (dds.compact_states): each real rounded to float.
void to_wire(const skein::VehicleStateMsg& m, const WireStamp& stamp, skein_msg_CompactVehicleState* out);
/// Returns an empty string when the sample is valid, otherwise what is wrong with it.
std::string from_wire(const skein_msg_VehicleState& w, skein::VehicleStateMsg* out);
std::string from_wire(const skein_msg_CompactVehicleState& w, skein::VehicleStateMsg* out);

/// How a scenario's horizons travel (controller.reference_knot_steps, control/knots.hpp):
/// steps > 1, as knots every `steps` samples of dt_s (the control period), and the wire's
/// dt_s is the knot interval, steps dt_s. The receiver expands them with its own dt_s, not
/// the wire's divided by steps, which need not round back to it.
struct Knots {
  int steps = 1;
  double dt_s = 0.0;
};

/// out->p_W_m / v_W_mps must have capacity for m's horizon (see WireReference).
/// knot_steps > 1: the wire carries the horizon's knots; from_wire expands them again, so a
/// message that went through through_knots() comes back as it was.
void to_wire(const skein::FormationRefMsg& m, const WireStamp& stamp, skein_msg_FormationReference* out,
             int knot_steps = 1);
std::string from_wire(const skein_msg_FormationReference& w, skein::FormationRefMsg* out, const Knots& knots = {});

/// out's sequences must have capacity for m (see WireTrajectory).
void to_wire(const skein::LeaderTrajectoryMsg& m, const WireStamp& stamp, skein_msg_LeaderTrajectory* out,
             int knot_steps = 1);
std::string from_wire(const skein_msg_LeaderTrajectory& w, skein::LeaderTrajectoryMsg* out, const Knots& knots = {});

/// Owns the sequence buffers of one outgoing LeaderTrajectory.
class WireTrajectory {
 public:
  WireTrajectory(std::uint32_t samples, std::uint32_t vehicles);
  ~WireTrajectory();
  WireTrajectory(const WireTrajectory&) = delete;
  WireTrajectory& operator=(const WireTrajectory&) = delete;
  skein_msg_LeaderTrajectory* get() { return &msg_; }

 private:
  skein_msg_LeaderTrajectory msg_{};
};

/// Owns the sequence buffers of one outgoing FormationReference.
class WireReference {
 public:
  explicit WireReference(std::uint32_t capacity);
  ~WireReference();
  WireReference(const WireReference&) = delete;
  WireReference& operator=(const WireReference&) = delete;
  skein_msg_FormationReference* get() { return &msg_; }

 private:
  skein_msg_FormationReference msg_{};
};

}  // namespace skein::dds
