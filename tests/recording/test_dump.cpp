// Self-describing recordings: the IDL stored in the store, `ceac dump` writing every field of
// every topic by its IDL name (checked against the IDL text, so a new field cannot be forgotten).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "recording/codec.hpp"
#include "recording/dump.hpp"
#include "recording/fields.hpp"
#include "recording/schema.hpp"
#include "recording/store.hpp"
#include "support.hpp"
#include "synthetic.hpp"

namespace ceac {
namespace {

using recording::Codec;
using recording::Record;

// The member names of `struct Name { ... };` in IDL text, in order.
std::vector<std::string> idl_members(const std::string& idl, const std::string& name) {
  const std::regex head("struct\\s+" + name + "\\s*\\{");
  std::smatch m;
  if (!std::regex_search(idl, m, head)) return {};
  const std::string body = idl.substr(m.position(0) + m.length(0));
  const std::string block = body.substr(0, body.find("};"));
  std::vector<std::string> members;
  std::istringstream lines(block);
  std::string line;
  const std::regex member(R"(^\s*(?:@key\s+)?[\w:<> ]+?\s+(\w+)\s*(?:\[\d+\])?\s*;)");
  while (std::getline(lines, line))
    if (std::regex_search(line, m, member)) members.push_back(m[1]);
  return members;
}

std::string all_idl(const recording::StoreReader& store) {
  std::string text;
  for (const auto& row : store.idl()) text += row.text + "\n";
  return text;
}

std::vector<std::string> keys(const recording::fields::Json& j) {
  std::vector<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.push_back(it.key());
  return k;
}

TEST(RecordingSchema, StoresTheIdlOfEveryTopicType) {
  test::TempDir dir;
  {
    recording::StoreWriter store(dir.file("r.db"));
    recording::write_schema(store);
    recording::write_schema(store);  // a restarted logger replaces, never duplicates
  }
  recording::StoreReader store(dir.file("r.db"));
  const auto rows = store.idl();
  size_t idl_files = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::source("idl")))
    idl_files += e.path().extension() == ".idl";
  EXPECT_EQ(rows.size(), idl_files);
  EXPECT_GE(rows.size(), 7u);
  for (const auto& row : rows)
    EXPECT_EQ(row.text, test::read_file(test::source("idl/" + row.file))) << row.file;
  recording::for_each_topic([&](auto tag) {
    const std::string type = Codec<decltype(tag)>().type_name();
    size_t files = 0;
    for (const auto& row : rows)
      files += ("," + row.types + ",").find("," + type + ",") != std::string::npos;
    EXPECT_EQ(files, 1u) << type;
  });
}

TEST(RecordingSchema, LoggerRunsAreKept) {
  test::TempDir dir;
  {
    recording::StoreWriter store(dir.file("r.db"));
    const int64_t a = store.begin_logger_run(100, "v");
    store.end_logger_run(a, 200);
    store.begin_logger_run(300, "v");  // killed: never stopped
  }
  const auto runs = recording::StoreReader(dir.file("r.db")).logger_runs();
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].stop_ns, 200);
  EXPECT_EQ(runs[1].start_ns, 300);
  EXPECT_EQ(runs[1].stop_ns, 0);
}

// Every topic: the dumped field names are the IDL's members, in IDL order; nested structs too.
TEST(Dump, FieldsAreTheIdlMembers) {
  test::TempDir dir;
  {
    recording::StoreWriter store(dir.file("r.db"));
    recording::write_schema(store);
  }
  const std::string idl = all_idl(recording::StoreReader(dir.file("r.db")));
  size_t checked = 0;
  recording::for_each_topic([&](auto tag) {
    using Tag = decltype(tag);
    const std::string type = Codec<Tag>().type_name();
    const std::string short_name = type.substr(type.rfind(':') + 1);
    const auto j = recording::fields::to_json(typename Tag::type{});
    EXPECT_EQ(keys(j), idl_members(idl, short_name)) << Tag::name;
    EXPECT_FALSE(keys(j).empty());
    ++checked;
  });
  EXPECT_EQ(checked, 15u);  // every topic of the table, the three clock topics included
  EXPECT_EQ(keys(recording::fields::to_json(msg::LoopStats{})), idl_members(idl, "LoopStats"));
  EXPECT_EQ(keys(recording::fields::to_json(msg::Counter{})), idl_members(idl, "Counter"));
}

