#include "security/lab_security.hpp"

#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

namespace ceac::security {

namespace fs = std::filesystem;

namespace {

// ---- the role / topic table ----

const char* const kTrackerPose = "ceac/tracker/pose";
const char* const kTrunkAngle = "ceac/trunk/angle";
const char* const kTrackerCommand = "ceac/tracker/command";
const char* const kElbowCommand = "ceac/elbow/command";
const char* const kElbowState = "ceac/elbow/state";
const char* const kControllerState = "ceac/controller/state";
const char* const kParameters = "ceac/controller/parameters";
const char* const kHeartbeat = "ceac/health/heartbeat";
const char* const kMocapFrame = "ceac/mocap/frame";
const char* const kTaskCommand = "ceac/task/command";
const char* const kTaskState = "ceac/task/state";
const char* const kSessionEvents = "ceac/session/events";
const char* const kTimeRequest = "ceac/clock/request";
const char* const kTimeResponse = "ceac/clock/response";
const char* const kClockOffset = "ceac/clock/offset";

// ---- OpenSSL ownership ----

struct Free {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(X509_CRL* p) const { X509_CRL_free(p); }
  void operator()(X509_STORE* p) const { X509_STORE_free(p); }
  void operator()(X509_STORE_CTX* p) const { X509_STORE_CTX_free(p); }
  void operator()(BIO* p) const { BIO_free_all(p); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
  void operator()(BIGNUM* p) const { BN_free(p); }
  void operator()(ASN1_STRING* p) const { ASN1_STRING_free(p); }  // ASN1_INTEGER, ASN1_TIME
};
template <typename T>
using Own = std::unique_ptr<T, Free>;

/// The OpenSSL error queue in words (and cleared), for messages that name what failed.
std::string ssl_errors() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof(buf));
    if (!out.empty()) out += "; ";
    out += buf;
  }
  return out.empty() ? std::string("no OpenSSL detail") : out;
}

[[noreturn]] void fail(const std::string& what) {
  throw SecurityError(what + " (" + ssl_errors() + ")");
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SecurityError("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Writes atomically (temp + rename) so that a failed run never leaves half a file;
/// private keys are created 0600.
void write_text(const std::string& path, const std::string& text, bool secret = false) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw SecurityError("cannot write " + path);
    out << text;
    if (!out) throw SecurityError("cannot write " + path);
  }
  if (secret) ::chmod(tmp.c_str(), 0600);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw SecurityError("cannot write " + path + ": " + ec.message());
}

std::string bio_text(BIO* bio) {
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(bio, &mem);
  return mem ? std::string(mem->data, mem->length) : std::string();
}

Own<EVP_PKEY> new_key() {
  // P-256 ECDSA: one of the two algorithms PKI-DH accepts (ecdsa-with-SHA256), and fast.
  Own<EVP_PKEY> key(EVP_EC_gen("P-256"));
  if (!key) fail("cannot generate a P-256 key");
  return key;
}

void write_key(const std::string& path, EVP_PKEY* key) {
  Own<BIO> bio(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_PrivateKey(bio.get(), key, nullptr, nullptr, 0, nullptr, nullptr))
    fail("cannot encode the key for " + path);
  write_text(path, bio_text(bio.get()), true);
}

void write_cert(const std::string& path, X509* cert) {
  Own<BIO> bio(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509(bio.get(), cert)) fail("cannot encode the certificate for " + path);
  write_text(path, bio_text(bio.get()));
}

Own<EVP_PKEY> load_key(const std::string& path) {
  Own<BIO> bio(BIO_new_file(path.c_str(), "r"));
  if (!bio) throw SecurityError("cannot read " + path);
  Own<EVP_PKEY> key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
  if (!key) fail(path + " is not a PEM private key");
  return key;
}

Own<X509> load_cert(const std::string& path) {
  Own<BIO> bio(BIO_new_file(path.c_str(), "r"));
  if (!bio) throw SecurityError("cannot read " + path);
  Own<X509> cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(path + " is not a PEM certificate");
  return cert;
}

void add_ext(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (ext == nullptr) fail(std::string("cannot make certificate extension ") + value);
  X509_add_ext(cert, ext, -1);
  X509_EXTENSION_free(ext);
}

