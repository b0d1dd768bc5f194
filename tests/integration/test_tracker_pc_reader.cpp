// The tracker PC's reader (deploy/tracker-pc/ceac_openvr_reader.py) end to end: the Python
// process, on the fake OpenVR bindings (tests/tracker_pc/fake_openvr), sends its UDP rows to the
// real ceac-tracker on loopback, which accepts every one and publishes the trunk angle.
#include <cmath>
#include <sstream>

#include "loop_fixture.hpp"

using namespace ceac::test;
using namespace std::chrono_literals;

namespace {

/// A 3x4 OpenVR pose, as JSON: pitched `pitch_deg` about +x (negative = forward lean), at
/// (x, 1.2, -0.1).
std::string matrix(double pitch_deg, double x) {
  const double a = pitch_deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  std::ostringstream m;
  m.precision(17);
  m << "[[1,0,0," << x << "],[0," << c << "," << -s << ",1.2],[0," << s << "," << c << ",-0.1]]";
  return m.str();
}

std::string pose(double pitch_deg, double x, bool valid = true, int result = 200,
                 bool connected = true) {
  return std::string("{\"m\":") + matrix(pitch_deg, x) +
         ",\"valid\":" + (valid ? "true" : "false") + ",\"result\":" + std::to_string(result) +
         ",\"connected\":" + (connected ? "true" : "false") + "}";
}

/// `n` frames where device 4 (the streamed tracker) has `p4` and device 3 (another tracker,
/// never streamed) stands still at x = -2.
void frames(std::ostringstream& out, int n, const std::string& p4, bool& first) {
  for (int i = 0; i < n; ++i, first = false)
    out << (first ? "" : ",") << "{\"3\":" << pose(0.0, -2.0) << ",\"4\":" << p4 << "}";
}

constexpr int kUpright = 45, kLean = 90;
constexpr uint64_t kRows = kUpright + kLean;  // the valid polls: what must reach the tracker
constexpr double kX = 0.05, kLeanDeg = 10.0;

/// SteamVR as the reader would see it: a null HMD, a controller, two trackers; device 4 upright,
/// then invalid, out of range and disconnected (holding a pose 5 m away, which must never be
/// sent), then leaning 10 deg forward; then SteamVR quits.
std::string script() {
  std::ostringstream s;
  s << "{\"devices\":[{\"index\":0,\"class\":1,\"serial\":\"NULL-HMD\",\"model\":\"Null\"},"
       "{\"index\":1,\"class\":2,\"serial\":\"CTRL\",\"model\":\"Controller\"},"
       "{\"index\":3,\"class\":3,\"serial\":\"VUT-OTHER\",\"model\":\"VIVE Ultimate Tracker\"},"
       "{\"index\":4,\"class\":3,\"serial\":\"VUT-BACK\",\"model\":\"VIVE Ultimate Tracker\"}],"
       "\"after\":\"quit\",\"frames\":[";
  bool first = true;
  frames(s, kUpright, pose(0.0, kX), first);
  frames(s, 20, pose(0.0, 5.0, false), first);
  frames(s, 20, pose(0.0, 5.0, true, 201), first);  // Running_OutOfRange
  frames(s, 20, pose(0.0, 5.0, false, 1, false), first);
  frames(s, kLean, pose(-kLeanDeg, kX), first);
  s << "]}";
  return s.str();
}

}  // namespace

class TrackerPcReader : public LoopTest {};

TEST_F(TrackerPcReader, TheTrackerAcceptsEveryRowAndNoInvalidPoseArrives) {
  cdds::Participant participant(options());
  Collector<cdds::TrunkAngleTopic> angles(participant);
  Collector<cdds::TrackerPoseTopic> poses(participant);
  Collector<cdds::HeartbeatTopic> beats(participant);
  // Real time stamps (the reader's clock) with an age bound; 0.25 s rather than the lab's
  // 0.05 s, so that a scheduling stall of this shared machine does not refuse a row.
  auto tracker =
      start_tracker({"--source", "udp", "--port", std::to_string(udp_port()), "--max-age", "0.25"});
  ASSERT_TRUE(eventually(
      [&] {
        return angles.matched() > 0 && poses.matched() > 0 &&
               !latest_counters(beats, "ceac-tracker").empty();
      },
      10s))
      << logs();

  write_file(dir_.file("script.json"), script());
  Process pc("/usr/bin/env",
             {"PYTHONPATH=" + source("tests/tracker_pc/fake_openvr"),
              "FAKE_OPENVR_SCRIPT=" + dir_.file("script.json"), "python3",
              source("deploy/tracker-pc/ceac_openvr_reader.py"), "--host", "127.0.0.1", "--port",
              std::to_string(udp_port()), "--serial", "VUT-BACK", "--rate-hz", "90", "--wait", "5"},
             dir_.file("reader.log"));
  // 195 polls at 90 Hz, then SteamVR quits: exit 3.
  ASSERT_EQ(pc.wait(30s), 3) << pc.log() << logs();

  // Exactly the valid polls reached the tracker, and it refused none of them.
  std::map<std::string, uint64_t> counters;
  ASSERT_TRUE(eventually(
      [&] {
        counters = latest_counters(beats, "ceac-tracker");
        return counters["received"] >= kRows;
      },
      10s))
      << pc.log() << logs();
  EXPECT_EQ(counters["received"], kRows);
  EXPECT_EQ(rejected_total(counters), 0u) << logs();
  EXPECT_EQ(counters["published"], kRows);

  // What arrived is device 4's pose (never the other tracker's, never the invalid one), with
  // the reader's row counter as the sequence number.
  ASSERT_TRUE(eventually([&] { return !angles.all().empty() && !poses.all().empty(); }, 5s));
  uint64_t previous = 0;
  bool have_previous = false;
  for (const auto& p : poses.all()) {
    EXPECT_NEAR(p.position_m()[0], kX, 1e-6);
    EXPECT_NEAR(p.position_m()[1], 1.2, 1e-6);
    EXPECT_NEAR(p.position_m()[2], -0.1, 1e-6);
    EXPECT_LT(p.sequence_number(), kRows);
    if (have_previous) {
      EXPECT_GT(p.sequence_number(), previous);
    }
    previous = p.sequence_number();
    have_previous = true;
  }
  // Calibrated on the first (upright) row; the last rows lean 10 deg forward: the axis mapping
  // (OpenVR's -z forward) reaches the trunk angle with its sign.
  ASSERT_TRUE(eventually(
      [&] {
        const auto all = angles.all();
        return !all.empty() && all.back().sequence_number() == kRows - 1;
      },
      5s))
      << logs();
  const auto last = angles.all().back();
  EXPECT_TRUE(last.valid());
  EXPECT_NEAR(last.phi_deg(), kLeanDeg, 1e-3);
}
