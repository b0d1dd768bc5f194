// `ceac whatif` on a recorded input dropout (docs/simulation.md "What-if on recordings"): where the
// export says the controller's input was stale (controller_input_fresh), the what-if elbow stops
// and the law re-seeds on the next fresh row, as control::ControlLoop does in the service; an
// export without that column keeps the bare law on every row (dropout_model none).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <utility>
#include <vector>

#include "control/trunk_controller.hpp"
#include "elbow/elbow_interface.hpp"
#include "replay/whatif.hpp"
#include "report/report.hpp"
#include "support.hpp"
#include "util/csv.hpp"

using namespace ceac;

namespace {
constexpr double kDt = 0.01;  // 100 Hz rows
constexpr int kRows = 1000;   // 10 s
// Dropout: 3-5 s the controller's input was not fresh (controller_input_fresh 0).
bool dropout(int k) { return k >= 300 && k < 500; }

// The recorded trunk: leans 0 -> 15 deg over 1-3 s (the law extends the elbow), the tracker
// drops out at 3 s (phi_deg holds 15, as the export's as-of join holds the last state), and when
// it returns at 5 s the trunk is at 25 deg; still after.
double phi_of(int k) {
  const double t = k * kDt;
  if (k >= 500) return 25.0;
  if (t < 1.0) return 0.0;
  return std::min(15.0, 7.5 * (t - 1.0));
}

// An exported session of one prosthesis reaching trial; with_status: the controller_input_fresh
// column.
std::string write_session(const test::TempDir& dir, bool with_status) {
  std::string session = dir.file(with_status ? "new" : "old");
  std::filesystem::create_directories(session + "/trials");
  std::ofstream(session + "/session.json") << "{\"session_id\": \"S\", \"stature_m\": 1.8}\n";
  std::ofstream(session + "/trials.csv")
      << "trial_id,participant,arm,task,block,size,speed,repetition,path,layout\n"
         "r1,P01,prosthesis,reaching,reaching,,,1,,\n";
  std::ofstream trial(session + "/trials/r1.csv");
  trial << "t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target,elbow_active,phi_deg,"
           "phi_ref_deg,omega_deg_s,in_zone"
        << (with_status ? ",controller_input_fresh" : "") << '\n';
  for (int k = 0; k < kRows; ++k) {
    const double phi = dropout(k) ? 15.0 : phi_of(k);
    trial << k * kDt << ",0.1,0.1,0.0," << phi << ",40,90,1,0," << phi << ",0,0,";
    if (with_status) trial << ',' << (dropout(k) ? 0 : 1);
    trial << '\n';
  }
  return session;
}

struct WhatIfRun {
  whatif::TrialResult result;
  util::CsvTable rows;
};

WhatIfRun whatif_on(const std::string& session, const test::TempDir& dir, const std::string& out) {
  whatif::Options o;
  o.mode = control::Mode::kCeac;
  o.figures = false;
  o.out_dir = dir.file(out);
  const auto results = whatif::run(session, o);
  EXPECT_EQ(results.size(), 1u);
  EXPECT_EQ(results.at(0).error, "");
  return {results.at(0), util::read_csv(dir.file(out + "/trials/r1.csv"))};
}

double cell(const util::CsvTable& t, int row, const std::string& name) {
  return t.number(static_cast<size_t>(row), t.require(name));
}
}  // namespace

TEST(WhatIfDropout, RecordedDropoutStopsTheElbowAndTheLawReseedsOnResume) {
  test::TempDir dir;
  const WhatIfRun run = whatif_on(write_session(dir, true), dir, "out");
  EXPECT_EQ(run.result.trunk_source, "phi_deg");
  EXPECT_EQ(run.result.dropout_model, "recorded");
  EXPECT_EQ(run.result.dropout_rows, 200u);
  EXPECT_NEAR(run.result.dropout_s, 2.0, 1e-9);
  const auto& rows = run.rows;
  // Before the dropout the law was extending the elbow (it is not a test of a still elbow).
  EXPECT_GT(cell(rows, 299, "whatif_omega_deg_s"), 5.0);
  const double at_stop = cell(rows, 300, "whatif_elbow_deg");
  EXPECT_LT(at_stop, 85.0);
  for (int k = 300; k < 500; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(cell(rows, k, "dropout"), 1);
    EXPECT_EQ(cell(rows, k, "whatif_omega_deg_s"), 0.0);
    EXPECT_NEAR(cell(rows, k, "whatif_elbow_deg"), at_stop, 1e-3);
  }
  // Resume on a trunk 10 deg further forward: the law re-seeds (phi_ref = phi), so the still
  // trunk commands nothing and the elbow stays where the dropout left it: no jump.
  for (int k = 500; k < kRows; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(cell(rows, k, "dropout"), 0);
    EXPECT_EQ(cell(rows, k, "whatif_omega_deg_s"), 0.0);
    EXPECT_NEAR(cell(rows, k, "whatif_elbow_deg"), at_stop, 1e-3);
  }
  const auto table = util::read_csv(dir.file("out/whatif.csv"));
  EXPECT_EQ(table.rows.at(0)[table.require("dropout_model")], "recorded");
  EXPECT_EQ(cell(table, 0, "dropout_rows"), 200);
}

