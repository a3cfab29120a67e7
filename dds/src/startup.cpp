#include "skein/dds/startup.hpp"

#include "skein/process/process.hpp"

namespace skein::dds {

std::string JoinOptions::security_text() const {
  return security.empty() ? "no DDS Security" : "DDS Security as " + credentials.name;
}

void add_join_options(CLI::App& app, JoinOptions* o, const std::string& mode_help, const std::string& security_help) {
  app.add_option("--mode", o->mode, mode_help)->check(CLI::IsMember({"lockstep", "realtime"}))->capture_default_str();
  app.add_option("--domain", o->domain, "DDS domain id (one swarm per domain)")
      ->check(CLI::Range(0, 230))
      ->capture_default_str();
  app.add_flag("--multicast", o->multicast,
               "One-to-many delivery: discovery and data by multicast on loopback (needs lo with multicast, "
               "inside a network namespace of your own)");
  app.add_option("--security", o->security, security_help);
}

std::optional<std::string> start(JoinOptions* o, const std::string& identity, const Scenario& sc) {
  set_naming(naming_of(sc));
  set_compact_states(sc.compact_states);
  if (!o->security.empty())
    if (const std::string e = load_credentials(o->security, identity, &o->credentials, sc.name); !e.empty()) {
      process::log("error: --security: %s", e.c_str());
      return std::nullopt;
    }
  if (o->multicast)
    if (const std::string e = process::multicast_refusal(); !e.empty()) {
      process::log("error: %s", e.c_str());
      return std::nullopt;
    }
  std::string uri = process::use_default_dds_config(sc.vehicles.size(), o->multicast);
  if (o->mode == "lockstep")
    if (const std::string e = process::schedule_lockstep(); !e.empty()) process::log("warning: %s", e.c_str());
  process::install_stop_handlers();
  return uri;
}

std::string relay_refusal(const Scenario& sc) {
  if (!sc.compact_states) return {};
  return "dds.compact_states: a relay's batches carry full VehicleStates; fly a scenario of compact states "
         "without --relay (docs/network.md)";
}

}  // namespace skein::dds
