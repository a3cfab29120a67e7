#include "skein/dds/qos.hpp"

#include <cstdio>

namespace skein::dds {

std::string hash_text(std::uint64_t h) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

const char* to_string(ClockMode m) { return m == ClockMode::Lockstep ? "lockstep" : "realtime"; }

std::string state_topic(int id) { return "skein_state_" + std::to_string(id); }
std::string ref_topic(int id) { return "skein_ref_" + std::to_string(id); }
const char* trajectory_topic() { return "skein_traj"; }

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