TEST(WhatIfDropout, AnExportWithoutTheStatusKeepsTheBareLawOnEveryRow) {
  test::TempDir dir;
  const WhatIfRun run = whatif_on(write_session(dir, false), dir, "out");
  EXPECT_EQ(run.result.dropout_model, "none");
  EXPECT_EQ(run.result.dropout_rows, 0u);
  // Today's open loop, recomputed: the bare law on every row (held phi included), limited and
  // integrated as the service limits it, from the recorded reference.
  control::TrunkController law;
  law.calibrate(0.0);
  law.reseed(0.0);
  const hw::ElbowLimits limits;
  double elbow = 90.0, omega = 0.0;
  for (int k = 0; k < kRows; ++k) {
    const double t = k * kDt, dt = k == 0 ? 0.0 : kDt;
    elbow -= omega * dt;
    omega = hw::limited_velocity(law.update(dropout(k) ? 15.0 : phi_of(k), dt).omega_deg_s, elbow,
                                 limits);
    SCOPED_TRACE(t);
    ASSERT_NEAR(cell(run.rows, k, "whatif_elbow_deg"), elbow, 2e-3);
    ASSERT_NEAR(cell(run.rows, k, "whatif_omega_deg_s"), omega, 2e-3);
  }
  // ...which keeps moving through the dropout and jumps on resume: what the model removes.
  EXPECT_LT(cell(run.rows, 499, "whatif_elbow_deg"), cell(run.rows, 300, "whatif_elbow_deg") - 1.0);
  EXPECT_GT(cell(run.rows, 501, "whatif_omega_deg_s"), 20.0);
}

namespace {
/// Columns of a figure holding pixels of the shading's colour (PLplot colour 10: 215, 215, 215).
std::vector<int> shaded_columns(const std::string& png) {
  const cv::Mat image = cv::imread(png, cv::IMREAD_COLOR);
  EXPECT_FALSE(image.empty()) << png;
  std::vector<int> columns;
  for (int x = 0; x < image.cols; ++x) {
    int n = 0;
    for (int y = 0; y < image.rows; ++y) n += image.at<cv::Vec3b>(y, x) == cv::Vec3b(215, 215, 215);
    if (n > image.rows / 4) columns.push_back(x);  // a band over the height, not a stray pixel
  }
  return columns;
}
}  // namespace

TEST(WhatIfDropout, TheFigureShadesTheRecordedDropoutAndNothingElse) {
  test::TempDir dir;
  whatif::Options o;
  o.mode = control::Mode::kCeac;
  o.figures = true;
  o.out_dir = dir.file("fig_new");
  ASSERT_EQ(whatif::run(write_session(dir, true), o).at(0).error, "");
  const cv::Mat image = cv::imread(dir.file("fig_new/figures/r1.png"), cv::IMREAD_COLOR);
  const std::vector<int> band = shaded_columns(dir.file("fig_new/figures/r1.png"));
  ASSERT_FALSE(band.empty()) << "no shaded band";
  // One band, without a hole, where the dropout is: 3-5 s of a 0-10 s trial, so its centre is
  // near the middle of the plot and it is a fifth of the plot wide (the plot: ~70-90 % of the
  // figure's width).
  EXPECT_EQ(band.back() - band.front() + 1, static_cast<int>(band.size())) << "not one band";
  const double centre = (band.front() + band.back()) / 2.0 / image.cols;
  const double width = static_cast<double>(band.size()) / image.cols;
  EXPECT_GT(centre, 0.3);
  EXPECT_LT(centre, 0.65);
  EXPECT_GT(width, 0.2 * 0.65);
  EXPECT_LT(width, 0.2 * 0.95);
  // An export without the status has no dropout to shade.
  o.out_dir = dir.file("fig_old");
  ASSERT_EQ(whatif::run(write_session(dir, false), o).at(0).error, "");
  EXPECT_TRUE(shaded_columns(dir.file("fig_old/figures/r1.png")).empty());
}

TEST(ReportSpans, ARunOfRowsLastsUntilTheNextRow) {
  const std::vector<double> t = {0, 1, 2, 3, 4, 5};
  using Spans = std::vector<std::pair<double, double>>;
  EXPECT_EQ(report::spans_where(t, {false, true, true, false, false, true}),
            (Spans{{1, 3}, {5, 5}}));
  EXPECT_EQ(report::spans_where(t, {true, false, false, false, false, false}), (Spans{{0, 1}}));
  EXPECT_TRUE(report::spans_where(t, std::vector<bool>(6, false)).empty());
  EXPECT_THROW(report::spans_where(t, {true}), std::invalid_argument);
}
