// The protocol library: the shipped protocols' expansion, the arm-order alternation, validation
// errors naming key and reason, and the session directory's create / resume / progress.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include "protocol/protocol.hpp"
#include "protocol/session_store.hpp"
#include "support.hpp"

namespace proto = ceac::protocol;
using ceac::test::source;

namespace {
proto::Protocol paper() { return proto::load_protocol(source("deploy/protocols/paper.yaml")); }

const char* kTiny = R"(name: tiny
arms: {order: fixed, first: [prosthesis, natural]}
drawing:
  sizes:
    - {size: small, path: experiment/paths/experimental_small.csv}
  speeds: [FAST]
  repetitions: 2
reaching:
  recorded: {layout: experiment/layouts/reaching_main.csv, rounds: 1}
)";

// The error text of parsing `yaml`, "" if it parses.
std::string error_of(const std::string& yaml) {
  try {
    proto::parse_protocol(yaml, "bad.yaml", source(""));
  } catch (const proto::ProtocolError& e) {
    return e.what();
  }
  return "";
}

std::string with(const std::string& from, const std::string& to) {
  std::string s = kTiny;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}
}  // namespace

TEST(Protocol, PaperExpandsToTheStudyDesign) {
  const auto p = paper();
  EXPECT_EQ(p.prosthesis.mode, "ceac");
  EXPECT_DOUBLE_EQ(p.prosthesis.deadzone_deg, 2.0);
  EXPECT_DOUBLE_EQ(p.prosthesis.cutoff_hz, 0.1);
  EXPECT_DOUBLE_EQ(p.prosthesis.gain_per_s, 3.0);
  EXPECT_EQ(p.natural.mode, "locked");
  const auto trials = proto::expand(p, {"natural", "prosthesis"});
  std::set<std::string> ids;
  std::map<std::string, int> drawing, practice, recorded, training;
  double drawing_training_s = 0, reaching_training_s = 0;
  for (const auto& t : trials) {
    EXPECT_TRUE(ids.insert(t.id).second) << "duplicate id " << t.id;
    EXPECT_TRUE(std::filesystem::exists(t.file)) << t.file;
    if (t.block == "drawing") ++drawing[t.arm];
    if (t.block == "reaching_practice") ++practice[t.arm];
    if (t.block == "reaching") ++recorded[t.arm];
    if (t.block == "training") {
      ++training[t.arm];
      (t.task == "drawing" ? drawing_training_s : reaching_training_s) += t.duration_s;
    }
  }
  for (const std::string arm : {"natural", "prosthesis"}) {
    EXPECT_EQ(drawing[arm], 24) << arm;
    EXPECT_GE(practice[arm], 1);
    EXPECT_LE(practice[arm], 2);
    EXPECT_EQ(recorded[arm], 3);
    EXPECT_EQ(training[arm], 6);
  }
  // 10-15 min drawing and 5 min reaching practice per arm.
  EXPECT_GE(drawing_training_s / 2, 600.0);
  EXPECT_LE(drawing_training_s / 2, 900.0);
  EXPECT_DOUBLE_EQ(reaching_training_s / 2, 300.0);

  // Order inside an arm: training, then large SLOW x4, MEDIUM x4, FAST x4, small ..., reaching.
  EXPECT_EQ(trials.front().id, "natural-training-drawing-square-1");
  EXPECT_EQ(trials[6].id, "natural-drawing-large-SLOW-1");
  EXPECT_EQ(trials[9].id, "natural-drawing-large-SLOW-4");
  EXPECT_EQ(trials[10].id, "natural-drawing-large-MEDIUM-1");
  EXPECT_EQ(trials[18].id, "natural-drawing-small-SLOW-1");
  EXPECT_EQ(trials[18].path, "experiment/paths/experimental_small.csv");
  EXPECT_EQ(trials[30].block, "reaching_practice");
  EXPECT_EQ(trials[30].path, "experiment/layouts/reaching_practice.csv");
  EXPECT_EQ(trials[32].id, "natural-reaching-1");
  EXPECT_EQ(trials[32].path, "experiment/layouts/reaching_main.csv");
  EXPECT_EQ(trials[32].size, "");
  EXPECT_EQ(trials[35].arm, "prosthesis");
  EXPECT_EQ(trials.size(), 70u);
  const auto& t = trials[35 + 6 + 4 + 1];  // prosthesis large MEDIUM 2
  EXPECT_EQ(t.id, "prosthesis-drawing-large-MEDIUM-2");
  EXPECT_EQ(t.speed, "MEDIUM");
  EXPECT_EQ(t.repetition, 2);
}

