#pragma once
// The command-line options every service shares (--domain, --profiles, --participant-profile,
// --log-level, --log-file), in one place so that they read the same everywhere (docs/cli.md).
#include <CLI/CLI.hpp>
#include <string>

#include "dds/participant.hpp"

namespace ceac::dds {

struct ServiceOptions {
  /// Participant options: CEAC_DDS_DOMAIN / CEAC_DDS_PROFILES / CEAC_DDS_PROFILE, then the flags.
  ParticipantOptions dds = options_from_environment();
  int domain = -1;        ///< --domain; < 0 = the environment's (or 0)
  std::string log_level;  ///< --log-level; empty = the service's configured level
  std::string log_file;   ///< --log-file; empty = console only

  /// The participant options for this service: --domain applied, named after the service.
  ParticipantOptions participant(const std::string& service_name) const {
    ParticipantOptions o = dds;
    if (domain >= 0) o.domain_id = domain;
    o.name = service_name;
    return o;
  }
  /// --log-level if given, else `configured`.
  std::string level_or(const std::string& configured) const {
    return log_level.empty() ? configured : log_level;
  }
};

/// Adds the shared options to a service's command line.
inline void add_service_options(CLI::App& app, ServiceOptions& o) {
  app.add_option("--domain", o.domain, "DDS domain id (default: CEAC_DDS_DOMAIN or 0)");
  app.add_option("--profiles", o.dds.profiles_file, "Fast DDS XML profiles file");
  app.add_option("--participant-profile", o.dds.profile, "Participant profile name");
  app.add_option("--log-level", o.log_level,
                 "Log level: trace debug info warn error (default: config or info)");
  app.add_option("--log-file", o.log_file, "Rotating log file (default: console only)");
}

}  // namespace ceac::dds
