// The secured loop as real processes: ceac-tracker feeding ceac-controller, both with the lab's
// identities (`--security DIR`). Granted participants drive it (parameters from the operator
// reach the controller, task commands reach a secured reader); a participant without
// certificates, one with a certificate from another CA and one with a valid identity but no
// grant cannot change the parameters, inject a trunk source or start a trial.
#include <cmath>
#include <filesystem>
#include <optional>

#include "../integration/loop_fixture.hpp"
#include "security/lab_security.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;
namespace sec = ceac::security;
namespace fs = std::filesystem;

namespace {

/// The lab, a rogue lab (its own CAs), and a forged set: the lab's real monitor identity with
/// grants of the operator signed by the rogue permissions CA. Made once for the executable.
struct Labs {
  TempDir root;
  std::string lab = root.file("lab"), rogue = root.file("rogue"), forged = root.file("forged");
  Labs() {
    sec::InitOptions o;
    o.days = 2;
    o.dir = lab;
    sec::init(o);
    o.dir = rogue;
    sec::init(o);
    fs::create_directories(forged + "/ca");
    fs::create_directories(forged + "/monitor");
    fs::copy_file(lab + "/ca/identity_ca.pem", forged + "/ca/identity_ca.pem");
    fs::copy_file(rogue + "/ca/permissions_ca.pem", forged + "/ca/permissions_ca.pem");
    fs::copy_file(rogue + "/governance.p7s", forged + "/governance.p7s");
    fs::copy_file(lab + "/monitor/identity.pem", forged + "/monitor/identity.pem");
    fs::copy_file(lab + "/monitor/identity_key.pem", forged + "/monitor/identity_key.pem");
    // Each attacker holds the operator's grant widened to publishing every topic, signed by the
    // rogue permissions CA: what stops it is who signed, not what it asks for.
    widen(rogue + "/session/permissions.p7s", rogue + "/session/identity.pem");
    widen(forged + "/monitor/permissions.p7s", lab + "/monitor/identity.pem");
  }
  void widen(const std::string& out, const std::string& certificate) const {
    std::string xml = sec::permissions_xml("session", sec::subject_of(certificate),
                                           "2020-01-01T00:00:00", "2099-01-01T00:00:00", 0, 232);
    const std::string open = "<publish><topics>";
    xml.replace(xml.find(open), open.size(), open + "<topic>*</topic>");
    write_file(out, sec::sign_document(xml, rogue + "/ca/permissions_ca.pem",
                                       rogue + "/ca/permissions_ca_key.pem"));
  }
};

const Labs& labs() {
  static Labs l;
  return l;
}

}  // namespace

class SecureLoop : public LoopTest {
 protected:
  cdds::ParticipantOptions secured(const std::string& dir, const std::string& role) const {
    auto o = options();
    o.name = "test-" + role;
    o.security_dir = dir;
    o.security_role = role;
    return o;
  }
  std::vector<std::string> lab_args() const { return {"--security", labs().lab}; }
};