std::string make_recording(test::TempDir& dir) {
  std::string db = dir.file("recording.db");
  recording::StoreWriter store(db);
  recording::write_schema(store);
  Codec<dds::MocapFrameTopic> mf;
  Codec<dds::HeartbeatTopic> hb;
  Codec<dds::ControllerStateTopic> cs;
  const int64_t mf_id = store.topic_id(dds::MocapFrameTopic::name, mf.type_name());
  const int64_t hb_id = store.topic_id(dds::HeartbeatTopic::name, hb.type_name());
  const int64_t cs_id = store.topic_id(dds::ControllerStateTopic::name, cs.type_name());
  std::vector<Record> batch;
  std::vector<uint8_t> b;
  int64_t seq = 0;
  auto add = [&](int64_t topic, int64_t t, const std::vector<uint8_t>& bytes) {
    Record r;
    r.topic_id = topic;
    r.source_ns = t;
    r.receipt_ns = t + 10;
    r.writer_guid = std::string(32, 'b');
    r.seq = ++seq;
    r.payload = bytes;
    batch.push_back(r);
  };
  for (int i = 1; i <= 3; ++i) {
    auto f = test::circle_frame(i, int64_t{1000} * i);
    if (i == 2) f.shoulder_deg(std::nan(""));  // an untracked joint
    mf.serialize(f, b);
    add(mf_id, int64_t{1000} * i, b);
  }
  msg::Heartbeat beat;
  beat.service("ceac-task");
  beat.status(msg::SERVICE_DEGRADED);
  beat.detail("no mocap, \"sim\" off");
  msg::Counter c;
  c.name("frames");
  c.value(42);
  beat.counters().push_back(c);
  beat.loop().iterations(7);
  hb.serialize(beat, b);
  add(hb_id, 1500, b);
  cs.serialize(test::controller_state(1, 2500, 12.5), b);
  add(cs_id, 2500, b);
  add(cs_id, 2600, {0, 1, 0, 0, 9});  // a broken payload
  EXPECT_TRUE(store.write_batch(batch).ok);
  return db;
}

TEST(Dump, JsonLinesCarryEveryFieldByName) {
  test::TempDir dir;
  const std::string db = make_recording(dir);
  recording::StoreReader store(db);
  std::ostringstream out;
  const auto result = recording::dump_jsonl(store, {}, out);
  EXPECT_EQ(result.undecodable, 1u);
  EXPECT_EQ(result.samples.at(dds::MocapFrameTopic::name), 3u);
  std::istringstream lines(out.str());
  std::string line;
  std::vector<nlohmann::json> rows;
  while (std::getline(lines, line)) rows.push_back(nlohmann::json::parse(line));
  // In source-time order: frame 1 (1000), heartbeat (1500), frame 2 (2000), controller state
  // (2500), the broken payload (2600), frame 3 (3000).
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[0]["topic"], dds::MocapFrameTopic::name);
  EXPECT_EQ(rows[0]["type"], "ceac::msg::MocapFrame");
  EXPECT_EQ(rows[0]["seq"], 1);
  EXPECT_DOUBLE_EQ(rows[0]["data"]["pen_m"][1].get<double>(), test::circle_frame(1, 0).pen_m()[1]);
  EXPECT_EQ(rows[1]["data"]["status"], "SERVICE_DEGRADED");
  EXPECT_EQ(rows[1]["data"]["counters"][0]["value"], 42);
  EXPECT_EQ(rows[1]["data"]["loop"]["iterations"], 7);
  EXPECT_TRUE(rows[2]["data"]["shoulder_deg"].is_null());  // NaN
  EXPECT_EQ(rows[3]["data"]["omega_command_deg_s"], 12.5);
  EXPECT_TRUE(rows[4]["data"].is_null());
  EXPECT_EQ(rows[4]["error"], "undecodable payload");
  // One topic only.
  std::ostringstream one;
  recording::dump_jsonl(store, {dds::HeartbeatTopic::name}, one);
  const std::string only = one.str();
  EXPECT_EQ(std::count(only.begin(), only.end(), '\n'), 1);
}