TEST(Protocol, DemoIsShort) {
  const auto p = proto::load_protocol(source("deploy/protocols/demo.yaml"));
  const auto trials = proto::expand(p, proto::arm_order_for(p, "P01"));
  ASSERT_EQ(trials.size(), 6u);
  std::vector<std::string> ids;
  ids.reserve(trials.size());
  for (const auto& t : trials) ids.push_back(t.id);
  EXPECT_EQ(
      ids, (std::vector<std::string>{"natural-drawing-small-FAST-1", "natural-drawing-small-FAST-2",
                                     "natural-reaching-1", "prosthesis-drawing-small-FAST-1",
                                     "prosthesis-drawing-small-FAST-2", "prosthesis-reaching-1"}));
}

TEST(Protocol, ArmOrderAlternatesByParticipantNumber) {
  const auto p = paper();
  using V = std::vector<std::string>;
  EXPECT_EQ(proto::arm_order_for(p, "P01"), (V{"natural", "prosthesis"}));
  EXPECT_EQ(proto::arm_order_for(p, "P02"), (V{"prosthesis", "natural"}));
  EXPECT_EQ(proto::arm_order_for(p, "S-13"), (V{"natural", "prosthesis"}));
  EXPECT_EQ(proto::arm_order_for(p, "P02", {"natural", "prosthesis"}),
            (V{"natural", "prosthesis"}));
  EXPECT_THROW(proto::arm_order_for(p, "alice"), proto::ProtocolError);
  EXPECT_EQ(proto::participant_number("P007"), 7);
  EXPECT_FALSE(proto::participant_number("P").has_value());
  // Fixed: the same order for everybody.
  const auto fixed = proto::parse_protocol(kTiny, "tiny.yaml", source(""));
  EXPECT_EQ(proto::arm_order_for(fixed, "P02"), (V{"prosthesis", "natural"}));
  EXPECT_EQ(proto::arm_order_for(fixed, "alice"), (V{"prosthesis", "natural"}));
  // Ids depend on the arm, not on its position: the same trial has the same id in both orders.
  const auto a = proto::expand(fixed, {"natural", "prosthesis"});
  const auto b = proto::expand(fixed, {"prosthesis", "natural"});
  EXPECT_EQ(a[0].id, b[3].id);
  EXPECT_EQ(proto::parse_arm_order("prosthesis, natural"), (V{"prosthesis", "natural"}));
  EXPECT_THROW(proto::parse_arm_order("natural"), proto::ProtocolError);
  EXPECT_THROW(proto::parse_arm_order("natural,natural"), proto::ProtocolError);
  EXPECT_THROW(proto::parse_arm_order("natural,robot"), proto::ProtocolError);
}

TEST(Protocol, WorkloadIsOffUnlessAsked) {
  const auto off = proto::parse_protocol(kTiny, "tiny.yaml", source(""));
  EXPECT_FALSE(off.workload_tlx);
  EXPECT_FALSE(off.workload_weights);
  const auto on = proto::parse_protocol(
      std::string(kTiny) + "workload: {tlx: true, weights: true}\n", "tiny.yaml", source(""));
  EXPECT_TRUE(on.workload_tlx);
  EXPECT_TRUE(on.workload_weights);
}