/// A certificate for `key` named O=organisation, CN=common_name, signed by issuer_key (issuer
/// null: self-signed CA). Serial: 128 random bits, so that a re-issued identity never shares
/// the serial a CRL revokes.
Own<X509> make_cert(EVP_PKEY* key, const std::string& organisation, const std::string& common_name,
                    int days, X509* issuer, EVP_PKEY* issuer_key) {
  Own<X509> cert(X509_new());
  if (!cert) fail("cannot allocate a certificate");
  X509_set_version(cert.get(), 2);
  Own<BIGNUM> bn(BN_new());
  BN_rand(bn.get(), 127, BN_RAND_TOP_ANY, BN_RAND_BOTTOM_ANY);
  Own<ASN1_INTEGER> serial(BN_to_ASN1_INTEGER(bn.get(), nullptr));
  X509_set_serialNumber(cert.get(), serial.get());
  // A minute back: hosts whose clocks differ slightly still accept a fresh certificate.
  X509_gmtime_adj(X509_getm_notBefore(cert.get()), -60);
  X509_gmtime_adj(X509_getm_notAfter(cert.get()), static_cast<long>(days) * 86400L);
  X509_set_pubkey(cert.get(), key);
  X509_NAME* name = X509_get_subject_name(cert.get());
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_UTF8,
                             reinterpret_cast<const unsigned char*>(organisation.c_str()), -1, -1,
                             0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8,
                             reinterpret_cast<const unsigned char*>(common_name.c_str()), -1, -1,
                             0);
  X509* signer = issuer ? issuer : cert.get();
  X509_set_issuer_name(cert.get(), X509_get_subject_name(signer));
  if (issuer == nullptr) {
    add_ext(cert.get(), signer, NID_basic_constraints, "critical,CA:TRUE");
    // digitalSignature: the permissions CA signs governance / permissions (S/MIME) itself.
    add_ext(cert.get(), signer, NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature");
  } else {
    add_ext(cert.get(), signer, NID_basic_constraints, "critical,CA:FALSE");
    add_ext(cert.get(), signer, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  add_ext(cert.get(), signer, NID_subject_key_identifier, "hash");
  add_ext(cert.get(), signer, NID_authority_key_identifier, "keyid:always");
  if (!X509_sign(cert.get(), issuer_key ? issuer_key : key, EVP_sha256()))
    fail("cannot sign the certificate of " + common_name);
  return cert;
}

/// `text` signed as `openssl smime -sign -text` does: clear-signed multipart S/MIME, the content
/// with a text/plain MIME header (Fast DDS verifies with PKCS7_TEXT).
std::string smime_sign(const std::string& text, X509* signer, EVP_PKEY* key,
                       const std::string& what) {
  const int flags = PKCS7_TEXT | PKCS7_DETACHED | PKCS7_STREAM;
  Own<BIO> in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  Own<PKCS7> p7(PKCS7_sign(signer, key, nullptr, in.get(), flags));
  if (!p7) fail("cannot sign " + what);
  Own<BIO> out(BIO_new(BIO_s_mem()));
  if (!SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags))
    fail("cannot write the S/MIME of " + what);
  return bio_text(out.get());
}

std::string utc_stamp(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

struct Paths {
  fs::path dir;
  fs::path ca() const { return dir / "ca"; }
  std::string identity_ca() const { return (ca() / "identity_ca.pem").string(); }
  std::string identity_ca_key() const { return (ca() / "identity_ca_key.pem").string(); }
  std::string permissions_ca() const { return (ca() / "permissions_ca.pem").string(); }
  std::string permissions_ca_key() const { return (ca() / "permissions_ca_key.pem").string(); }
  std::string crl() const { return (ca() / "identity_crl.pem").string(); }
  std::string revoked() const { return (ca() / "revoked.txt").string(); }
  std::string governance_xml() const { return (dir / "governance.xml").string(); }
  std::string governance() const { return (dir / "governance.p7s").string(); }
  fs::path role(const std::string& r) const { return dir / r; }
  std::string cert(const std::string& r) const { return (role(r) / "identity.pem").string(); }
  std::string key(const std::string& r) const { return (role(r) / "identity_key.pem").string(); }
  std::string perm_xml(const std::string& r) const {
    return (role(r) / "permissions.xml").string();
  }
  std::string perm(const std::string& r) const { return (role(r) / "permissions.p7s").string(); }
};

std::string serial_hex(X509* cert) {
  Own<BIGNUM> bn(ASN1_INTEGER_to_BN(X509_get0_serialNumber(cert), nullptr));
  char* hex = BN_bn2hex(bn.get());
  std::string s(hex);
  OPENSSL_free(hex);
  return s;
}

/// The CRL of every serial in `serials_hex`, signed by the identity CA, valid as long as it.
std::string make_crl(const std::vector<std::string>& serials_hex, X509* ca, EVP_PKEY* ca_key) {
  Own<X509_CRL> crl(X509_CRL_new());
  X509_CRL_set_version(crl.get(), 1);
  X509_CRL_set_issuer_name(crl.get(), X509_get_subject_name(ca));
  Own<ASN1_TIME> now(ASN1_TIME_new());
  X509_gmtime_adj(now.get(), -60);
  X509_CRL_set1_lastUpdate(crl.get(), now.get());
  // Fast DDS checks CRLs (X509_V_FLAG_CRL_CHECK) once one is given: an expired CRL would fail
  // every identity, so it lasts as long as the CA.
  X509_CRL_set1_nextUpdate(crl.get(), X509_get0_notAfter(ca));
  for (const auto& hex : serials_hex) {
    BIGNUM* raw = nullptr;
    BN_hex2bn(&raw, hex.c_str());
    Own<BIGNUM> bn(raw);
    X509_REVOKED* r = X509_REVOKED_new();
    Own<ASN1_INTEGER> serial(BN_to_ASN1_INTEGER(bn.get(), nullptr));
    X509_REVOKED_set_serialNumber(r, serial.get());
    X509_REVOKED_set_revocationDate(r, now.get());
    X509_CRL_add0_revoked(crl.get(), r);
  }
  X509_CRL_sort(crl.get());
  if (!X509_CRL_sign(crl.get(), ca_key, EVP_sha256())) fail("cannot sign the identity CRL");
  Own<BIO> out(BIO_new(BIO_s_mem()));
  PEM_write_bio_X509_CRL(out.get(), crl.get());
  return bio_text(out.get());
}

/// Verifies `cert` against the CA file (and the CRL file, if any) as PKI-DH does.
util::Status verify_cert(X509* cert, const std::string& cert_path, const std::string& ca_path,
                         const std::string& crl_path) {
  Own<X509_STORE> store(X509_STORE_new());
  Own<X509> ca;
  try {
    ca = load_cert(ca_path);
  } catch (const SecurityError& e) {
    return util::Status::error(e.what());
  }
  X509_STORE_add_cert(store.get(), ca.get());
  unsigned long flags = 0;
  if (!crl_path.empty()) {
    Own<BIO> bio(BIO_new_file(crl_path.c_str(), "r"));
    X509_CRL* crl = bio ? PEM_read_bio_X509_CRL(bio.get(), nullptr, nullptr, nullptr) : nullptr;
    if (crl == nullptr) return util::Status::error(crl_path + " is not a PEM CRL");
    X509_STORE_add_crl(store.get(), crl);
    X509_CRL_free(crl);
    flags = X509_V_FLAG_CRL_CHECK;
  }
  Own<X509_STORE_CTX> ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), store.get(), cert, nullptr);
  X509_STORE_CTX_set_flags(ctx.get(), flags);
  if (X509_verify_cert(ctx.get()) != 1) {
    const int err = X509_STORE_CTX_get_error(ctx.get());
    ERR_clear_error();
    return util::Status::error(cert_path + ": " + X509_verify_cert_error_string(err) +
                               " (against " + ca_path + ")");
  }
  return {};
}