TEST(Dump, CsvHasOneColumnPerField) {
  test::TempDir dir;
  const std::string db = make_recording(dir);
  recording::StoreReader store(db);
  const auto columns = recording::csv_columns(dds::MocapFrameTopic::name);
  EXPECT_EQ(columns, (std::vector<std::string>{
                         "source_ns", "receipt_ns", "writer_guid", "seq", "source_id", "frame",
                         "sample_time_ns", "publish_time_ns", "pen_m[0]", "pen_m[1]", "pen_m[2]",
                         "pen_valid", "trunk_deg", "shoulder_deg", "elbow_deg"}));
  std::ostringstream out;
  recording::dump_csv(store, dds::MocapFrameTopic::name, out);
  std::istringstream lines(out.str());
  std::string header, row1, row2;
  std::getline(lines, header);
  std::getline(lines, row1);
  std::getline(lines, row2);
  EXPECT_EQ(header.substr(0, 30), "source_ns,receipt_ns,writer_gu");
  EXPECT_EQ(row1.substr(0, 10), "1000,1010,");
  EXPECT_NE(row2.find(",nan,"), std::string::npos) << row2;
  // A heartbeat: the detail is quoted (comma, quotes), the counters one JSON cell, loop flattened.
  std::ostringstream beats;
  recording::dump_csv(store, dds::HeartbeatTopic::name, beats);
  EXPECT_NE(beats.str().find("loop.iterations"), std::string::npos);
  EXPECT_NE(beats.str().find("\"no mocap, \"\"sim\"\" off\""), std::string::npos) << beats.str();
  EXPECT_NE(beats.str().find("\"[{\"\"name\"\":\"\"frames\"\",\"\"value\"\":42}]\""),
            std::string::npos)
      << beats.str();
  EXPECT_THROW(recording::dump_csv(store, "no/such/topic", out), std::invalid_argument);
}

TEST(Dump, CommandLine) {
  test::TempDir dir;
  make_recording(dir);
  const auto jsonl = test::run(test::bin("ceac") + " dump " + dir.path().string() +
                               " --format jsonl --output " + dir.file("d.jsonl"));
  EXPECT_EQ(jsonl.exit_code, 3) << jsonl.output;  // the broken payload
  EXPECT_NE(test::read_file(dir.file("d.jsonl")).find("\"pen_valid\":true"), std::string::npos);
  const auto csv = test::run(test::bin("ceac") + " dump " + dir.file("recording.db") +
                             " --format csv --topic ceac/mocap/frame");
  EXPECT_EQ(csv.exit_code, 0) << csv.output;
  EXPECT_NE(csv.output.find("pen_m[0]"), std::string::npos) << csv.output;
  const auto tables = test::run(test::bin("ceac") + " dump " + dir.path().string() +
                                " --format csv --output " + dir.file("tables"));
  EXPECT_EQ(tables.exit_code, 3) << tables.output;
  EXPECT_TRUE(std::filesystem::exists(dir.file("tables/ceac_health_heartbeat.csv")));
  EXPECT_TRUE(std::filesystem::exists(dir.file("tables/ceac_controller_state.csv")));
  const auto bad = test::run(test::bin("ceac") + " dump " + dir.path().string() +
                             " --format csv --topic no/such");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("unknown topic 'no/such'"), std::string::npos) << bad.output;
  // JSON lines too (was exit 0, "0 samples of 0 topics"), and before any output is written.
  const auto bad_jsonl = test::run(test::bin("ceac") + " dump " + dir.path().string() +
                                   " --format jsonl --topic ceac/mocap/frame --topic no/such" +
                                   " --output " + dir.file("bad.jsonl"));
  EXPECT_EQ(bad_jsonl.exit_code, 1) << bad_jsonl.output;
  EXPECT_NE(bad_jsonl.output.find("unknown topic 'no/such'"), std::string::npos)
      << bad_jsonl.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("bad.jsonl")));
}

