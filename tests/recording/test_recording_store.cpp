// The recording store, the recorder's queue + writer thread, and the export, without DDS.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "recording/codec.hpp"
#include "recording/export.hpp"
#include "recording/recorder.hpp"
#include "recording/store.hpp"
#include "support.hpp"
#include "synthetic.hpp"

namespace ceac {
namespace {

using recording::Codec;
using recording::Record;

Record make_record(int64_t topic_id, int64_t t_ns, int64_t seq, std::vector<uint8_t> payload) {
  Record r;
  r.topic_id = topic_id;
  r.source_ns = t_ns;
  r.receipt_ns = t_ns + 1000;
  r.writer_guid = std::string(32, 'a');
  r.seq = seq;
  r.payload = std::move(payload);
  return r;
}

TEST(RecordingStore, RoundTripIsByteIdenticalAndDecodes) {
  test::TempDir dir;
  const std::string db = dir.file("recording.db");
  Codec<dds::MocapFrameTopic> codec;
  std::vector<std::vector<uint8_t>> payloads;
  {
    recording::StoreWriter store(db);
    const int64_t topic = store.topic_id(dds::MocapFrameTopic::name, codec.type_name());
    EXPECT_EQ(store.topic_id(dds::MocapFrameTopic::name, codec.type_name()), topic);
    std::vector<Record> batch;
    for (int i = 1; i <= 200; ++i) {
      std::vector<uint8_t> bytes;
      ASSERT_TRUE(codec.serialize(test::circle_frame(i, 1'000'000'000LL * i), bytes));
      payloads.push_back(bytes);
      batch.push_back(make_record(topic, 1'000'000'000LL * i, i, bytes));
    }
    const auto result = store.write_batch(batch);
    ASSERT_TRUE(result.ok) << result.error;
    EXPECT_EQ(result.inserted, 200u);
    // The same (topic, writer, seq) again, e.g. a transient-local re-send: ignored, counted.
    const auto again = store.write_batch({batch.front()});
    EXPECT_TRUE(again.ok);
    EXPECT_EQ(again.inserted, 0u);
    EXPECT_EQ(again.duplicates, 1u);
  }
  recording::StoreReader reader(db);
  EXPECT_EQ(reader.integrity_check(), "ok");
  EXPECT_EQ(reader.count(), 200u);
  EXPECT_EQ(reader.count(dds::MocapFrameTopic::name), 200u);
  ASSERT_EQ(reader.topics().size(), 1u);
  EXPECT_EQ(reader.topics()[0].type, "ceac::msg::MocapFrame");
  EXPECT_EQ(reader.meta().at("schema_version"), "1");
  size_t i = 0;
  reader.for_each({}, [&](const recording::TopicRow& t, const Record& r) {
    EXPECT_EQ(t.name, dds::MocapFrameTopic::name);
    EXPECT_EQ(r.payload, payloads[i]) << "sample " << i;
    EXPECT_EQ(r.seq, static_cast<int64_t>(i + 1));
    msg::MocapFrame f;
    EXPECT_TRUE(codec.deserialize(r.payload, f));
    EXPECT_EQ(f, test::circle_frame(i + 1, 1'000'000'000LL * static_cast<int64_t>(i + 1)));
    ++i;
    return true;
  });
  EXPECT_EQ(i, 200u);
  // Truncated payloads are refused, not mis-decoded.
  msg::MocapFrame f;
  std::vector<uint8_t> cut(payloads[0].begin(), payloads[0].begin() + 10);
  EXPECT_FALSE(codec.deserialize(cut, f));
}

TEST(RecordingStore, UnwritablePathIsAClearError) {
  test::TempDir dir;
  test::write_file(dir.file("file"), "x");
  const std::string bad = dir.file("file") + "/recording.db";
  try {
    recording::StoreWriter store(bad);
    FAIL() << "no error";
  } catch (const recording::StoreError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

namespace {
/// `source` bind-mounted read-only at a new directory (an archived session on read-only
/// storage); unmounted at scope exit. Needs root (CI and the dev machines run as root).
class ReadOnlyMount {
 public:
  explicit ReadOnlyMount(const std::string& source) : point_(source + "-ro") {
    std::filesystem::create_directory(point_);
    mounted_ = test::run("mount --bind " + source + " " + point_ + " && mount -o remount,bind,ro " +
                         point_)
                   .exit_code == 0;
  }
  ~ReadOnlyMount() {
    if (mounted_) test::run("umount " + point_);
  }
  bool mounted() const { return mounted_; }
  std::string file(const std::string& name) const { return point_ + "/" + name; }

 private:
  std::string point_;
  bool mounted_ = false;
};
}  // namespace

// Before: "is not a CEAC recording: unable to open database file" for a recording that is
// one, on read-only storage (SQLite cannot create the -shm file its WAL mode reads through).
TEST(RecordingStore, ReadsARecordingOnReadOnlyStorage) {
  test::TempDir dir;
  const std::string src = dir.file("session");
  std::filesystem::create_directory(src);
  Codec<dds::MocapFrameTopic> codec;
  auto write = [&](recording::StoreWriter& store, int from, int to) {
    const int64_t topic = store.topic_id(dds::MocapFrameTopic::name, codec.type_name());
    std::vector<Record> batch;
    for (int i = from; i <= to; ++i) {
      std::vector<uint8_t> bytes;
      ASSERT_TRUE(codec.serialize(test::circle_frame(i, 1'000'000'000LL * i), bytes));
      batch.push_back(make_record(topic, 1'000'000'000LL * i, i, bytes));
    }
    ASSERT_TRUE(store.write_batch(batch).ok);
  };
  {
    recording::StoreWriter store(src + "/recording.db");
    write(store, 1, 50);
  }  // closed cleanly: everything in the file, no -wal left
  ReadOnlyMount ro(src);
  if (!ro.mounted()) GTEST_SKIP() << "cannot bind-mount read-only here (not root?)";
  ASSERT_NE(::access(ro.file("").c_str(), W_OK), 0) << "the mount is writable";
  {
    recording::StoreReader reader(ro.file("recording.db"));
    EXPECT_EQ(reader.count(), 50u);
    EXPECT_EQ(reader.integrity_check(), "ok");
  }
  auto r = test::run(test::bin("ceac") + " dump " + ro.file("") + " --list-topics");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(dds::MocapFrameTopic::name), std::string::npos) << r.output;

  // A logger killed with transactions still in its -wal: they cannot be read from there, and
  // the message says why and what to do (not read without them as if complete).
  const std::string live = dir.file("live");
  std::filesystem::create_directory(live);
  recording::StoreWriter store(live + "/recording.db");
  write(store, 1, 20);
  const std::string copy = dir.file("killed");
  std::filesystem::create_directory(copy);
  std::filesystem::copy_file(live + "/recording.db", copy + "/recording.db");
  std::filesystem::copy_file(live + "/recording.db-wal", copy + "/recording.db-wal");
  ASSERT_GT(std::filesystem::file_size(copy + "/recording.db-wal"), 0u);
  ReadOnlyMount killed(copy);
  ASSERT_TRUE(killed.mounted());
  try {
    recording::StoreReader reader(killed.file("recording.db"));
    ADD_FAILURE() << "read without its write-ahead log";
  } catch (const recording::StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("recording.db-wal"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("writable storage"), std::string::npos) << e.what();
  }
}

TEST(RecordingStore, TopicListCoversTheTopicTable) {
  const std::string table = test::read_file(test::source("common/dds/topics.hpp"));
  std::regex topic_line(R"(\nCEAC_TOPIC\((\w+),)");
  std::vector<std::string> in_table;
  for (auto it = std::sregex_iterator(table.begin(), table.end(), topic_line);
       it != std::sregex_iterator(); ++it)
    in_table.push_back((*it)[1]);
  std::vector<std::string> listed;
  recording::for_each_topic([&](auto tag) { listed.push_back(decltype(tag)::name); });
  EXPECT_GE(in_table.size(), 12u);
  EXPECT_EQ(listed.size(), in_table.size()) << "add the new topic to recording/codec.hpp";
}

TEST(Recorder, CommitsEverythingInBatches) {
  test::TempDir dir;
  recording::StoreWriter store(dir.file("r.db"));
  const int64_t topic = store.topic_id("t", "T");
  {
    recording::Recorder recorder(store, {});
    for (int i = 1; i <= 50000; ++i)
      ASSERT_TRUE(recorder.enqueue(make_record(topic, i, i, std::vector<uint8_t>(100, 7))));
    recorder.flush();
    const auto c = recorder.counters();
    EXPECT_EQ(c.received, 50000u);
    EXPECT_EQ(c.committed, 50000u);
    EXPECT_EQ(c.dropped_queue_full, 0u);
    EXPECT_GE(c.batches, 3u);  // max_batch 20000
  }
  EXPECT_EQ(recording::StoreReader(dir.file("r.db")).count(), 50000u);
}

TEST(Recorder, CommitsWithinThePeriodWithoutFlush) {
  test::TempDir dir;
  recording::StoreWriter store(dir.file("r.db"));
  const int64_t topic = store.topic_id("t", "T");
  recording::RecorderConfig cfg;
  cfg.commit_period_s = 0.05;
  recording::Recorder recorder(store, cfg);
  recorder.enqueue(make_record(topic, 1, 1, {1, 2, 3}));
  EXPECT_TRUE(test::eventually([&] { return recorder.counters().committed == 1; },
                               std::chrono::milliseconds(100)));
  // Visible to another connection, i.e. committed.
  EXPECT_EQ(recording::StoreReader(dir.file("r.db")).count(), 1u);
}

TEST(Recorder, QueueOverflowAndWriteErrorsAreCounted) {
  test::TempDir dir;
  recording::StoreWriter store(dir.file("r.db"));
  const int64_t topic = store.topic_id("t", "T");
  store.limit_pages(40);  // a "full disk" after ~150 kB
  std::vector<std::string> errors;
  recording::RecorderConfig cfg;
  cfg.max_queued = 1000;
  {
    recording::Recorder recorder(store, cfg, [&](const std::string& e) { errors.push_back(e); });
    size_t accepted = 0;
    for (int i = 1; i <= 2000; ++i)
      accepted += recorder.enqueue(make_record(topic, i, i, std::vector<uint8_t>(1000, 1)));
    recorder.flush();
    const auto c = recorder.counters();
    EXPECT_EQ(c.received, 2000u);
    EXPECT_EQ(c.dropped_queue_full, 2000u - accepted);
    EXPECT_GT(c.dropped_queue_full, 0u);
    EXPECT_GT(c.write_errors, 0u);
    EXPECT_EQ(c.committed + c.unstored, accepted);
    // It keeps going: small records still fail the same way, and are still counted.
    recorder.enqueue(make_record(topic, 1e6, 1e6, std::vector<uint8_t>(400000, 1)));
    recorder.flush();
    EXPECT_GT(recorder.counters().write_errors, c.write_errors);
  }
  ASSERT_FALSE(errors.empty());
  EXPECT_NE(errors.front().find("full"), std::string::npos) << errors.front();
  EXPECT_EQ(recording::StoreReader(dir.file("r.db")).integrity_check(), "ok");
}

// A synthetic session written straight into a store, exported, then read by `ceac report`.
TEST(Export, TrialsCsvAndPerTrialFiles) {
  test::TempDir dir;
  const std::string db = dir.file("recording.db");
  const int64_t t0 = 1'700'000'000'000'000'000LL;
  const int64_t dt = 16'666'667;  // 60 Hz
  {
    recording::StoreWriter store(db);
    Codec<dds::SessionEventTopic> ev;
    Codec<dds::MocapFrameTopic> mf;
    Codec<dds::TaskStateTopic> ts;
    Codec<dds::ControllerStateTopic> cs;
    const int64_t ev_id = store.topic_id(dds::SessionEventTopic::name, ev.type_name());
    const int64_t mf_id = store.topic_id(dds::MocapFrameTopic::name, mf.type_name());
    const int64_t ts_id = store.topic_id(dds::TaskStateTopic::name, ts.type_name());
    const int64_t cs_id = store.topic_id(dds::ControllerStateTopic::name, cs.type_name());
    std::vector<Record> batch;
    int64_t seq = 0;
    auto add = [&](int64_t id, int64_t t, std::vector<uint8_t> bytes) {
      batch.push_back(make_record(id, t, ++seq, std::move(bytes)));
    };
    std::vector<uint8_t> b;
    // Frames from t0 - 1 s to t0 + 6 s; the trial is [t0, t0 + 5 s].
    for (int i = -60; i <= 360; ++i) {
      const int64_t t = t0 + i * dt;
      mf.serialize(test::circle_frame(i + 60, t), b);
      add(mf_id, t, b);
      ts.serialize(test::task_state(i + 60, t - 1000, 3), b);
      add(ts_id, t - 1000, b);
      // Frames 220-239: a tracker dropout (the controller reports it, stopped); 260-279: the
      // recording lost the controller's states (a link cut).
      if (i >= 260 && i < 280) continue;
      msg::ControllerState state = test::controller_state(i + 60, t - 500, i < 100 ? 0.0 : 12.5);
      if (i >= 220 && i < 240) {
        state.status(msg::CONTROLLER_STOPPED_NO_INPUT);
        state.omega_command_deg_s(0.0);
      }
      cs.serialize(state, b);
      add(cs_id, t - 500, b);
    }
    ev.serialize(test::trial_event(test::K::kTrialStart, "prosthesis-drawing-large-MEDIUM-2", t0),
                 b);
    add(ev_id, t0, b);
    ev.serialize(
        test::trial_event(test::K::kTrialEnd, "prosthesis-drawing-large-MEDIUM-2", t0 + 300 * dt,
                          {{"completion_time_s", 4.9}, {"result", "finished"}}),
        b);
    add(ev_id, t0 + 300 * dt, b);
    ev.serialize(
        test::trial_event(test::K::kTrialStart, "prosthesis-drawing-large-FAST-1", t0 + 310 * dt),
        b);
    add(ev_id, t0 + 310 * dt, b);
    ev.serialize(test::trial_event(test::K::kTrialAbort, "prosthesis-drawing-large-FAST-1",
                                   t0 + 350 * dt, {{"reason", "pen dropped"}}),
                 b);
    add(ev_id, t0 + 350 * dt, b);
    ASSERT_TRUE(store.write_batch(batch).ok);
  }
  recording::ExportOptions options;
  options.session_dir = dir.path().string();
  options.source_dir = CEAC_SOURCE_DIR;
  const auto result = recording::export_session(options);
  ASSERT_EQ(result.trials.size(), 1u);
  EXPECT_EQ(result.trials[0].rows, 301u);  // frames 0..300 inclusive
  ASSERT_EQ(result.not_exported.size(), 1u);
  EXPECT_EQ(result.not_exported[0], "prosthesis-drawing-large-FAST-1");

  const std::string index = test::read_file(dir.file("trials.csv"));
  // The contract's columns first, unchanged; extensions after them (issue 19).
  EXPECT_EQ(index.substr(0, index.find('\n')),
            "trial_id,participant,arm,task,block,size,speed,repetition,path,layout,attempt,"
            "completion_time_s,samples,start_ns,end_ns,controller_mode,controller_deadzone_deg,"
            "controller_cutoff_hz,controller_gain_per_s,controller_changed,recording_gap,"
            "task_server_completion_time_s,stream_gaps");
  EXPECT_NE(index.find("prosthesis-drawing-large-MEDIUM-2,P01,prosthesis,drawing,drawing,large,"
                       "MEDIUM,2,paths/experimental_large.csv,,1,4.9,301,"),
            std::string::npos)
      << index;
  EXPECT_TRUE(std::filesystem::exists(dir.file("paths/experimental_large.csv")));

  std::ifstream trial(dir.file("trials/prosthesis-drawing-large-MEDIUM-2.csv"));
  std::string line;
  std::getline(trial, line);
  EXPECT_EQ(line,
            "t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target,elbow_active,phi_deg,"
            "phi_ref_deg,omega_deg_s,in_zone,controller_input_fresh");
  std::vector<std::string> rows;
  while (std::getline(trial, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 301u);
  EXPECT_EQ(rows[0].substr(0, 2), "0,");
  // Drawing: target 0; elbow inactive (omega 0) before frame 100 of the trial, active after.
  EXPECT_NE(rows[10].find(",0,0,4,2,0,"), std::string::npos) << rows[10];
  EXPECT_NE(rows[200].find(",0,1,4,2,12.5,"), std::string::npos) << rows[200];
  // controller_input_fresh: 0 on the stale input, and once the latest state is older than 0.1 s.
  auto fresh = [&](size_t k) { return rows[k].substr(rows[k].rfind(',') + 1); };
  EXPECT_EQ(fresh(200), "1");
  EXPECT_EQ(fresh(230), "0");
  EXPECT_EQ(fresh(240), "1");
  EXPECT_EQ(fresh(264), "1");  // 83 ms after the last state
  EXPECT_EQ(fresh(270), "0");
  EXPECT_EQ(fresh(280), "1");
  EXPECT_EQ(rows[300].substr(0, 5), "5.000");

  const auto exported = nlohmann::json::parse(test::read_file(dir.file("export.json")));
  EXPECT_EQ(exported["software_version"], CEAC_VERSION);
  EXPECT_EQ(exported["participant"], "P01");
  EXPECT_EQ(exported["session_id"], "S-P01");
  ASSERT_EQ(exported["not_exported"].size(), 1u);
  EXPECT_EQ(exported["not_exported"][0]["reason"], "pen dropped");
  EXPECT_EQ(exported["trials"][0]["conditions"]["speed"], "MEDIUM");
  EXPECT_TRUE(std::filesystem::exists(dir.file("session.json")));

  // `ceac report` reads the export (0, or 3 when a synthetic trial's metric is undefined).
  const auto report = test::run(test::bin("ceac") + " report --no-figures --out " +
                                dir.file("report") + " " + dir.path().string());
  EXPECT_TRUE(report.exit_code == 0 || report.exit_code == 3) << report.output;
  const std::string metrics = test::read_file(dir.file("report/metrics.csv"));
  EXPECT_NE(metrics.find("prosthesis-drawing-large-MEDIUM-2"), std::string::npos) << metrics;

  // `ceac whatif` reads controller_input_fresh: the 20 stale rows and the 15 rows without a state
  // (older than 0.1 s) are modelled as the dropout they were.
  const auto whatif = test::run(test::bin("ceac") + " whatif --no-figures --output " +
                                dir.file("whatif") + " " + dir.path().string());
  EXPECT_EQ(whatif.exit_code, 0) << whatif.output;
  const std::string table = test::read_file(dir.file("whatif/whatif.csv"));
  EXPECT_NE(table.find(",recorded,35,0.583"), std::string::npos) << table;
}

// Issue 16, finding 4: forged ceac/session/events (another participant on the domain) were
// exported as a completed trial. Only the session's runner - the writer of session_start - counts.
TEST(Export, SessionEventsFromAnotherWriterAreIgnoredAndSaidSo) {
  test::TempDir dir;
  const std::string db = dir.file("recording.db");
  const int64_t t0 = 1'700'000'000'000'000'000LL, s = 1'000'000'000LL;
  const std::string runner(32, 'a'), forger(32, 'f');
  {
    recording::StoreWriter store(db);
    Codec<dds::SessionEventTopic> ev;
    const int64_t ev_id = store.topic_id(dds::SessionEventTopic::name, ev.type_name());
    std::vector<Record> batch;
    int64_t seq = 0;
    std::vector<uint8_t> b;
    auto add = [&](const std::string& writer, const msg::SessionEvent& e) {
      ev.serialize(e, b);
      Record r = make_record(ev_id, e.time_ns(), ++seq, b);
      r.writer_guid = writer;
      batch.push_back(std::move(r));
    };
    add(runner, test::trial_event(test::K::kSessionStart, "", t0));
    add(runner, test::trial_event(test::K::kTrialStart, "real-1", t0 + 1 * s));
    add(forger, test::trial_event(test::K::kSessionStart, "", t0 + 2 * s));  // overlaps
    add(forger, test::trial_event(test::K::kTrialStart, "forged-1", t0 + 2 * s));
    add(forger,
        test::trial_event(test::K::kTrialEnd, "forged-1", t0 + 3 * s, {{"result", "finished"}}));
    add(runner,
        test::trial_event(test::K::kTrialEnd, "real-1", t0 + 4 * s, {{"result", "finished"}}));
    ASSERT_TRUE(store.write_batch(batch).ok);
  }
  recording::ExportOptions options;
  options.session_dir = dir.path().string();
  options.source_dir = CEAC_SOURCE_DIR;
  const auto result = recording::export_session(options);
  ASSERT_EQ(result.trials.size(), 1u);
  EXPECT_EQ(result.trials[0].trial_id, "real-1");
  const auto exported = nlohmann::json::parse(test::read_file(dir.file("export.json")));
  const auto& w = exported["session_event_writers"];
  EXPECT_TRUE(w["checked"].get<bool>());
  ASSERT_EQ(w["authorised"].size(), 1u);
  EXPECT_EQ(w["authorised"][0], runner);
  ASSERT_EQ(w["ignored"].size(), 1u);
  EXPECT_EQ(w["ignored"][0]["writer"], forger);
  EXPECT_EQ(w["ignored"][0]["events"], 3);
  bool said = false;
  for (const auto& warning : result.warnings)
    said = said || warning.find("3 session events") != std::string::npos;
  EXPECT_TRUE(said);
  EXPECT_EQ(test::read_file(dir.file("trials.csv")).find("forged-1"), std::string::npos);
}

}  // namespace
}  // namespace ceac