/// An S/MIME file signed by the CA in `ca_path`, verified as Fast DDS does (PKCS7_TEXT).
util::Status verify_smime(const std::string& path, const std::string& ca_path) {
  Own<BIO> in(BIO_new_file(path.c_str(), "r"));
  if (!in) return util::Status::error("cannot read " + path);
  BIO* content = nullptr;
  Own<PKCS7> p7(SMIME_read_PKCS7(in.get(), &content));
  Own<BIO> content_owned(content);
  if (!p7) {
    ERR_clear_error();
    return util::Status::error(path + " is not an S/MIME signed document");
  }
  Own<X509_STORE> store(X509_STORE_new());
  Own<X509> ca;
  try {
    ca = load_cert(ca_path);
  } catch (const SecurityError& e) {
    return util::Status::error(e.what());
  }
  X509_STORE_add_cert(store.get(), ca.get());
  Own<BIO> out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1) {
    const std::string why = ssl_errors();
    return util::Status::error(path + ": signature does not verify against " + ca_path + " (" +
                               why + ")");
  }
  return {};
}

/// The <validity> of a signed permissions file, parsed back ("" if absent).
std::string between(const std::string& text, const std::string& open, const std::string& close) {
  const auto a = text.find(open);
  if (a == std::string::npos) return {};
  const auto b = text.find(close, a + open.size());
  return b == std::string::npos ? std::string() : text.substr(a + open.size(), b - a - open.size());
}

