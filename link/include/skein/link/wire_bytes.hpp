// What one sample costs on the wire, in bytes, as the network model charges a shared channel
// (network.hpp Traffic, channel.hpp). The serialized sizes are XCDR1 of the IDL's final types
// with their 4-byte encapsulation header (idl/skein.idl; tests/test_wire holds them to
// Cyclone's own serializer); a datagram adds one sample's headers:
//
//   IP 20 + UDP 8 + RTPS header 20 + INFO_TS 12 + DATA submessage 24 = 84 B.
//
//   VehicleState                436 B        CompactVehicleState  252 B
//   FormationReference          84 + 48 n    (n samples or knots: two sequences of Vec3)
//   LeaderTrajectory            96 + 64 n + 8 m   (n samples: p, v, tangent; m slots)
#pragma once

#include <cstddef>

namespace skein {

constexpr std::size_t kDatagramHeaderBytes = 84;

constexpr std::size_t state_cdr_bytes(bool compact) { return compact ? 252 : 436; }
constexpr std::size_t reference_cdr_bytes(std::size_t samples) { return 84 + 48 * samples; }
constexpr std::size_t trajectory_cdr_bytes(std::size_t samples, std::size_t slots) {
  return 96 + 64 * samples + 8 * slots;
}

}  // namespace skein
