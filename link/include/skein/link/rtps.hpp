// What an RTPS message carries, from its submessages (RTPS 2.x, section 9.4): a 20-byte
// header ("RTPS", version, vendor, the sender's 12-byte GUID prefix), then submessages of
// id (1 B), flags (1 B; bit 0: little-endian) and length (2 B, the bytes after these 4; 0
// only for the last: "to the end"). DATA (0x15) and DATA_FRAG (0x16) name their writer's
// entity id at bytes 8..11 of their body (after extra flags, the offset to
// inline QoS and the reader's id); its last byte, the entity kind, has bits 0xc0
// set for a built-in entity (discovery: SPDP, SEDP, liveliness) and clear for a user's.
// skein-netem classifies what crosses its line with it (--stats).
#pragma once

#include <cstddef>
#include <cstdint>

namespace skein {

enum class RtpsKind : std::uint8_t {
  Data = 0,       // a user writer's DATA or DATA_FRAG
  Discovery = 1,  // no user data, a built-in writer's DATA
  Control = 2,    // heartbeats, acknowledgements, gaps, INFO_* only
  Other = 3       // not an RTPS message
};
constexpr const char* kRtpsKindNames[] = {"data", "discovery", "control", "other"};
constexpr std::size_t kRtpsKinds = sizeof kRtpsKindNames / sizeof kRtpsKindNames[0];

/// The kind of the message p[0, n); a submessage cut short (a partial copy) ends the walk.
inline RtpsKind rtps_kind(const unsigned char* p, std::size_t n) {
  if (n < 20 || p[0] != 'R' || p[1] != 'T' || p[2] != 'P' || p[3] != 'S') return RtpsKind::Other;
  bool discovery = false;
  for (std::size_t at = 20; at + 4 <= n;) {
    const unsigned id = p[at], flags = p[at + 1];
    const std::size_t len = (flags & 1u) ? (p[at + 2] | (static_cast<std::size_t>(p[at + 3]) << 8))
                                         : ((static_cast<std::size_t>(p[at + 2]) << 8) | p[at + 3]);
    if ((id == 0x15 || id == 0x16) && at + 4 + 12 <= n) {
      if ((p[at + 4 + 11] & 0xc0) == 0xc0) discovery = true;
      else return RtpsKind::Data;
    }
    if (len == 0) break;
    at += 4 + len;
  }
  return discovery ? RtpsKind::Discovery : RtpsKind::Control;
}

}  // namespace skein