bool is_role(const std::string& r) {
  const auto& all = roles();
  return std::find(all.begin(), all.end(), r) != all.end();
}

}  // namespace

const std::vector<std::string>& roles() {
  static const std::vector<std::string> r{"tracker", "controller", "task",  "logger", "session",
                                          "monitor", "sim",        "mocap", "clock"};
  return r;
}

const std::vector<std::string>& all_topics() {
  static const std::vector<std::string> t{
      kTrackerPose,     kTrunkAngle,    kTrackerCommand, kElbowCommand, kElbowState,
      kControllerState, kParameters,    kHeartbeat,      kMocapFrame,   kTaskCommand,
      kTaskState,       kSessionEvents, kTimeRequest,    kTimeResponse, kClockOffset};
  return t;
}

const std::map<std::string, Grant>& grants() {
  // From the readers and writers the services create (services/*/main.cpp, services/ceac/*,
  // common/dds/monitor.cpp, services/logger: every topic). Every service publishes its
  // heartbeat; `ceac session` is a tool and publishes no heartbeat. `ceac monitor` writes
  // only clock probe requests (it measures each host's offset itself), which move nothing.
  static const std::map<std::string, Grant> g{
      {"tracker", {{kTrackerPose, kTrunkAngle, kHeartbeat}, {kTrackerCommand}}},
      {"controller",
       {{kElbowCommand, kElbowState, kControllerState, kHeartbeat},
        {kTrunkAngle, kParameters, kHeartbeat}}},  // heartbeats: a second controller
      {"task", {{kTaskState, kHeartbeat}, {kMocapFrame, kTaskCommand}}},
      {"logger", {{kHeartbeat}, all_topics()}},
      // The operator: `ceac session` (parameters, task commands, session events) and the
      // operator tools (`calibrate` writes TrackerCommand and reads the trunk angle it yields).
      {"session",
       {{kParameters, kTaskCommand, kSessionEvents, kTrackerCommand},
        {kTaskState, kControllerState, kHeartbeat, kTrunkAngle, kTrackerPose}}},
      {"monitor", {{kTimeRequest}, all_topics()}},
      {"sim", {{kMocapFrame, kHeartbeat}, {kTaskCommand, kTaskState, kElbowState, kSessionEvents}}},
      {"mocap", {{kMocapFrame, kHeartbeat}, {}}},
      // ceac-clock on every host: answers probes; the reference host's also probes every host
      // and publishes the offsets (services/clock).
      {"clock",
       {{kTimeRequest, kTimeResponse, kClockOffset, kHeartbeat}, {kTimeRequest, kTimeResponse}}},
  };
  return g;
}

std::string role_of_participant(const std::string& name) {
  const std::string prefix = "ceac-";
  const std::string r = name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : name;
  return is_role(r) ? r : std::string();
}

std::string governance_xml(int domain_min, int domain_max) {
  std::ostringstream x;
  x << R"(<?xml version="1.0" encoding="utf-8"?>
<!-- CEAC lab governance (docs/security.md). Generated by `ceac security init`; signed by the
     permissions CA into governance.p7s, which is the file participants load. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>)"
    << domain_min << "</min><max>" << domain_max << R"(</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
  return x.str();
}

std::string permissions_xml(const std::string& role, const std::string& subject,
                            const std::string& not_before, const std::string& not_after,
                            int domain_min, int domain_max) {
  const auto it = grants().find(role);
  if (it == grants().end()) throw SecurityError("no grant for role '" + role + "'");
  const Grant& g = it->second;
  std::ostringstream x;
  const std::string domains = "<domains><id_range><min>" + std::to_string(domain_min) +
                              "</min><max>" + std::to_string(domain_max) +
                              "</max></id_range></domains>";
  auto topics = [&](const char* tag, const std::vector<std::string>& list) {
    if (list.empty()) return;
    x << "        <" << tag << "><topics>";
    for (const auto& t : list) x << "<topic>" << t << "</topic>";
    x << "</topics></" << tag << ">\n";
  };
  x << R"(<?xml version="1.0" encoding="utf-8"?>
<!-- CEAC lab permissions of role ')"
    << role << R"(' (docs/security.md). Generated by `ceac security init`; signed by the
     permissions CA into permissions.p7s. Times are UTC. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")"
    << role << R"(">
      <subject_name>)"
    << xml_escape(subject) << R"(</subject_name>
      <validity><not_before>)"
    << not_before << "</not_before><not_after>" << not_after << R"(</not_after></validity>
      <allow_rule>
        )"
    << domains << "\n";
  topics("publish", g.publish);
  topics("subscribe", g.subscribe);
  x << R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
  return x.str();
}