TEST_F(SecureLoop, OnlyGrantedParticipantsReachTheLoop) {
  const Labs& l = labs();
  auto controller = start_controller(lab_args());
  auto tracker_args = lab_args();
  tracker_args.insert(tracker_args.end(), {"--sim", "--profile", "still"});
  auto tracker = start_tracker(tracker_args);

  // A secured reader of every topic (the logger's grant) and the operator (session's grant).
  cdds::Participant observer(secured(l.lab, "logger"));
  Collector<cdds::ControllerStateTopic> states(observer);
  Collector<cdds::ElbowCommandTopic> commands(observer);
  Collector<cdds::TrunkAngleTopic> angles(observer);
  Collector<cdds::ControllerParametersTopic> params_seen(observer);
  Collector<cdds::TaskCommandTopic> tasks_seen(observer);
  cdds::Participant operator_(secured(l.lab, "session"));
  cdds::Writer<cdds::ControllerParametersTopic> params(operator_);
  cdds::Writer<cdds::TaskCommandTopic> tasks(operator_);

  // The secured loop works: trunk angles in, elbow commands and state out, all encrypted.
  ASSERT_TRUE(eventually(
      [&] { return angles.size() > 10 && commands.size() > 10 && states.size() > 10; }, 20s))
      << logs();
  auto last_state = [&] { return states.all().back(); };
  ASSERT_TRUE(eventually([&] { return params.matched() > 0 && tasks.matched() > 0; }, 10s));

  ceac::msg::ControllerParameters good;
  good.request_id(42);
  good.mode("ceac");
  good.deadzone_deg(1.5);
  good.cutoff_hz(0.2);
  good.gain_per_s(2.0);
  params.write(good);
  ASSERT_TRUE(eventually(
      [&] {
        const auto s = last_state();
        return s.parameters_request_id() == 42 && s.parameters_accepted();
      },
      10s))
      << logs();
  ceac::msg::TaskCommand start;
  start.request_id(7);
  start.action("start");
  start.trial_id("t1");
  tasks.write(start);
  ASSERT_TRUE(eventually([&] { return tasks_seen.size() == 1; }, 10s));

  struct Attacker {
    std::string what;
    cdds::ParticipantOptions options;
  };
  auto plain = options();
  plain.name = "ceac-session";  // pretends to be the operator
  const std::vector<Attacker> attackers{
      {"no certificates", plain},
      {"a certificate from another CA", secured(l.rogue, "session")},
      {"a valid identity with grants it signed itself", secured(l.forged, "monitor")},
  };
  for (const auto& a : attackers) {
    SCOPED_TRACE(a.what);
    cdds::Participant p(a.options);
    cdds::Writer<cdds::ControllerParametersTopic> rogue_params(p);
    cdds::Writer<cdds::TrunkAngleTopic> rogue_trunk(p);
    cdds::Writer<cdds::TaskCommandTopic> rogue_tasks(p);
    ceac::msg::ControllerParameters bad = good;
    bad.request_id(666);
    bad.mode("locked");
    bad.gain_per_s(1000.0);
    ceac::msg::TrunkAngle lean;
    lean.source_id("ceac-tracker");
    lean.valid(true);
    lean.phi_deg(60.0);
    lean.calibration_id(1);
    ceac::msg::TaskCommand rogue_start = start;
    rogue_start.request_id(666);
    rogue_start.trial_id("rogue");
    // 2 s of writing (discovery and, for the secured ones, the handshake get their chance).
    const auto end = std::chrono::steady_clock::now() + 2s;
    for (uint64_t i = 1; std::chrono::steady_clock::now() < end; ++i) {
      lean.sequence_number(1'000'000 + i);
      lean.device_time_s(1e6 + i * 0.01);
      rogue_trunk.write(lean);
      if (i % 20 == 0) {
        rogue_params.write(bad);
        rogue_tasks.write(rogue_start);
      }
      std::this_thread::sleep_for(10ms);
    }
    EXPECT_EQ(rogue_params.matched(), 0);
    EXPECT_EQ(rogue_trunk.matched(), 0);
    EXPECT_EQ(rogue_tasks.matched(), 0);
    for (const auto& s : params_seen.all()) EXPECT_NE(s.request_id(), 666u);
    for (const auto& s : tasks_seen.all()) EXPECT_NE(s.request_id(), 666u);
    for (const auto& s : angles.all()) EXPECT_LT(std::fabs(s.phi_deg()), 20.0);
    const auto s = last_state();
    EXPECT_EQ(s.parameters_request_id(), 42u);
    EXPECT_EQ(s.mode(), "ceac");
    EXPECT_DOUBLE_EQ(s.gain_per_s(), 2.0);
    EXPECT_LT(std::fabs(s.phi_deg()), 20.0);
  }
  EXPECT_TRUE(controller->running());
  EXPECT_TRUE(tracker->running());
}

TEST_F(SecureLoop, ValidIdentityWithoutGrantCannotCreateTheWriter) {
  // The monitor's own, genuine grant: subscribe only. Its participant refuses the writers
  // locally (the controller would refuse them too: their grant is sent and checked on match).
  cdds::Participant monitor(secured(labs().lab, "monitor"));
  EXPECT_THROW(cdds::Writer<cdds::ControllerParametersTopic>{monitor}, cdds::DdsError);
  EXPECT_THROW(cdds::Writer<cdds::TrunkAngleTopic>{monitor}, cdds::DdsError);
  EXPECT_THROW(cdds::Writer<cdds::TaskCommandTopic>{monitor}, cdds::DdsError);
  EXPECT_NO_THROW(Collector<cdds::ControllerStateTopic>{monitor});
  // The tracker's grant does not include the controller's topics either.
  cdds::Participant tracker(secured(labs().lab, "tracker"));
  EXPECT_THROW(cdds::Writer<cdds::ElbowCommandTopic>{tracker}, cdds::DdsError);
}

