// `ceac export` with the Pi's clock off the laptop's: the recorded ClockOffset samples put the
// controller's states (published on the Pi) on the laptop's clock before they are lined up with
// the laptop's mocap frames.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "recording/codec.hpp"
#include "recording/export.hpp"
#include "recording/store.hpp"
#include "support.hpp"
#include "synthetic.hpp"

using namespace ceac;
using recording::Codec;
using recording::Record;

namespace {
constexpr int64_t kT0 = 1'700'000'000'000'000'000LL;
constexpr int64_t kDt = 16'666'667;  // 60 Hz
constexpr int64_t kHour = 3'600'000'000'000LL;
const std::string kLaptop = std::string(24, 'a') + "00000001";
const std::string kPi = std::string(24, 'b') + "00000001";
const char* kTrial = "prosthesis-drawing-large-MEDIUM-2";

struct Recording {
  int64_t pi_offset_ns = 0;    ///< the Pi's clock - the laptop's
  bool record_offsets = true;  ///< the reference ceac-clock ran
};

/// Frames (laptop) at kT0 + i kDt, i = -60..360; the controller (Pi) turns the elbow on from
/// its state 100, published 0.5 us before frame 100, stamped on the Pi's clock. Trial [kT0,
/// kT0 + 300 kDt]. Returns the index of the first frame row with elbow_active = 1 (-1: none).
int first_active_row(const Recording& rec, nlohmann::json* export_json = nullptr) {
  test::TempDir dir;
  {
    recording::StoreWriter store(dir.file("recording.db"));
    Codec<dds::SessionEventTopic> ev;
    Codec<dds::MocapFrameTopic> mf;
    Codec<dds::ControllerStateTopic> cs;
    Codec<dds::HeartbeatTopic> hb;
    Codec<dds::ClockOffsetTopic> co;
    const int64_t ev_id = store.topic_id(dds::SessionEventTopic::name, ev.type_name());
    const int64_t mf_id = store.topic_id(dds::MocapFrameTopic::name, mf.type_name());
    const int64_t cs_id = store.topic_id(dds::ControllerStateTopic::name, cs.type_name());
    const int64_t hb_id = store.topic_id(dds::HeartbeatTopic::name, hb.type_name());
    const int64_t co_id = store.topic_id(dds::ClockOffsetTopic::name, co.type_name());
    std::vector<Record> batch;
    int64_t seq = 0;
    std::vector<uint8_t> b;
    auto add = [&](int64_t id, const std::string& guid, int64_t source_ns) {
      Record r;
      r.topic_id = id;
      r.source_ns = source_ns;
      r.receipt_ns = source_ns + 1000;
      r.writer_guid = guid;
      r.seq = ++seq;
      r.payload = b;
      batch.push_back(std::move(r));
    };
    for (const auto& [guid, host] : {std::pair{kLaptop, "laptop"}, std::pair{kPi, "pi"}}) {
      msg::Heartbeat h;
      h.service(std::string("svc-") + host);
      h.host(host);
      hb.serialize(h, b);
      add(hb_id, guid, kT0 - 5 * kDt);
    }
    if (rec.record_offsets)
      for (int64_t at : {kT0 - 120 * kDt, kT0 + 180 * kDt}) {
        msg::ClockOffset o;
        o.host("pi");
        o.reference_host("laptop");
        o.measured_time_ns(at);
        o.offset_ns(rec.pi_offset_ns);
        o.round_trip_ns(400'000);
        o.samples(8);
        co.serialize(o, b);
        add(co_id, kLaptop, at);
      }
    for (int i = -60; i <= 360; ++i) {
      const int64_t t = kT0 + i * kDt;
      mf.serialize(test::circle_frame(static_cast<uint64_t>(i) + 60, t), b);
      add(mf_id, kLaptop, t);
      const int64_t pi_t = t - 500 + rec.pi_offset_ns;
      cs.serialize(test::controller_state(static_cast<uint64_t>(i) + 60, pi_t, i < 100 ? 0 : 12.5),
                   b);
      add(cs_id, kPi, pi_t);
    }
    ev.serialize(test::trial_event(test::K::kTrialStart, kTrial, kT0), b);
    add(ev_id, kLaptop, kT0);
    ev.serialize(test::trial_event(test::K::kTrialEnd, kTrial, kT0 + 300 * kDt,
                                   {{"completion_time_s", 4.9}, {"result", "finished"}}),
                 b);
    add(ev_id, kLaptop, kT0 + 300 * kDt);
    EXPECT_TRUE(store.write_batch(batch).ok);
  }
  recording::ExportOptions options;
  options.session_dir = dir.path().string();
  options.source_dir = CEAC_SOURCE_DIR;
  recording::export_session(options);
  if (export_json) *export_json = nlohmann::json::parse(test::read_file(dir.file("export.json")));
  std::ifstream trial(dir.file(std::string("trials/") + kTrial + ".csv"));
  std::string line;
  std::getline(trial, line);  // header; elbow_active is the 9th column
  for (int row = 0; std::getline(trial, line); ++row) {
    size_t pos = 0;
    for (int c = 0; c < 8; ++c) pos = line.find(',', pos) + 1;
    if (line.compare(pos, 1, "1") == 0) return row;
  }
  return -1;
}
}  // namespace

TEST(ExportClocks, SameClockLinesUpAtTheFrameOfTheChange) {
  EXPECT_EQ(first_active_row({0, true}), 100);
}

TEST(ExportClocks, PiFortyMillisecondsAheadIsPutOnTheLaptopClock) {
  nlohmann::json j;
  EXPECT_EQ(first_active_row({40'000'000, true}, &j), 100);
  EXPECT_EQ(j["clocks"]["reference_host"], "laptop");
  EXPECT_DOUBLE_EQ(j["clocks"]["hosts"]["pi"]["offset_max_ms"].get<double>(), 40.0);
}

TEST(ExportClocks, PiAnHourBehindIsPutOnTheLaptopClock) {
  EXPECT_EQ(first_active_row({-kHour, true}), 100);
}

// Without the recorded offsets the states stay on the Pi's clock (the change shows 3 frames
// late at +40 ms, never at -1 h) and the export says why.
TEST(ExportClocks, WithoutOffsetsNothingIsCorrectedAndTheExportSaysSo) {
  nlohmann::json j;
  EXPECT_EQ(first_active_row({40'000'000, false}, &j), 103);
  bool warned = false;
  for (const auto& w : j["warnings"])
    warned = warned || w.get<std::string>().find("no clock offset recorded") != std::string::npos;
  EXPECT_TRUE(warned) << j["warnings"].dump();
  EXPECT_EQ(first_active_row({-kHour, false}), -1);
}