std::string subject_of(const std::string& certificate_pem_file) {
  Own<X509> cert = load_cert(certificate_pem_file);
  Own<BIO> out(BIO_new(BIO_s_mem()));
  // Exactly how PKI-DH prints the subject it matches grants against.
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert.get()), 0,
                     XN_FLAG_RFC2253 & ~ASN1_STRFLGS_ESC_MSB);
  return bio_text(out.get());
}

std::string sign_document(const std::string& text, const std::string& ca_certificate_file,
                          const std::string& ca_key_file) {
  Own<X509> ca = load_cert(ca_certificate_file);
  Own<EVP_PKEY> key = load_key(ca_key_file);
  return smime_sign(text, ca.get(), key.get(), "document");
}

RoleFiles role_files(const std::string& dir, const std::string& role) {
  const Paths p{fs::absolute(dir)};
  RoleFiles f;
  f.identity_ca = p.identity_ca();
  f.identity_certificate = p.cert(role);
  f.private_key = p.key(role);
  f.permissions_ca = p.permissions_ca();
  f.governance = p.governance();
  f.permissions = p.perm(role);
  if (fs::exists(p.crl())) f.identity_crl = p.crl();
  return f;
}

util::Status check_role(const std::string& dir, const std::string& role) {
  if (!is_role(role))
    return util::Status::error("'" + role +
                               "' is no security role (one of tracker, controller, "
                               "task, logger, session, monitor, sim, mocap)");
  if (!fs::is_directory(dir)) return util::Status::error("security directory " + dir + " missing");
  const RoleFiles f = role_files(dir, role);
  for (const auto* path : {&f.identity_ca, &f.identity_certificate, &f.private_key,
                           &f.permissions_ca, &f.governance, &f.permissions}) {
    std::ifstream probe(*path);
    if (!probe) return util::Status::error("security file " + *path + " missing or unreadable");
  }
  try {
    Own<X509> cert = load_cert(f.identity_certificate);
    Own<EVP_PKEY> key = load_key(f.private_key);
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      ERR_clear_error();
      return util::Status::error(f.private_key + " is not the key of " + f.identity_certificate);
    }
    if (auto s = verify_cert(cert.get(), f.identity_certificate, f.identity_ca, f.identity_crl);
        !s.ok())
      return s;
    load_cert(f.permissions_ca);
  } catch (const SecurityError& e) {
    return util::Status::error(e.what());
  }
  if (auto s = verify_smime(f.governance, f.permissions_ca); !s.ok()) return s;
  if (auto s = verify_smime(f.permissions, f.permissions_ca); !s.ok()) return s;
  // The grant must be valid now and name this certificate (else Fast DDS refuses the
  // participant with a message that does not say which file is stale).
  std::string text;
  try {
    text = read_text(f.permissions);
  } catch (const SecurityError& e) {
    return util::Status::error(e.what());
  }
  const std::string now = utc_stamp(std::time(nullptr));
  const std::string not_before = between(text, "<not_before>", "</not_before>");
  const std::string not_after = between(text, "<not_after>", "</not_after>");
  if (not_after.empty() || now > not_after)
    return util::Status::error(f.permissions + ": permissions expired on " + not_after +
                               " UTC (re-issue: ceac security init --reissue-permissions)");
  if (now < not_before)
    return util::Status::error(f.permissions + ": permissions valid only from " + not_before +
                               " UTC");
  const std::string subject = subject_of(f.identity_certificate);
  if (between(text, "<subject_name>", "</subject_name>") != xml_escape(subject))
    return util::Status::error(f.permissions + ": grant is not for " + subject + " (" +
                               f.identity_certificate + ")");
  return {};
}