TEST_F(SecureLoop, ServiceWithMissingSecurityFileExitsNamingIt) {
  // A copy of the lab without the controller's signed permissions.
  const std::string dir = dir_.file("broken");
  fs::copy(labs().lab, dir, fs::copy_options::recursive);
  fs::remove(dir + "/controller/permissions.p7s");
  auto controller = start_controller({"--security", dir});
  EXPECT_NE(controller->wait(10000ms), 0);
  EXPECT_NE(read_file(dir_.file("controller.log")).find(dir + "/controller/permissions.p7s"),
            std::string::npos)
      << logs();
}

TEST_F(SecureLoop, LaunchSecuresEveryProcessOfTheLabProfile) {
  // deploy/sim.yaml (the loop on the shipped sim.xml profile), secured by `ceac launch
  // --security`: a secured reader gets the elbow commands, an unsecured one nothing.
  cdds::Participant monitor(secured(labs().lab, "monitor"));
  Collector<cdds::ElbowCommandTopic> secured_commands(monitor);
  auto plain_options = options();
  plain_options.name = "ceac-monitor";
  cdds::Participant plain(plain_options);
  Collector<cdds::ElbowCommandTopic> plain_commands(plain);
  CommandResult launch{-1, {}};
  std::thread runner([&] {
    launch = run("cd " + source("") + " && " + bin("ceac") + " launch deploy/sim.yaml --security " +
                 labs().lab + " --domain " + domain_arg() + " --duration 8");
  });
  const bool flowing = eventually([&] { return secured_commands.size() > 20; }, 8s);
  runner.join();
  EXPECT_TRUE(flowing) << launch.output;
  EXPECT_EQ(plain_commands.size(), 0u);
  EXPECT_EQ(launch.exit_code, 0) << launch.output;
}

TEST_F(SecureLoop, RevokedIdentityIsRefusedByPeersWithTheCrl) {
  // The operator's identity is revoked; a host that kept a copy of the lab from before (old
  // certificate, no CRL) tries to change the controller's parameters. The controller, started
  // with the new CRL, refuses it in the handshake; the re-issued operator identity is accepted.
  const std::string lab = dir_.file("lab"), stolen = dir_.file("stolen");
  sec::InitOptions o;
  o.dir = lab;
  o.days = 2;
  sec::init(o);
  fs::copy(lab, stolen, fs::copy_options::recursive);
  o.revoke = {"session"};
  sec::init(o);
  ASSERT_FALSE(sec::role_files(lab, "session").identity_crl.empty());
  ASSERT_TRUE(sec::check_role(stolen, "session").ok());  // the thief's copy looks valid to itself

  auto controller = start_controller({"--security", lab});
  cdds::Participant observer(secured(lab, "logger"));
  Collector<cdds::ControllerStateTopic> states(observer);
  ASSERT_TRUE(eventually([&] { return states.size() > 5; }, 15s)) << logs();

  cdds::Participant thief(secured(stolen, "session"));
  cdds::Writer<cdds::ControllerParametersTopic> stolen_params(thief);
  cdds::Participant operator_(secured(lab, "session"));
  cdds::Writer<cdds::ControllerParametersTopic> params(operator_);
  ASSERT_TRUE(eventually([&] { return params.matched() > 0; }, 10s));
  ceac::msg::ControllerParameters p;
  p.request_id(666);
  p.mode("locked");
  p.deadzone_deg(1.0);
  p.cutoff_hz(0.2);
  p.gain_per_s(2.0);
  const auto end = std::chrono::steady_clock::now() + 2s;
  while (std::chrono::steady_clock::now() < end) {
    stolen_params.write(p);
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(stolen_params.matched(), 0);
  EXPECT_NE(states.all().back().parameters_request_id(), 666u);
  p.request_id(43);
  p.mode("ceac");
  params.write(p);
  EXPECT_TRUE(eventually([&] { return states.all().back().parameters_request_id() == 43u; }, 10s))
      << logs();
}