// `--output` naming the recording itself truncated it to 0 bytes before reading (found
// probing: an export's recording.db lost). Refused; the recording intact.
TEST(Dump, OutputNeverOverwritesTheRecording) {
  test::TempDir dir;
  make_recording(dir);
  const std::string before = test::read_file(dir.file("recording.db"));
  for (const std::string& args :
       {std::string(" --format jsonl --output ") + dir.file("recording.db"),
        std::string(" --format csv --topic ceac/mocap/frame --output ") + dir.file("recording.db"),
        std::string(" --table gaps --output ") + dir.path().string() + "/./recording.db"}) {
    const auto r = test::run(test::bin("ceac") + " dump " + dir.path().string() + args);
    EXPECT_EQ(r.exit_code, 1) << args << ": " << r.output;
    EXPECT_NE(r.output.find("is the recording"), std::string::npos) << args << ": " << r.output;
    EXPECT_EQ(test::read_file(dir.file("recording.db")), before) << args;
  }
}

// Table `gaps` (issue 17) and `logger_runs`: every column by name, JSON lines or CSV, by the API
// and by `ceac dump --table`.
TEST(Dump, GapsTable) {
  test::TempDir dir;
  {
    recording::StoreWriter store(dir.file("recording.db"));
    const int64_t run = store.begin_logger_run(100, "v");
    store.end_logger_run(run, 200);
    store.begin_logger_run(300, "v");  // a restart: a "logger" gap 200 -> 300
    recording::GapRecord g;
    g.kind = "silence";
    g.topic = "ceac/controller/state";
    g.writer_guid = std::string(32, 'a');
    g.service = "ceac-controller";
    g.host = "pi";
    g.start_ns = 1'000'000'000;
    g.end_ns = 6'000'000'000;
    g.period_s = 0.01;
    g.threshold_s = 1.0;
    g.seq_before = 10;
    g.seq_after = 511;
    g.samples_lost = 500;
    store.add_gaps({g});
  }
  const recording::StoreReader store(dir.file("recording.db"));
  std::ostringstream jsonl, csv;
  EXPECT_EQ(recording::dump_table(store, "gaps", false, jsonl), 2u);
  EXPECT_EQ(recording::dump_table(store, "gaps", true, csv), 2u);
  std::istringstream lines(jsonl.str());
  std::string first, second;
  std::getline(lines, first);
  std::getline(lines, second);
  const auto logger = nlohmann::json::parse(first), silence = nlohmann::json::parse(second);
  EXPECT_EQ(logger["kind"], "logger");
  EXPECT_EQ(logger["start_ns"], 200);
  EXPECT_EQ(logger["end_ns"], 300);
  EXPECT_EQ(silence["kind"], "silence");
  EXPECT_EQ(silence["service"], "ceac-controller");
  EXPECT_DOUBLE_EQ(silence["duration_s"].get<double>(), 5.0);
  EXPECT_EQ(silence["samples_lost"], 500);
  const std::string header =
      "id,kind,topic,writer_guid,service,host,start_ns,end_ns,duration_s,period_s,threshold_s,"
      "seq_before,seq_after,samples_lost";
  EXPECT_EQ(csv.str().substr(0, csv.str().find('\n')), header);
  EXPECT_NE(csv.str().find(",silence,ceac/controller/state," + std::string(32, 'a') +
                           ",ceac-controller,pi,1000000000,6000000000,5.0,0.01,1.0,10,511,500\n"),
            std::string::npos)
      << csv.str();
  std::ostringstream runs;
  EXPECT_EQ(recording::dump_table(store, "logger_runs", true, runs), 2u);
  EXPECT_EQ(runs.str(), "id,start_ns,stop_ns,software_version\n1,100,200,v\n2,300,0,v\n");
  EXPECT_THROW(recording::dump_table(store, "samples", false, jsonl), std::invalid_argument);

  const auto cli =
      test::run(test::bin("ceac") + " dump " + dir.path().string() + " --table gaps --format csv");
  EXPECT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_NE(cli.output.find(header), std::string::npos) << cli.output;
  EXPECT_NE(cli.output.find(",logger,,,,,200,300,"), std::string::npos) << cli.output;
  EXPECT_NE(
      test::run(test::bin("ceac") + " dump " + dir.path().string() + " --table nope").exit_code, 0);
}

