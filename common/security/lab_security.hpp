#pragma once
// The lab's DDS-Security material: two certificate authorities, one identity per service role,
// a signed governance and signed least-privilege permissions per role (docs/security.md).
// Pure OpenSSL: knows nothing of DDS; common/dds/participant.cpp turns a role's files into the
// Fast DDS dds.sec.* properties.
//
// Layout of a security directory DIR:
//   DIR/ca/identity_ca.pem        identity CA certificate (every host)
//   DIR/ca/identity_ca_key.pem    its private key (operator's machine only)
//   DIR/ca/permissions_ca.pem     permissions CA certificate (every host)
//   DIR/ca/permissions_ca_key.pem its private key (operator's machine only)
//   DIR/ca/identity_crl.pem       revoked identities, once a role was revoked (every host)
//   DIR/governance.xml, .p7s      the domain rules, S/MIME-signed by the permissions CA
//   DIR/<role>/identity.pem       the role's certificate (CN = role)
//   DIR/<role>/identity_key.pem   its private key (hosts that run the role)
//   DIR/<role>/permissions.xml, .p7s  the role's grant, S/MIME-signed by the permissions CA
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "util/status.hpp"

namespace ceac::security {

class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a role may publish and subscribe (exact topic names).
struct Grant {
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
};

/// The roles, in the order of the table in docs/security.md.
const std::vector<std::string>& roles();
/// Role -> grant: the least-privilege table, from the services' actual readers and writers.
const std::map<std::string, Grant>& grants();
/// Every topic of the platform (common/dds/topics.hpp; a test checks they agree).
const std::vector<std::string>& all_topics();

/// The role of a participant named `name`: "ceac-controller" -> "controller",
/// "ceac-session" -> "session"; "" if the name is no role's.
std::string role_of_participant(const std::string& name);

struct InitOptions {
  std::string dir;
  int days = 365;                    ///< validity of new certificates (CA certificates: 10x)
  int permissions_days = 0;          ///< validity of governance / permissions; 0 = `days`
  bool reissue_permissions = false;  ///< re-sign governance and every role's permissions
  std::vector<std::string> revoke;   ///< roles whose identity is revoked and issued anew
  std::string organisation = "CEAC lab";
  int domain_min = 0, domain_max = 232;
};

/// What init did, one line per file written (for the command's output).
struct InitReport {
  std::vector<std::string> written;
};

/// Creates what is missing in `dir` (CAs, identities, governance, permissions); keeps what
/// exists unless asked to re-sign (reissue_permissions) or revoke. Throws SecurityError naming
/// the file on any failure.
InitReport init(const InitOptions& options);

/// The files a participant of `role` needs, as absolute paths.
struct RoleFiles {
  std::string identity_ca, identity_certificate, private_key;
  std::string permissions_ca, governance, permissions;
  std::string identity_crl;  ///< empty when no identity was ever revoked
};
RoleFiles role_files(const std::string& dir, const std::string& role);

/// Every file of `role` is there, parses, is signed by the lab's CAs and is valid now; the key
/// matches the certificate. The error names the file and what is wrong.
util::Status check_role(const std::string& dir, const std::string& role);

/// The certificate's subject as Fast DDS compares it with a grant (RFC 2253).
std::string subject_of(const std::string& certificate_pem_file);

/// `text` S/MIME-signed (clear-signed, PKCS7_TEXT) with the CA certificate and key in those
/// files, as governance and permissions are; for tests that forge documents.
std::string sign_document(const std::string& text, const std::string& ca_certificate_file,
                          const std::string& ca_key_file);

/// The governance and permissions XML (exposed for tests and docs).
std::string governance_xml(int domain_min, int domain_max);
std::string permissions_xml(const std::string& role, const std::string& subject,
                            const std::string& not_before, const std::string& not_after,
                            int domain_min, int domain_max);

}  // namespace ceac::security