InitReport init(const InitOptions& o) {
  if (o.dir.empty()) throw SecurityError("no security directory given");
  if (o.days <= 0) throw SecurityError("--days must be positive");
  for (const auto& r : o.revoke)
    if (!is_role(r)) throw SecurityError("cannot revoke '" + r + "': no such role");
  const int perm_days = o.permissions_days > 0 ? o.permissions_days : o.days;
  const Paths p{fs::absolute(o.dir)};
  InitReport report;
  std::error_code ec;
  fs::create_directories(p.ca(), ec);
  if (ec) throw SecurityError("cannot create " + p.ca().string() + ": " + ec.message());
  ::chmod(p.ca().c_str(), 0700);

  // The two CAs: identities and permissions are signed by different keys, so that the key that
  // admits a host is not also the one that decides what it may do (docs/security.md).
  auto ensure_ca = [&](const std::string& cert_path, const std::string& key_path,
                       const std::string& cn) -> std::pair<Own<X509>, Own<EVP_PKEY>> {
    if (fs::exists(cert_path) != fs::exists(key_path))
      throw SecurityError("only one of " + cert_path + " and " + key_path +
                          " exists: restore the other or remove both");
    if (fs::exists(cert_path)) return {load_cert(cert_path), load_key(key_path)};
    Own<EVP_PKEY> key = new_key();
    Own<X509> cert = make_cert(key.get(), o.organisation, cn, o.days * 10, nullptr, nullptr);
    write_key(key_path, key.get());
    write_cert(cert_path, cert.get());
    report.written.push_back(cert_path);
    report.written.push_back(key_path);
    return {std::move(cert), std::move(key)};
  };
  auto [id_ca, id_ca_key] =
      ensure_ca(p.identity_ca(), p.identity_ca_key(), o.organisation + " identity CA");
  auto [perm_ca, perm_ca_key] =
      ensure_ca(p.permissions_ca(), p.permissions_ca_key(), o.organisation + " permissions CA");

  // Revocation: the old certificate's serial goes into the CRL, the role gets a new identity.
  if (!o.revoke.empty()) {
    std::vector<std::string> serials;
    if (fs::exists(p.revoked())) {
      std::istringstream in(read_text(p.revoked()));
      for (std::string line; std::getline(in, line);)
        if (!line.empty()) serials.push_back(line.substr(0, line.find(' ')));
    }
    std::string log = fs::exists(p.revoked()) ? read_text(p.revoked()) : std::string();
    for (const auto& r : o.revoke) {
      if (!fs::exists(p.cert(r))) continue;
      Own<X509> old = load_cert(p.cert(r));
      serials.push_back(serial_hex(old.get()));
      log += serials.back() + " " + r + " " + utc_stamp(std::time(nullptr)) + "\n";
      fs::remove(p.cert(r));
      fs::remove(p.key(r));
    }
    write_text(p.revoked(), log);
    write_text(p.crl(), make_crl(serials, id_ca.get(), id_ca_key.get()));
    report.written.push_back(p.crl());
  }

  const std::time_t now = std::time(nullptr);
  const std::string not_before = utc_stamp(now - 60);
  const std::string not_after = utc_stamp(now + static_cast<std::time_t>(perm_days) * 86400);
  if (o.reissue_permissions || !fs::exists(p.governance())) {
    const std::string xml = governance_xml(o.domain_min, o.domain_max);
    write_text(p.governance_xml(), xml);
    write_text(p.governance(), smime_sign(xml, perm_ca.get(), perm_ca_key.get(), "governance"));
    report.written.push_back(p.governance());
  }
  for (const auto& role : roles()) {
    fs::create_directories(p.role(role), ec);
    if (ec) throw SecurityError("cannot create " + p.role(role).string() + ": " + ec.message());
    const bool new_identity = !fs::exists(p.cert(role));
    if (new_identity) {
      if (fs::exists(p.key(role)))
        throw SecurityError(p.key(role) + " exists without " + p.cert(role) +
                            ": remove it or restore the certificate");
      Own<EVP_PKEY> key = new_key();
      Own<X509> cert =
          make_cert(key.get(), o.organisation, role, o.days, id_ca.get(), id_ca_key.get());
      write_key(p.key(role), key.get());
      write_cert(p.cert(role), cert.get());
      report.written.push_back(p.cert(role));
    }
    if (new_identity || o.reissue_permissions || !fs::exists(p.perm(role))) {
      const std::string xml = permissions_xml(role, subject_of(p.cert(role)), not_before, not_after,
                                              o.domain_min, o.domain_max);
      write_text(p.perm_xml(role), xml);
      write_text(p.perm(role),
                 smime_sign(xml, perm_ca.get(), perm_ca_key.get(), "permissions of " + role));
      report.written.push_back(p.perm(role));
    }
  }
  return report;
}

}  // namespace ceac::security