// The Python snippet of docs/data-formats.md, run as a reader would: standard library only, on
// a `ceac dump` and an exported trial CSV.
TEST(Dump, DocumentedPythonSnippetReadsADumpAndATrial) {
  if (test::run("python3 -c 'import csv, json, math'").exit_code != 0)
    GTEST_SKIP() << "no python3 on this machine";
  const std::string doc = test::read_file(test::source("docs/data-formats.md"));
  const auto marker = doc.find("<!-- snippet: read_dump_and_trial");
  ASSERT_NE(marker, std::string::npos);
  const auto begin = doc.find("```python\n", marker);
  ASSERT_NE(begin, std::string::npos);
  const auto end = doc.find("```", begin + 10);
  test::TempDir dir;
  test::write_file(dir.file("read.py"), doc.substr(begin + 10, end - begin - 10));

  const int64_t t0 = 1'700'000'000'000'000'000LL, dt = 16'666'667;
  const std::string trial = "prosthesis-drawing-large-MEDIUM-2";
  {
    recording::StoreWriter store(dir.file("recording.db"));
    recording::write_schema(store);
    Codec<dds::SessionEventTopic> ev;
    Codec<dds::MocapFrameTopic> mf;
    Codec<dds::ControllerStateTopic> cs;
    const int64_t ev_id = store.topic_id(dds::SessionEventTopic::name, ev.type_name());
    const int64_t mf_id = store.topic_id(dds::MocapFrameTopic::name, mf.type_name());
    const int64_t cs_id = store.topic_id(dds::ControllerStateTopic::name, cs.type_name());
    std::vector<Record> batch;
    std::vector<uint8_t> b;
    int64_t seq = 0;
    auto add = [&](int64_t topic, int64_t t) {
      Record r;
      r.topic_id = topic;
      r.source_ns = r.receipt_ns = t;
      r.writer_guid = std::string(32, 'd');
      r.seq = ++seq;
      r.payload = b;
      batch.push_back(r);
    };
    for (int i = 0; i <= 240; ++i) {  // 4 s at 60 Hz
      mf.serialize(test::circle_frame(i, t0 + i * dt), b);
      add(mf_id, t0 + i * dt);
      cs.serialize(test::controller_state(i, t0 + i * dt - 100, i < 60 ? 0.0 : 8.0), b);
      add(cs_id, t0 + i * dt - 100);
    }
    ev.serialize(test::trial_event(test::K::kTrialStart, trial, t0), b);
    add(ev_id, t0);
    ev.serialize(test::trial_event(test::K::kTrialEnd, trial, t0 + 240 * dt), b);
    add(ev_id, t0 + 240 * dt);
    ASSERT_TRUE(store.write_batch(batch).ok);
  }
  const std::string session = dir.path().string();
  ASSERT_EQ(test::run(test::bin("ceac") + " export " + session).exit_code, 0);
  ASSERT_EQ(test::run(test::bin("ceac") + " dump " + session + " --format jsonl --output " +
                      dir.file("dump.jsonl"))
                .exit_code,
            0);
  const auto py = test::run("python3 " + dir.file("read.py") + " " + dir.file("dump.jsonl") + " " +
                            dir.file("trials/" + trial + ".csv"));
  ASSERT_EQ(py.exit_code, 0) << py.output;
  EXPECT_NE(py.output.find("mocap frames: 241 pen_x range (m): 0.150 .. 0.250"), std::string::npos)
      << py.output;
  EXPECT_NE(py.output.find("trial rows: 241 duration (s): 4.000"), std::string::npos) << py.output;
  EXPECT_NE(py.output.find("elbow active (fraction): 0.75"), std::string::npos) << py.output;
}

}  // namespace
}  // namespace ceac
