// DDS Security credentials of one process (docs/security.md): where they lie in a key
// folder made by `skein keys`, the check a process makes before it joins a domain, and the
// participant QoS properties that load Cyclone's authentication, access-control and
// cryptographic plugins with them.
//
// A key folder DIR holds
//   identity_ca.pem, permissions_ca.pem      the two trust anchors (public)
//   governance.p7s (and .xml)                the domain's rules, signed by the permissions CA
//   <name>/cert.pem, <name>/key.pem          one identity per process: vehicle-<id>, monitor
//   <name>/permissions.p7s (and .xml)        what that identity may publish and subscribe
//   ca-private/                              the CAs' keys: never deployed to a vehicle
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "skein/mission/scenario.hpp"

namespace skein::dds {

struct Credentials {
  std::string identity_ca, permissions_ca, governance;  // shared by the swarm
  std::string certificate, private_key, permissions;    // this process's own
  std::string name;                                     // vehicle-<id> or monitor
};

/// The credentials of process `name` in key folder `dir` (paths only; nothing is read).
Credentials credentials_in(const std::string& dir, const std::string& name);
/// vehicle-<id>, the name of a vehicle's identity.
std::string vehicle_identity(int id);

/// Empty when the credentials can be used at wall time now_s (seconds since 1970), else
/// "FILE: reason": a file missing, unreadable or malformed; a private key readable by
/// others; a certificate expired or not yet valid, not issued by identity_ca.pem, or not
/// the key's; a document not signed by permissions_ca.pem; permissions for another
/// subject, or outside their validity.
std::string check_credentials(const Credentials& c, std::int64_t now_s);

/// What one identity may do on the swarm's topics (DDS topic expressions, fnmatch style).
struct Grant {
  std::string name;                      // vehicle-<id> or monitor
  std::vector<std::string> publish, subscribe;
};

/// The grants of a scenario's processes, least privilege (docs/security.md):
///   vehicle i   publishes its own skein_state_<i> and its Presence; reads every state, the
///               mission, the Presence records and its own reference topic;
///   leader      also publishes the mission and every follower's reference. When the scenario
///               lets leadership change (controller.election), every vehicle may become leader,
///               so every vehicle holds this grant and may read every reference topic; the
///               application binds each reference to the term's leader (sample_history.hpp);
///   monitor     publishes only its Presence (so that the leader can wait for it); reads all.
std::vector<Grant> grants_for(const skein::Scenario& sc);

/// The governance document: authentication required, join access control on, discovery and
/// liveliness encrypted, every skein topic access-controlled with data and metadata encrypted.
std::string governance_xml();
/// One identity's permissions document for subject (RFC 2253), valid [from_s, to_s].
std::string permissions_xml(const Grant& g, const std::string& subject, std::int64_t from_s, std::int64_t to_s);

/// credentials_in(dir, name) checked now: "" and *out set, or what check_credentials says.
/// With a scenario name, the certificate must also have been made for it (its OU).
std::string load_credentials(const std::string& dir, const std::string& name, Credentials* out,
                             const std::string& scenario = "");

/// Sets the dds.sec.* properties on a participant QoS (Cyclone's plugins, these files).
void apply_credentials(const Credentials& c, dds_qos_t* qos);

}  // namespace skein::dds
