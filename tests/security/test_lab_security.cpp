// `ceac security init`'s library in-process: the files it writes verify as Fast DDS verifies
// them, the role table is least-privilege and agrees with common/dds/topics.hpp, re-runs keep
// identities, --reissue-permissions re-signs, --revoke puts the old identity in the CRL.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>

#include "dds/topics.hpp"
#include "security/lab_security.hpp"
#include "support.hpp"

namespace sec = ceac::security;
using ceac::test::read_file;
using ceac::test::TempDir;
using ceac::test::write_file;

namespace {

bool has(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

std::vector<std::string> publishers_of(const std::string& topic) {
  std::vector<std::string> out;
  for (const auto& [role, g] : sec::grants())
    if (has(g.publish, topic)) out.push_back(role);
  return out;
}

sec::InitOptions lab(const TempDir& d, const std::string& sub = "lab") {
  sec::InitOptions o;
  o.dir = d.file(sub);
  o.days = 30;
  return o;
}

}  // namespace

TEST(LabSecurity, TopicListIsTheCodesTable) {
  namespace cd = ceac::dds;
  const std::vector<std::string> code{cd::TrackerPoseTopic::name,
                                      cd::TrunkAngleTopic::name,
                                      cd::TrackerCommandTopic::name,
                                      cd::ElbowCommandTopic::name,
                                      cd::ElbowStateTopic::name,
                                      cd::ControllerStateTopic::name,
                                      cd::ControllerParametersTopic::name,
                                      cd::HeartbeatTopic::name,
                                      cd::MocapFrameTopic::name,
                                      cd::TaskCommandTopic::name,
                                      cd::TaskStateTopic::name,
                                      cd::SessionEventTopic::name,
                                      cd::TimeRequestTopic::name,
                                      cd::TimeResponseTopic::name,
                                      cd::ClockOffsetTopic::name};
  EXPECT_EQ(sec::all_topics(), code);
  for (const auto& [role, g] : sec::grants())
    for (const auto* list : {&g.publish, &g.subscribe})
      for (const auto& t : *list) EXPECT_TRUE(has(code, t)) << role << ": " << t;
}

TEST(LabSecurity, GrantsAreLeastPrivilege) {
  using V = std::vector<std::string>;
  EXPECT_EQ(publishers_of("ceac/elbow/command"), V{"controller"});
  EXPECT_EQ(publishers_of("ceac/elbow/state"), V{"controller"});
  EXPECT_EQ(publishers_of("ceac/controller/state"), V{"controller"});
  EXPECT_EQ(publishers_of("ceac/trunk/angle"), V{"tracker"});
  EXPECT_EQ(publishers_of("ceac/tracker/pose"), V{"tracker"});
  EXPECT_EQ(publishers_of("ceac/controller/parameters"), V{"session"});
  EXPECT_EQ(publishers_of("ceac/task/command"), V{"session"});
  EXPECT_EQ(publishers_of("ceac/session/events"), V{"session"});
  // The monitor writes nothing that moves anything: only clock probe requests.
  EXPECT_EQ(sec::grants().at("monitor").publish, V{"ceac/clock/request"});
  EXPECT_EQ(publishers_of("ceac/clock/offset"), V{"clock"});
  EXPECT_EQ(publishers_of("ceac/clock/response"), V{"clock"});
  EXPECT_EQ(sec::grants().at("logger").publish, V{"ceac/health/heartbeat"});
  for (const char* service : {"tracker", "controller", "task", "logger", "sim", "mocap", "clock"})
    EXPECT_TRUE(has(sec::grants().at(service).publish, "ceac/health/heartbeat")) << service;
  // The controller reads heartbeats to notice a second controller (docs/control.md).
  EXPECT_TRUE(has(sec::grants().at("controller").subscribe, "ceac/health/heartbeat"));
  EXPECT_EQ(sec::grants().size(), sec::roles().size());
}

TEST(LabSecurity, RoleOfParticipantName) {
  EXPECT_EQ(sec::role_of_participant("ceac-controller"), "controller");
  EXPECT_EQ(sec::role_of_participant("ceac-session"), "session");
  EXPECT_EQ(sec::role_of_participant("monitor"), "monitor");
  EXPECT_EQ(sec::role_of_participant("ceac-bench"), "");
  EXPECT_EQ(sec::role_of_participant("RTPSParticipant"), "");
}

TEST(LabSecurity, InitWritesVerifiedFilesForEveryRole) {
  TempDir d;
  const auto o = lab(d);
  const auto report = sec::init(o);
  EXPECT_FALSE(report.written.empty());
  for (const auto& role : sec::roles()) {
    EXPECT_TRUE(sec::check_role(o.dir, role).ok())
        << role << ": " << sec::check_role(o.dir, role).message();
    EXPECT_EQ(sec::subject_of(sec::role_files(o.dir, role).identity_certificate),
              "CN=" + role + ",O=CEAC lab");
    struct stat st {};
    ASSERT_EQ(stat(sec::role_files(o.dir, role).private_key.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0077, 0u) << "private key readable by others: " << role;
  }
  // The signed files are clear-signed S/MIME of the XML (what `openssl smime -sign -text` makes).
  const std::string p7 = read_file(sec::role_files(o.dir, "controller").permissions);
  EXPECT_NE(p7.find("multipart/signed"), std::string::npos);
  EXPECT_NE(p7.find("<topic>ceac/elbow/command</topic>"), std::string::npos);
  const std::string gov = read_file(o.dir + "/governance.p7s");
  EXPECT_NE(gov.find("<allow_unauthenticated_participants>false"), std::string::npos);
  EXPECT_NE(gov.find("<enable_join_access_control>true"), std::string::npos);
  EXPECT_TRUE(sec::role_files(o.dir, "controller").identity_crl.empty());
}

TEST(LabSecurity, RerunKeepsIdentitiesReissueResignsPermissions) {
  TempDir d;
  const auto o = lab(d);
  sec::init(o);
  const auto f = sec::role_files(o.dir, "tracker");
  const std::string cert = read_file(f.identity_certificate);
  const std::string perm = read_file(f.permissions);
  EXPECT_TRUE(sec::init(o).written.empty());
  EXPECT_EQ(read_file(f.permissions), perm);
  auto again = o;
  again.reissue_permissions = true;
  again.permissions_days = 7;
  const auto report = sec::init(again);
  EXPECT_TRUE(std::find(report.written.begin(), report.written.end(), f.permissions) !=
              report.written.end());
  EXPECT_EQ(read_file(f.identity_certificate), cert);
  EXPECT_NE(read_file(f.permissions), perm);
  EXPECT_TRUE(sec::check_role(o.dir, "tracker").ok());
}

TEST(LabSecurity, CheckNamesTheBadFile) {
  TempDir d;
  const auto o = lab(d);
  sec::init(o);
  const auto f = sec::role_files(o.dir, "controller");
  // A grant edited after signing: the signature no longer verifies.
  std::string p7 = read_file(f.permissions);
  const auto at = p7.find("<default>DENY</default>");
  ASSERT_NE(at, std::string::npos);
  p7.replace(at, 23, "<default>ALLOW</default>");
  write_file(f.permissions, p7);
  auto s = sec::check_role(o.dir, "controller");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(f.permissions), std::string::npos) << s.message();
  // A missing key.
  std::filesystem::remove(sec::role_files(o.dir, "tracker").private_key);
  s = sec::check_role(o.dir, "tracker");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("identity_key.pem"), std::string::npos) << s.message();
  EXPECT_FALSE(sec::check_role(o.dir, "nobody").ok());
  EXPECT_FALSE(sec::check_role(d.file("absent"), "tracker").ok());
}