TEST(Protocol, InvalidFilesNameKeyAndReason) {
  EXPECT_EQ(error_of(kTiny), "");
  struct Case {
    std::string yaml, key, reason;
  };
  const std::vector<Case> cases{
      {with("repetitions: 2", "repetitons: 2"), "drawing.repetitons", "unknown key"},
      {std::string(kTiny) + "extra: 1\n", "extra", "unknown key"},
      {with("[FAST]", "[FAST, QUICK]"), "drawing.speeds[1]", "must be one of: SLOW, MEDIUM, FAST"},
      {with("[FAST]", "[FAST, FAST]"), "drawing.speeds[1]", "listed twice"},
      {with("[FAST]", "[]"), "drawing.speeds", "must not be empty"},
      {with("repetitions: 2", "repetitions: 0"), "drawing.repetitions", "must be >= 1"},
      {with("repetitions: 2", "repetitions: two"), "drawing.repetitions", "not a valid integer"},
      {with("experimental_small.csv", "nope.csv"), "drawing.sizes[0].path", "file not found"},
      {with("size: small", "size: medium"), "drawing.sizes[0].size",
       "must be one of: large, small"},
      {with("rounds: 1", "rounds: 0"), "reaching.recorded.rounds", "must be >= 1"},
      {with("reaching_main.csv", "missing_layout.csv"), "reaching.recorded.layout",
       "file not found"},
      {with("first: [prosthesis, natural]", "first: [prosthesis]"), "arms.first", "both arms"},
      {with("order: fixed", "order: random"), "arms.order", "must be one of: alternate, fixed"},
      {with("name: tiny", "name: \"my protocol\""), "name", "non-empty word"},
      {with("name: tiny\n", ""), "name", "missing required key"},
      {std::string(kTiny) + "controller:\n  prosthesis: {mode: fast}\n",
       "controller.prosthesis.mode", "must be one of: ceac, ccc, locked"},
      {std::string(kTiny) + "controller:\n  prosthesis: {cutoff_hz: 0}\n",
       "controller.prosthesis.cutoff_hz", "must be > 0"},
      {std::string(kTiny) + "training:\n  drawing:\n    - {path: experiment/paths/square.csv}\n",
       "training.drawing[0].duration_s", "missing required key"},
      {std::string(kTiny) +
           "training:\n  drawing:\n    - {path: deploy/protocols/demo.yaml, duration_s: 5}\n",
       "training.drawing[0].path", "unreadable path"},
      // Issue 19: duplicate keys (yaml-cpp would read the first silently), unbounded counts.
      {with("repetitions: 2", "repetitions: 2\n  repetitions: 3"), "drawing.repetitions",
       "duplicate key (lines 7 and 8)"},
      {std::string(kTiny) + "name: other\n", "name", "duplicate key (lines 1 and 10)"},
      {with("repetitions: 2", "repetitions: 1000000"), "drawing.repetitions", "must be <= 100"},
      {with("rounds: 1", "rounds: 101"), "reaching.recorded.rounds", "must be <= 100"},
      {std::string(kTiny) + "trial_timeout_s: 1e9\n", "trial_timeout_s", "must be <= 3600 s"},
      // Issue 20: the NASA-TLX switch.
      {std::string(kTiny) + "workload: {tlx: yes please}\n", "workload.tlx", "boolean"},
      {std::string(kTiny) + "workload: {tlx: true, weighted: true}\n", "workload.weighted",
       "unknown key (known: tlx, weights)"},
      {std::string(kTiny) + "workload: {weights: true}\n", "workload.weights",
       "needs workload.tlx: true"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(c.yaml);
    EXPECT_NE(e.find("bad.yaml: key '" + c.key + "'"), std::string::npos) << c.key << ": " << e;
    EXPECT_NE(e.find(c.reason), std::string::npos) << c.key << ": " << e;
  }
  EXPECT_NE(error_of("name: x\n").find("no trials"), std::string::npos);
  // Training only, for no arm: zero trials.
  EXPECT_NE(error_of("name: x\ntraining:\n  arms: []\n  drawing:\n"
                     "    - {path: experiment/paths/square.csv, duration_s: 5}\n")
                .find("expands to zero trials"),
            std::string::npos);
  EXPECT_NE(error_of("name: [x\n").find("YAML syntax error"), std::string::npos);
  EXPECT_THROW(proto::load_protocol("/no/such/protocol.yaml"), proto::ProtocolError);
}

// Out-of-range reaching layouts: a target id the screen cannot show, a target out of reach.
TEST(Protocol, OutOfRangeLayoutsAreRefused) {
  ceac::test::TempDir dir;
  auto layout_error = [&](const std::string& rows) {
    ceac::test::write_file(dir.file("layout.csv"), "target,x,y,depth_m\n" + rows);
    return error_of(with("experiment/layouts/reaching_main.csv", dir.file("layout.csv")));
  };
  EXPECT_EQ(layout_error("1,0.1,0.1,0.05\n"), "");
  EXPECT_NE(layout_error("1,0.1,0.1,0.05\n12,0,0,0\n").find("target 12 out of range: ids are 1..9"),
            std::string::npos);
  EXPECT_NE(layout_error("1,2.0,0.1,0.05\n").find("target 1 out of range"), std::string::npos);
  EXPECT_NE(layout_error("1,0.1,0.1,3\n").find("reaching.recorded.layout"), std::string::npos);
}

TEST(SessionStore, CreatesResumesAndRefusesMismatches) {
  ceac::test::TempDir dir;
  const auto p = proto::parse_protocol(kTiny, "tiny.yaml", source(""));
  proto::SessionRequest req;
  req.sessions_root = dir.file("sessions");
  req.participant = "P03";
  req.stature_m = 1.78;
  req.protocol_file = "tiny.yaml";
  req.protocol_text = kTiny;
  std::vector<std::string> ids;
  {
    auto s = proto::SessionStore::open(req, p);
    EXPECT_FALSE(s.resumed());
    EXPECT_EQ(s.session_id(), "P03-tiny");
    ASSERT_EQ(s.trials().size(), 6u);
    for (const auto& t : s.trials()) ids.push_back(t.id);
    EXPECT_EQ(s.first_unfinished(), 0u);
    s.begin_attempt(ids[0]);
    s.mark(ids[0], "done", "", 4.5);
    s.begin_attempt(ids[1]);
    s.mark(ids[1], "aborted", "timeout after 20 s");
    s.begin_attempt(ids[1]);
    s.mark(ids[1], "done", "", 5.0);
    s.mark(ids[2], "skipped", "pen battery empty");
    s.begin_attempt(ids[3]);  // killed in the middle of trial 4: still pending
  }
  const std::string session_dir = dir.file("sessions/P03-tiny");
  // Nothing half-written left behind by the atomic writes.
  for (const auto& e : std::filesystem::directory_iterator(session_dir))
    EXPECT_EQ(e.path().filename().string().rfind('.', 0), std::string::npos) << e.path();
  const auto meta = nlohmann::json::parse(ceac::test::read_file(session_dir + "/session.json"));
  EXPECT_EQ(meta["participant"], "P03");
  EXPECT_DOUBLE_EQ(meta["stature_m"].get<double>(), 1.78);
  EXPECT_EQ(meta["arm_order"], (nlohmann::json{"prosthesis", "natural"}));
  EXPECT_EQ(meta["protocol"]["content"], kTiny);
  EXPECT_EQ(meta["controller"]["prosthesis"]["mode"], "ceac");
  EXPECT_EQ(meta["trials"].size(), 6u);
  EXPECT_FALSE(meta["software_version"].get<std::string>().empty());
  {
    auto s = proto::SessionStore::open(req, p);
    EXPECT_TRUE(s.resumed());
    EXPECT_EQ(s.first_unfinished(), 3u);
    EXPECT_EQ(s.progress(ids[1]).attempts, 2);
    EXPECT_EQ(s.progress(ids[1]).status, "done");
    EXPECT_DOUBLE_EQ(s.progress(ids[1]).completion_time_s, 5.0);
    EXPECT_EQ(s.progress(ids[2]).reason, "pen battery empty");
    EXPECT_EQ(s.progress(ids[3]).attempts, 1);
    EXPECT_EQ(s.progress(ids[3]).status, "pending");
    s.mark(ids[0], "redo", "operator redo");  // a redone trial is unfinished again
    EXPECT_EQ(s.first_unfinished(), 0u);
  }
  const auto progress =
      nlohmann::json::parse(ceac::test::read_file(session_dir + "/progress.json"));
  EXPECT_EQ(progress["trials"][ids[0]]["status"], "redo");
  EXPECT_EQ(progress["trials"][ids[1]]["attempts"], 2);
  EXPECT_EQ(progress["order"].size(), 6u);
  EXPECT_EQ(progress["next"], ids[0]);

  auto refused = [&](const proto::SessionRequest& r, const proto::Protocol& prot,
                     const std::string& what) {
    try {
      proto::SessionStore::open(r, prot);
      ADD_FAILURE() << "resume accepted, expected refusal on " << what;
    } catch (const proto::ProtocolError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  auto r = req;
  r.stature_m = 1.60;
  refused(r, p, "stature_m");
  r = req;
  r.arm_order = {"natural", "prosthesis"};
  refused(r, p, "arm_order");
  std::string more = kTiny;
  more.replace(more.find("repetitions: 2"), 14, "repetitions: 3");
  refused(req, proto::parse_protocol(more, "tiny.yaml", source("")), "other trials");
  // Same trial ids, other content: a speed's zone feedback, a controller parameter, a path file.
  refused(req,
          proto::parse_protocol(std::string(kTiny) + "controller:\n  prosthesis: {gain_per_s: 5}\n",
                                "tiny.yaml", source("")),
          "was edited since the session was created");
  refused(req,
          proto::parse_protocol(with("repetitions: 2", "repetitions: 2\n  zone_feedback: false"),
                                "tiny.yaml", source("")),
          "was edited");
  {
    // The path file's content counts: the same name with other points is another trial.
    const std::string moved = dir.file("small.csv");
    std::filesystem::copy_file(source("experiment/paths/experimental_small.csv"), moved);
    auto r2 = req;
    r2.sessions_root = dir.file("sessions2");
    const std::string yaml = with("experiment/paths/experimental_small.csv", moved);
    proto::SessionStore::open(r2, proto::parse_protocol(yaml, "tiny.yaml", source("")));
    std::ofstream(moved, std::ios::app) << "0.3,0.3\n";
    refused(r2, proto::parse_protocol(yaml, "tiny.yaml", source("")), "was edited");
  }
  // A comment or a reformatting is not an edit.
  EXPECT_NO_THROW(proto::SessionStore::open(
      req, proto::parse_protocol(std::string("# a comment\n") + kTiny, "tiny.yaml", source(""))));
  EXPECT_THROW(proto::session_id_for("P 1/..", p), proto::ProtocolError);
  // --session-id and the participant are directory names too: no escaping the sessions root
  // (found in review: "../../escaped" created a directory outside it).
  for (const char* bad : {"../../escaped", "a/b", "..", ".hidden"}) {
    r = req;
    r.session_id = bad;
    refused(r, p, "session id");
  }
  r = req;
  r.session_id = "S1";
  r.participant = "../etc";
  refused(r, p, "participant id");
  EXPECT_FALSE(std::filesystem::exists(dir.file("escaped")));
}

// A hand-edited or damaged session record: refused naming the file and the key, and never
// rewritten (before: nlohmann's "type must be number, but is string" alone, and a progress.json
// without its trials was read as "all pending" and overwritten so).
TEST(SessionStore, MalformedRecordsAreRefusedByFileAndKeyAndKept) {
  ceac::test::TempDir dir;
  const auto p = proto::parse_protocol(kTiny, "tiny.yaml", source(""));
  proto::SessionRequest req;
  req.sessions_root = dir.file("sessions");
  req.participant = "P03";
  req.stature_m = 1.78;
  req.protocol_file = "tiny.yaml";
  req.protocol_text = kTiny;
  std::string first;
  {
    auto s = proto::SessionStore::open(req, p);
    first = s.trials()[0].id;
    s.begin_attempt(first);
    s.mark(first, "done", "", 4.5);
  }
  const std::string progress_file = dir.file("sessions/P03-tiny/progress.json");
  const std::string session_file = dir.file("sessions/P03-tiny/session.json");
  const std::string good_progress = ceac::test::read_file(progress_file);
  const std::string good_session = ceac::test::read_file(session_file);
  auto refused = [&](const std::string& file, const std::string& text,
                     const std::vector<std::string>& what) {
    ceac::test::write_file(file, text);
    try {
      proto::SessionStore::open(req, p);
      ADD_FAILURE() << "resume accepted with " << text;
    } catch (const proto::ProtocolError& e) {
      for (const auto& w : what)
        EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what();
    }
    EXPECT_EQ(ceac::test::read_file(file), text) << "the damaged file was rewritten";
    ceac::test::write_file(progress_file, good_progress);
    ceac::test::write_file(session_file, good_session);
  };
  auto edited = [](const std::string& text, const std::function<void(nlohmann::json&)>& edit) {
    auto j = nlohmann::json::parse(text);
    edit(j);
    return j.dump();
  };
  refused(
      progress_file,
      edited(good_progress, [&](nlohmann::json& j) { j["trials"][first]["attempts"] = "many"; }),
      {progress_file, "trials." + first + ".attempts", "\"many\""});
  refused(
      progress_file,
      edited(good_progress, [&](nlohmann::json& j) { j["trials"][first]["status"] = "wibble"; }),
      {progress_file, "trials." + first + ".status", "wibble", "must be one of"});
  refused(progress_file, "{\"session_id\": 5}", {progress_file, "not a progress record"});
  refused(progress_file, "[]", {progress_file, "not a progress record"});
  refused(session_file, edited(good_session, [](nlohmann::json& j) { j["stature_m"] = "tall"; }),
          {session_file, "stature_m", "\"tall\""});
  refused(session_file, edited(good_session, [](nlohmann::json& j) { j["trials"] = 3; }),
          {session_file, "'trials'"});
  refused(session_file, "7", {session_file, "not a session record"});
  // The intact record still resumes, with the trial done.
  auto s = proto::SessionStore::open(req, p);
  EXPECT_EQ(s.progress(first).status, "done");
  EXPECT_EQ(s.first_unfinished(), 1u);
}

// The same session started twice at once (two terminals, a re-run while the first still
// runs): the second is refused while the first has it open, with the first's pid; once the
// first has ended the second resumes. Before: both ran and each overwrote the other's
// progress.json.
TEST(SessionStore, OneRunOfASessionAtATime) {
  ceac::test::TempDir dir;
  const auto p = proto::parse_protocol(kTiny, "tiny.yaml", source(""));
  proto::SessionRequest req;
  req.sessions_root = dir.file("sessions");
  req.participant = "P03";
  req.stature_m = 1.78;
  req.protocol_file = "tiny.yaml";
  req.protocol_text = kTiny;
  {
    auto first = proto::SessionStore::open(req, p);
    const std::string id = first.trials()[0].id;
    first.mark(id, "done", "", 3.0);
    try {
      proto::SessionStore::open(req, p);
      ADD_FAILURE() << "a second run of the open session was accepted";
    } catch (const proto::ProtocolError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("is open in another ceac session"), std::string::npos) << m;
      EXPECT_NE(m.find("pid " + std::to_string(::getpid())), std::string::npos) << m;
    }
    // The refused run wrote nothing: the first's record stands.
    const auto progress =
        nlohmann::json::parse(ceac::test::read_file(dir.file("sessions/P03-tiny/progress.json")));
    EXPECT_EQ(progress["trials"][id]["status"], "done");
    // Another session in the same root is not affected.
    auto other = req;
    other.participant = "P05";
    EXPECT_NO_THROW(proto::SessionStore::open(other, p));
  }
  auto again = proto::SessionStore::open(req, p);
  EXPECT_TRUE(again.resumed());
  EXPECT_EQ(again.first_unfinished(), 1u);
}

// docs/protocol.md: "A session whose trials are all finished exits 0 at once ("all done")".
// It waited for ceac-task instead, and without one exited 1 after --connect-timeout. No task
// server, participant or logger here (DDS domain 231, nobody on it).
TEST(SessionStore, AFinishedSessionResumesToAllDoneWithoutPeers) {
  ceac::test::TempDir dir;
  const std::string protocol = dir.file("tiny.yaml");
  ceac::test::write_file(protocol, std::string("root: ") + source("") + "\n" + kTiny);
  const auto p = proto::load_protocol(protocol);
  proto::SessionRequest req;
  req.sessions_root = dir.file("sessions");
  req.participant = "P03";
  req.stature_m = 1.78;
  req.protocol_file = protocol;
  req.protocol_text = ceac::test::read_file(protocol);
  {
    auto s = proto::SessionStore::open(req, p);
    for (const auto& t : s.trials()) s.mark(t.id, "done", "", 3.0);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto r =
      ceac::test::run(ceac::test::bin("ceac") + " session --protocol " + protocol +
                      " --participant P03 --stature 1.78 --sessions " + dir.file("sessions") +
                      " --sim --require-logger --domain 231 --connect-timeout 10");
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("all done"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("waiting for ceac-task"), std::string::npos) << r.output;
  EXPECT_LT(took_s, 8.0) << r.output;
}

TEST(SessionStore, AtomicWriteReplacesWholeFile) {
  ceac::test::TempDir dir;
  const std::string f = dir.file("x.json");
  proto::write_file_atomic(f, std::string(100000, 'a'));
  proto::write_file_atomic(f, "short");
  EXPECT_EQ(ceac::test::read_file(f), "short");
  EXPECT_THROW(proto::write_file_atomic(dir.file("no/such/dir/x.json"), "x"), std::runtime_error);
}
