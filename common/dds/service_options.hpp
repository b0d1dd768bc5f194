#pragma once
// The command-line options every process on DDS shares (--domain, --profiles,
// --participant-profile, --security, --security-role; services add --log-level, --log-file), in one
// place so that they read the same everywhere (docs/deployment.md).
#include <CLI/CLI.hpp>
#include <string>

#include "dds/participant.hpp"

namespace ceac::dds {

/// The DDS flags of any process that joins the domain (services and `ceac` tools alike).
struct DdsFlags {
  /// Participant options: CEAC_DDS_DOMAIN / CEAC_DDS_PROFILES / CEAC_DDS_PROFILE /
  /// CEAC_SECURITY_DIR / CEAC_SECURITY_ROLE, then the flags.
  ParticipantOptions base = options_from_environment();
  int domain = -1;  ///< --domain; < 0 = the environment's (or 0)

  /// The participant options for this process: --domain applied, named `name`.
  ParticipantOptions participant(const std::string& name) const {
    ParticipantOptions o = base;
    if (domain >= 0) o.domain_id = domain;
    o.name = name;
    return o;
  }
};

/// A service's shared flags: the DDS ones and where its log goes.
struct ServiceOptions {
  DdsFlags dds;
  std::string log_level;  ///< --log-level; empty = the service's configured level
  std::string log_file;   ///< --log-file; empty = console only

  ParticipantOptions participant(const std::string& service_name) const {
    return dds.participant(service_name);
  }
  /// --log-level if given, else `configured`.
  std::string level_or(const std::string& configured) const {
    return log_level.empty() ? configured : log_level;
  }
};

/// Adds --domain, --profiles, --participant-profile to a command line.
inline void add_dds_flags(CLI::App& app, DdsFlags& f) {
  // Range-checked here: a negative id was read as "not given" and silently became domain 0.
  app.add_option("--domain", f.domain, "DDS domain id (default: CEAC_DDS_DOMAIN or 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--profiles", f.base.profiles_file, "Fast DDS XML profiles file");
  app.add_option("--participant-profile", f.base.profile, "Participant profile name");
  app.add_option("--security", f.base.security_dir,
                 "DDS-Security directory from `ceac security init` (default: CEAC_SECURITY_DIR; "
                 "none = unsecured; docs/security.md)");
  app.add_option("--security-role", f.base.security_role,
                 "Identity to take from the security directory (default: CEAC_SECURITY_ROLE, "
                 "else this program's role)");
}

/// Adds the shared options to a service's command line.
inline void add_service_options(CLI::App& app, ServiceOptions& o) {
  add_dds_flags(app, o.dds);
  app.add_option("--log-level", o.log_level,
                 "Log level: trace debug info warn error (default: config or info)");
  app.add_option("--log-file", o.log_file, "Rotating log file (default: console only)");
}

}  // namespace ceac::dds