TEST(LabSecurity, IdentityFromAnotherCaIsRefused) {
  TempDir d;
  const auto a = lab(d, "a"), b = lab(d, "b");
  sec::init(a);
  sec::init(b);
  // Lab b's session identity and key dropped into lab a.
  const auto fa = sec::role_files(a.dir, "session"), fb = sec::role_files(b.dir, "session");
  std::filesystem::copy_file(fb.identity_certificate, fa.identity_certificate,
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(fb.private_key, fa.private_key,
                             std::filesystem::copy_options::overwrite_existing);
  const auto s = sec::check_role(a.dir, "session");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(fa.identity_certificate), std::string::npos) << s.message();
}

TEST(LabSecurity, RevokeListsTheOldIdentityAndIssuesANewOne) {
  TempDir d;
  auto o = lab(d);
  sec::init(o);
  const auto f = sec::role_files(o.dir, "mocap");
  const std::string old_cert = read_file(f.identity_certificate);
  const std::string old_key = read_file(f.private_key);
  o.revoke = {"mocap"};
  sec::init(o);
  const auto g = sec::role_files(o.dir, "mocap");
  ASSERT_FALSE(g.identity_crl.empty());
  EXPECT_NE(read_file(g.identity_certificate), old_cert);
  EXPECT_TRUE(sec::check_role(o.dir, "mocap").ok()) << sec::check_role(o.dir, "mocap").message();
  EXPECT_TRUE(sec::check_role(o.dir, "tracker").ok());
  // The stolen (old) identity no longer verifies against the CA + CRL.
  write_file(g.identity_certificate, old_cert);
  write_file(g.private_key, old_key);
  const auto s = sec::check_role(o.dir, "mocap");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("revoked"), std::string::npos) << s.message();
}
