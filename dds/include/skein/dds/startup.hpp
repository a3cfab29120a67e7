// How every swarm process joins DDS, written once (skein-agent, skein-monitor): the options
// they share (--mode, --domain, --security), and the start-up after the scenario is loaded:
// this identity's DDS Security credentials checked against the scenario, the shipped
// loopback configuration unless CYCLONEDDS_URI names one, lockstep scheduling, and the stop
// signals handled. The participant itself is made by the process (dds/entity.hpp).
#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "skein/dds/qos.hpp"
#include "skein/dds/security.hpp"
#include "skein/mission/scenario.hpp"

namespace skein::dds {

struct JoinOptions {
  std::string mode = "lockstep";  // the swarm's clock: lockstep or realtime
  int domain = 0;
  std::string security;           // DDS Security key folder (skein keys); "": plain DDS
  bool multicast = false;         // the shipped multicast loopback configuration (process.hpp)
  Credentials credentials;        // this process's, from it (start())

  ClockMode clock() const { return mode == "lockstep" ? ClockMode::Lockstep : ClockMode::Realtime; }
  const Credentials* credentials_or_null() const { return security.empty() ? nullptr : &credentials; }
  /// "no DDS Security" or "DDS Security as <identity>", for the start-up log line.
  std::string security_text() const;
};

/// Adds --mode, --domain, --multicast and --security (mode_help and security_help say what they mean to
/// this program) to app.
void add_join_options(CLI::App& app, JoinOptions* o, const std::string& mode_help, const std::string& security_help);

/// The start-up once the scenario is loaded (see above). Returns the DDS configuration's URI,
/// or nullopt after logging why the process cannot join (bad credentials, or multicast where
/// there is none: exit kExitBadInput).
std::optional<std::string> start(JoinOptions* o, const std::string& identity, const Scenario& sc);

/// Why a relay (skein-relay, an agent's --relay) cannot serve sc, or "": its batches carry
/// full VehicleStates, so a scenario of compact states flies without one.
std::string relay_refusal(const Scenario& sc);

}  // namespace skein::dds
