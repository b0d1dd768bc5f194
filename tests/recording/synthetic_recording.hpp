#pragma once
// A synthetic recording written straight into a store, as the logger would have recorded it:
// session events, mocap frames, controller states and trunk angles on made-up times. Shared by the
// export tests.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "recording/codec.hpp"
#include "recording/gaps.hpp"
#include "recording/store.hpp"
#include "synthetic.hpp"

namespace ceac::test {

constexpr int64_t kT0 = 1'700'000'000'000'000'000LL;  ///< the recordings' start (ns)
constexpr int64_t kSecond = 1'000'000'000LL;
constexpr int64_t kFrame = 16'666'667;  ///< 60 Hz (ns)

/// A synthetic recording written straight into a store.
class Recording {
 public:
  explicit Recording(const std::string& db) : store_(db) {
    ev_ = store_.topic_id(dds::SessionEventTopic::name, ev.type_name());
    mf_ = store_.topic_id(dds::MocapFrameTopic::name, mf.type_name());
    cs_ = store_.topic_id(dds::ControllerStateTopic::name, cs.type_name());
    ta_ = store_.topic_id(dds::TrunkAngleTopic::name, ta.type_name());
  }
  ~Recording() { EXPECT_TRUE(store_.write_batch(batch_).ok); }

  void event(K kind, const std::string& trial, int64_t t,
             nlohmann::json extra = nlohmann::json::object(),
             const std::string& session = "S-P01") {
    auto e = trial_event(kind, trial, t, std::move(extra));
    e.session_id(session);
    ev.serialize(e, bytes_);
    add(ev_, t);
  }
  void session_start(int64_t t, const std::string& session = "S-P01") {
    msg::SessionEvent e;
    e.session_id(session);
    e.kind("session_start");
    e.detail(nlohmann::json{{"participant", "P01"}}.dump());
    ev.serialize(e, bytes_);
    add(ev_, t);
  }
  /// Frames every 1/60 s in [from, to].
  void frames(int64_t from, int64_t to) {
    for (int64_t t = from; t <= to; t += kFrame) {
      mf.serialize(circle_frame(++frame_, t), bytes_);
      add(mf_, t);
    }
  }
  /// Controller states every 10 ms in [from, to] with this mode and gain.
  void controller(int64_t from, int64_t to, const std::string& mode, double gain) {
    for (int64_t t = from; t <= to; t += kSecond / 100) {
      auto s = controller_state(++state_, t, mode == "locked" ? 0.0 : 5.0);
      s.mode(mode);
      s.status(mode == "locked" ? msg::CONTROLLER_LOCKED : msg::CONTROLLER_RUNNING);
      s.deadzone_deg(2.0);
      s.cutoff_hz(0.1);
      s.gain_per_s(gain);
      cs.serialize(s, bytes_);
      add(cs_, t);
    }
  }
  /// Trunk angles every 10 ms in [from, to] under calibration `id`.
  void trunk(int64_t from, int64_t to, uint32_t id) {
    for (int64_t t = from; t <= to; t += kSecond / 100) {
      msg::TrunkAngle a;
      a.source_id("vive");
      a.sample_time_ns(t);
      a.phi_deg(3.0);
      a.valid(true);
      a.calibration_id(id);
      ta.serialize(a, bytes_);
      add(ta_, t);
    }
  }
  /// A completed trial: trial_start at `from`, trial_end at `to`.
  void trial(const std::string& id, int64_t from, int64_t to) {
    event(K::kTrialStart, id, from);
    event(K::kTrialEnd, id, to);
  }
  /// A gap record of `topic` in [from, to], as the logger writes it.
  void gap(const std::string& kind, const std::string& topic, int64_t from, int64_t to,
           int64_t samples_lost = -1) {
    recording::GapRecord g;
    g.kind = kind;
    g.topic = topic;
    g.writer_guid = std::string(32, 'c');
    g.service = "ceac-controller";
    g.host = "pi";
    g.start_ns = from;
    g.end_ns = to;
    g.samples_lost = samples_lost;
    store_.add_gaps({g});
  }
  recording::StoreWriter& store() { return store_; }

 private:
  void add(int64_t topic, int64_t t) {
    recording::Record r;
    r.topic_id = topic;
    r.source_ns = t;
    r.receipt_ns = t + 1000;
    r.writer_guid = std::string(32, 'c');
    r.seq = ++seq_;
    r.payload = bytes_;
    batch_.push_back(std::move(r));
  }
  recording::StoreWriter store_;
  recording::Codec<dds::SessionEventTopic> ev;
  recording::Codec<dds::MocapFrameTopic> mf;
  recording::Codec<dds::ControllerStateTopic> cs;
  recording::Codec<dds::TrunkAngleTopic> ta;
  int64_t ev_ = 0, mf_ = 0, cs_ = 0, ta_ = 0, seq_ = 0;
  uint64_t frame_ = 0, state_ = 0;
  std::vector<uint8_t> bytes_;
  std::vector<recording::Record> batch_;
};

}  // namespace ceac::test
