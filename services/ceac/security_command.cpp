// ceac security init DIR: the lab's DDS-Security material (CAs, one identity per role, signed
// governance and least-privilege permissions); docs/security.md. The logic is in
// common/security/lab_security.*.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "security/lab_security.hpp"

namespace ceac::cli {

void add_security_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<security::InitOptions>();
  CLI::App* cmd = app.add_subcommand("security", "The lab's DDS-Security certificates");
  cmd->require_subcommand(1);
  CLI::App* init = cmd->add_subcommand(
      "init",
      "Create the lab CAs, one identity per role, signed governance and permissions (what "
      "exists is kept)");
  init->add_option("dir", args->dir, "Security directory")->required();
  init->add_option("--days", args->days, "Validity of new certificates (days)")
      ->check(CLI::Range(1, 36500));
  init->add_option("--permissions-days", args->permissions_days,
                   "Validity of governance and permissions (days; default: --days)")
      ->check(CLI::Range(1, 36500));
  init->add_flag("--reissue-permissions", args->reissue_permissions,
                 "Sign governance and every role's permissions again (new validity)");
  init->add_option("--revoke", args->revoke,
                   "Revoke ROLE's identity (into the CRL) and issue it a new one")
      ->delimiter(',');
  init->add_option("--organisation", args->organisation, "O= of every certificate");
  init->callback([args, &run] {
    run = [args]() -> int {
      const auto report = security::init(*args);
      for (const auto& f : report.written) std::cout << "wrote " << f << "\n";
      if (report.written.empty()) std::cout << "nothing to do: " << args->dir << " is complete\n";
      for (const auto& role : security::roles())
        if (auto s = security::check_role(args->dir, role); !s.ok()) {
          std::cerr << "ceac security init: " << s.message() << "\n";
          return 1;
        }
      return 0;
    };
  });
}

}  // namespace ceac::cli
