// `ceac report` end to end on a small exported study: two sessions (natural, prosthesis).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "analysis/trial.hpp"
#include "figure_checks.hpp"
#include "support.hpp"
#include "util/csv.hpp"

using ceac::test::bin;
using ceac::test::run;
using ceac::test::TempDir;
using ceac::test::write_file;

namespace {
ceac::analysis::Trial synthetic(bool reaching, double slowness, double offset_m) {
  ceac::analysis::Trial t;
  const double duration = reaching ? 37.0 : 6.0 * slowness;
  for (int i = 0; i < static_cast<int>(duration * 60); ++i) {
    const double time = i / 60.0;
    const double s = std::clamp((time - 0.5) / (duration - 1.5), 0.0, 1.0);
    const int target =
        reaching ? (time < 1 ? 0 : std::min(9, 1 + static_cast<int>((time - 1) / 4))) : 0;
    t.t_s.push_back(time);
    t.x_m.push_back(reaching ? 0.05 * target : 0.2 * (1 - std::cos(M_PI * s)) / 2 - 0.002);
    t.y_m.push_back(offset_m + (reaching ? 0.01 * std::sin(time) : 0.0));
    t.z_m.push_back(reaching ? 0.2 : 0.0);
    t.trunk_deg.push_back(5 * std::sin(time / slowness));
    t.shoulder_deg.push_back(20 + 10 * s);
    t.elbow_deg.push_back(90 - 30 * s);
    t.target.push_back(target);
    t.extra_cells.emplace_back();
  }
  return t;
}

void make_session(const std::filesystem::path& dir, const std::string& arm, double offset_m) {
  std::filesystem::create_directories(dir / "trials");
  write_file((dir / "session.json").string(),
             "{\"participant\": \"P01\", \"arm\": \"" + arm + "\"}\n");
  write_file((dir / "path.csv").string(), "x,y\n0,0\n0.2,0\n");
  std::string list = "trial_id,participant,arm,task,size,speed,repetition,path\n";
  int k = 0;
  for (const char* speed : {"SLOW", "MEDIUM", "FAST"})
    for (int rep = 1; rep <= 3; ++rep) {
      const std::string id = arm + "_d" + std::to_string(k++);
      const double slowness = speed[0] == 'S' ? 3 : speed[0] == 'M' ? 2 : 1;
      ceac::analysis::write_trial((dir / "trials" / (id + ".csv")).string(),
                                  synthetic(false, slowness + 0.1 * rep, offset_m + 0.0002 * rep));
      list += id + ",P01," + arm + ",drawing,large," + speed + "," + std::to_string(rep) +
              ",path.csv\n";
    }
  ceac::analysis::write_trial((dir / "trials" / (arm + "_r1.csv")).string(), synthetic(true, 1, 0));
  list += arm + "_r1,P01," + arm + ",reaching,,,1,\n";
  write_file((dir / "trials.csv").string(), list);
}
}  // namespace

TEST(ReportCli, MetricsStatsFiguresAndPage) {
  TempDir dir;
  make_session(dir.path() / "nat", "natural", 0.001);
  make_session(dir.path() / "pro", "prosthesis", 0.003);
  const auto out = dir.path() / "out";
  auto r = run(bin("ceac") + " report --out " + out.string() + " " + (dir.path() / "nat").string() +
               " " + (dir.path() / "pro").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("20/20"), std::string::npos) << r.output;  // the progress bar
  const auto metrics = ceac::util::read_csv((out / "metrics.csv").string());
  ASSERT_EQ(metrics.rows.size(), 20u);
  // Drawing precision is the y offset: 1.2..1.6 mm natural, 3.2..3.6 mm prosthesis.
  const size_t arm = *metrics.find("arm"), precision = *metrics.find("precision_mm");
  for (size_t i = 0; i < metrics.rows.size(); ++i) {
    if (metrics.rows[i][precision].empty()) continue;
    const double p = metrics.number(i, precision);
    if (metrics.rows[i][arm] == "natural")
      EXPECT_NEAR(p, 1.4, 0.25);
    else
      EXPECT_NEAR(p, 3.4, 0.25);
  }
  const auto stats = ceac::test::read_file((out / "stats.json").string());
  EXPECT_NE(stats.find("\"precision_mm\": ["), std::string::npos) << stats;
  EXPECT_NE(stats.find("\"stars\": \"***\""), std::string::npos);
  const auto html = ceac::test::read_file((out / "index.html").string());
  size_t images = 0;
  for (size_t pos = 0; (pos = html.find("<img src=\"", pos)) != std::string::npos; ++pos) {
    const size_t start = pos + 10;
    const auto png = out / html.substr(start, html.find('"', start) - start);
    EXPECT_GT(std::filesystem::file_size(png), 1000u) << png;
    ++images;
  }
  EXPECT_GE(images, 10u);
}

TEST(ReportCli, MalformedTrialListNamesFileAndLine) {
  TempDir dir;
  make_session(dir.path() / "s", "natural", 0.001);
  write_file(
      (dir.path() / "s" / "trials.csv").string(),
      "trial_id,participant,arm,task,size,speed,repetition,path\nx,P,natural,draw,L,S,1,p\n");
  auto r = run(bin("ceac") + " report --no-figures --out " + dir.file("o") + " " + dir.file("s"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("trials.csv:2:4"), std::string::npos) << r.output;
}

// The same session twice (a glob and its name, or a backup copy) doubled every trial in the
// statistics with exit 0. Refused, naming both.
TEST(ReportCli, ASessionGivenTwiceIsRefused) {
  TempDir dir;
  make_session(dir.path() / "nat", "natural", 0.001);
  make_session(dir.path() / "pro", "prosthesis", 0.003);
  const std::string nat = dir.file("nat"), pro = dir.file("pro");
  auto r = run(bin("ceac") + " report --no-figures --out " + dir.file("o") + " " + nat + " " + pro +
               " " + dir.path().string() + "/./nat");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("the same session directory as " + nat), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("o/metrics.csv")));
  // A copy: another directory, the same session id in its session.json.
  for (const char* s : {"nat", "pro"})
    write_file(dir.file(std::string(s) + "/session.json"),
               std::string("{\"session_id\": \"P01-") + s + "\", \"participant\": \"P01\"}\n");
  std::filesystem::copy(nat, dir.file("nat_backup"), std::filesystem::copy_options::recursive);
  r = run(bin("ceac") + " report --no-figures --out " + dir.file("o") + " " + nat + " " + pro +
          " " + dir.file("nat_backup"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("session 'P01-nat' is also " + nat), std::string::npos) << r.output;
  r = run(bin("ceac") + " report --no-figures --out " + dir.file("o") + " " + nat + " " + pro);
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

namespace {
// PNG width and height from its IHDR chunk.
std::pair<uint32_t, uint32_t> png_size(const std::string& file) {
  const std::string b = ceac::test::read_file(file);
  auto be32 = [&](size_t at) {
    return (uint32_t(uint8_t(b[at])) << 24) | (uint32_t(uint8_t(b[at + 1])) << 16) |
           (uint32_t(uint8_t(b[at + 2])) << 8) | uint32_t(uint8_t(b[at + 3]));
  };
  return b.size() > 24 ? std::make_pair(be32(16), be32(20)) : std::make_pair(0u, 0u);
}
}  // namespace

// Issue 19: the three formats at a journal column's size, labels in words, the paper's composite
// figures named after it, groups by name, n/a where no test can run.
TEST(ReportCli, JournalFiguresInThreeFormats) {
  TempDir dir;
  make_session(dir.path() / "nat", "natural", 0.001);
  make_session(dir.path() / "pro", "prosthesis", 0.003);
  const auto out = dir.path() / "out";
  auto r =
      run(bin("ceac") + " report --format png,svg,pdf --column-mm 85 --dpi 300 --out " +
          out.string() + " " + (dir.path() / "nat").string() + " " + (dir.path() / "pro").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name :
       {"fig6_drawing_performance", "fig7_drawing_posture", "fig9_reaching_performance",
        "fig10_reaching_kinematics", "bars_drawing_precision_mm", "angles_P01_natural_large"})
    for (const char* ext : {".png", ".svg", ".pdf"}) {
      const auto f = out / "figures" / (std::string(name) + ext);
      ASSERT_TRUE(std::filesystem::exists(f)) << f;
      EXPECT_GT(std::filesystem::file_size(f), 1000u) << f;
    }
  // A column is 85 mm: 1004 px at 300 dpi; a composite grid two columns, 2008 px.
  EXPECT_EQ(png_size((out / "figures/angles_P01_natural_large.png").string()).first, 1004u);
  EXPECT_EQ(png_size((out / "figures/fig6_drawing_performance.png").string()).first, 2008u);
  // The PDF page in points: 2 x 85 mm = 481.9 pt.
  const std::string pdf =
      ceac::test::read_file((out / "figures/fig6_drawing_performance.pdf").string());
  EXPECT_NE(pdf.find("/MediaBox [ 0 0 482"), std::string::npos) << pdf.substr(0, 600);
  const std::string svg =
      ceac::test::read_file((out / "figures/fig6_drawing_performance.svg").string());
  EXPECT_NE(svg.find("width=\"482"), std::string::npos) << svg.substr(0, 400);
  // Cairo draws the text as glyph outlines: the SVG names what it shows in <title> and <desc>.
  std::string error;
  const std::string words =
      ceac::test::svg_words((out / "figures/fig6_drawing_performance.svg").string(), &error);
  EXPECT_EQ(words.rfind("fig6_drawing_performance\n", 0), 0u) << error << words;
  EXPECT_NE(words.find("\nnatural arm\nprosthesis (CEAC)\n"), std::string::npos) << words;
  EXPECT_NE(words.find("completion time (s)"), std::string::npos) << words;
  const std::string angles =
      ceac::test::svg_words((out / "figures/angles_P01_natural_large.svg").string());
  EXPECT_NE(angles.find("joint angle from its start (deg)"), std::string::npos) << angles;
  // Groups by name, n/a for the single reaching round per arm (the figures' text is drawn as
  // glyph outlines: checked by eye, docs/figures/).
  const auto html = ceac::test::read_file((out / "index.html").string());
  EXPECT_NE(html.find("Fig. 6: drawing performance"), std::string::npos);
  EXPECT_NE(html.find("mean±sd (n) natural"), std::string::npos);
  EXPECT_EQ(html.find("(n) A "), std::string::npos);
  const auto stats = ceac::test::read_file((out / "stats.json").string());
  EXPECT_NE(stats.find("\"stars\": \"n/a\""), std::string::npos);
  // The paper's order in the statistics: SLOW, MEDIUM, FAST.
  const auto slow = stats.find("\"speed\": \"SLOW\""), medium = stats.find("\"speed\": \"MEDIUM\""),
             fast = stats.find("\"speed\": \"FAST\"");
  EXPECT_LT(slow, medium);
  EXPECT_LT(medium, fast);
  auto bad = run(bin("ceac") + " report --format png,gif --out " + out.string() + " " +
                 (dir.path() / "nat").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("'gif' is not one of png, svg, pdf"), std::string::npos);
}

namespace {
// A forward-and-back line on experiment/paths/line_20cm.csv (y -0.1 -> 0.1 -> -0.1 m) in 8 s,
// the pen lifted by `lift_m` on the return; with the motor's command columns if `motor`.
ceac::analysis::Trial line_trial(double lift_m, bool motor, double trunk_back_deg) {
  ceac::analysis::Trial t;
  if (motor) t.extra_names = {"elbow_active", "phi_deg", "phi_ref_deg", "omega_deg_s"};
  for (int i = 0; i < 8 * 60; ++i) {
    const double time = i / 60.0, phase = 2 * M_PI * time / 8;
    t.t_s.push_back(time);
    t.x_m.push_back(0.0);
    t.y_m.push_back(-0.1 + 0.2 * (1 - std::cos(phase)) / 2);
    t.z_m.push_back(time > 4 ? lift_m * std::sin(phase - M_PI) : 0.0);
    t.trunk_deg.push_back(10 * std::sin(phase) - trunk_back_deg * (time > 4 ? 1 : 0));
    t.shoulder_deg.push_back(20 + 5 * std::sin(phase));
    t.elbow_deg.push_back(90 - 20 * std::sin(phase / 2));
    t.target.push_back(0);
    const double omega = std::fabs(std::sin(phase)) > 0.5 ? 20 * std::sin(phase) : 0.0;
    t.extra_cells.push_back(
        motor ? std::vector<std::string>{omega != 0 ? "1" : "0", "0", "0", std::to_string(omega)}
              : std::vector<std::string>{});
  }
  return t;
}

// One session with the three line trials (natural, CCC, CEAC) and one reaching round per arm
// with the layout copied as `ceac export` copies it.
void make_line_session(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir / "trials");
  std::filesystem::create_directories(dir / "paths");
  std::filesystem::create_directories(dir / "layouts");
  write_file((dir / "session.json").string(), "{\"participant\": \"P01\"}\n");
  std::filesystem::copy_file(ceac::test::source("experiment/paths/line_20cm.csv"),
                             dir / "paths/line_20cm.csv");
  std::filesystem::copy_file(ceac::test::source("experiment/layouts/reaching_main.csv"),
                             dir / "layouts/reaching_main.csv");
  // Listed natural first: the figure puts them in the paper's order all the same.
  std::string list =
      "trial_id,participant,arm,task,size,speed,repetition,path,layout,"
      "controller_mode\n";
  const struct {
    const char *id, *arm, *mode;
    double lift, back;
  } lines[] = {{"line_nat", "natural", "", 0.0, 0.0},
               {"line_ceac", "prosthesis", "ceac", 0.0, 0.0},
               {"line_ccc", "prosthesis", "ccc", 0.02, 8.0}};
  for (const auto& l : lines) {
    ceac::analysis::write_trial((dir / "trials" / (std::string(l.id) + ".csv")).string(),
                                line_trial(l.lift, l.mode[0] != 0, l.back));
    list += std::string(l.id) + ",P01," + l.arm + ",drawing,line,SLOW,1,paths/line_20cm.csv,," +
            l.mode + "\n";
  }
  for (const char* arm : {"natural", "prosthesis"}) {
    ceac::analysis::write_trial((dir / "trials" / (std::string(arm) + "_r1.csv")).string(),
                                synthetic(true, 1, 0));
    list += std::string(arm) + "_r1,P01," + arm + ",reaching,,,1,,layouts/reaching_main.csv," +
            (arm[0] == 'p' ? "ceac" : "") + "\n";
  }
  write_file((dir / "trials.csv").string(), list);
}
}  // namespace

// Issue 19: the paper's Fig. 3 (a recorded line trial per arm) and Fig. 8 (3-D reaching paths
// with the layout's targets), in every requested format, valid, naming what they draw.
TEST(ReportCli, LineAndReachingFiguresOfThePaper) {
  TempDir dir;
  make_line_session(dir.path() / "s");
  const auto out = dir.path() / "out";
  auto r = run(bin("ceac") + " report --format png,svg,pdf --dpi 150 --out " + out.string() + " " +
               (dir.path() / "s").string());
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.output;  // 3: a trial not analysable
  const std::string fig3 = (out / "figures/fig3_line_demonstration_P01").string(),
                    fig8 = (out / "figures/fig8_reaching_paths_P01").string();
  for (const std::string& base : {fig3, fig8}) {
    for (const char* ext : {".png", ".svg", ".pdf"}) {
      ASSERT_TRUE(std::filesystem::exists(base + ext)) << base + ext;
      EXPECT_GT(std::filesystem::file_size(base + ext), 1000u) << base + ext;
    }
    EXPECT_TRUE(ceac::test::is_png(base + ".png")) << base;
    EXPECT_TRUE(ceac::test::is_pdf(base + ".pdf")) << base;
  }
  // Fig. 3: three columns on two journal columns (2 x 88 mm at 150 dpi = 1039 px).
  EXPECT_EQ(png_size(fig3 + ".png").first, 1039u);
  std::string error;
  const std::string w3 = ceac::test::svg_words(fig3 + ".svg", &error);
  ASSERT_FALSE(w3.empty()) << error;
  const size_t ccc = w3.find("\nCCC\n"), ceac = w3.find("\nCEAC\n"),
               natural = w3.find("\nnatural arm\n");
  ASSERT_NE(ccc, std::string::npos) << w3;
  ASSERT_NE(ceac, std::string::npos) << w3;
  ASSERT_NE(natural, std::string::npos) << w3;
  EXPECT_LT(ccc, ceac);  // the paper's order, not the session's
  EXPECT_LT(ceac, natural);
  EXPECT_NE(w3.find("line, participant P01"), std::string::npos) << w3;
  EXPECT_NE(w3.find("\nA at -10.0 cm\nB at 10.0 cm\nB' at 15.0 cm"), std::string::npos)
      << w3;  // the path file's marks
  EXPECT_TRUE(ceac::test::svg_strokes_colour(fig3 + ".svg", 130, 60, 170));  // CCC
  EXPECT_TRUE(ceac::test::svg_strokes_colour(fig3 + ".svg", 170, 0, 40));    // CEAC
  EXPECT_TRUE(ceac::test::svg_strokes_colour(fig3 + ".svg", 30, 80, 220));   // natural
  // Fig. 8: both arms, the nine targets of the copied layout (not estimated from the pen).
  const std::string w8 = ceac::test::svg_words(fig8 + ".svg", &error);
  ASSERT_FALSE(w8.empty()) << error;
  for (int k = 1; k <= 9; ++k)
    EXPECT_NE(w8.find("\nT" + std::to_string(k)), std::string::npos) << k << "\n" << w8;
  EXPECT_NE(w8.find("natural arm, natural_r1"), std::string::npos) << w8;
  EXPECT_NE(w8.find("prosthesis (CEAC), prosthesis_r1"), std::string::npos) << w8;
  EXPECT_EQ(w8.find("pen at acquisition"), std::string::npos) << w8;
  EXPECT_TRUE(ceac::test::svg_strokes_colour(fig8 + ".svg", 30, 80, 220));    // natural blue
  EXPECT_TRUE(ceac::test::svg_strokes_colour(fig8 + ".svg", 220, 30, 30));    // prosthesis red
  EXPECT_TRUE(ceac::test::svg_strokes_colour(fig8 + ".svg", 150, 150, 150));  // grey targets
  // The page shows them in the paper's order.
  const auto html = ceac::test::read_file((out / "index.html").string());
  const size_t f3 = html.find("Fig. 3: the line demonstration"), f8 = html.find("Fig. 8:");
  ASSERT_NE(f3, std::string::npos);
  ASSERT_NE(f8, std::string::npos);
  EXPECT_LT(f3, f8);
  EXPECT_NE(html.find("figures/fig3_line_demonstration_P01.png"), std::string::npos);

  // Without the layout in the session the targets are placed where the pen acquired them, and
  // the figure says so.
  std::filesystem::remove(dir.path() / "s/layouts/reaching_main.csv");
  r = run(bin("ceac") + " report --format svg --out " + (dir.path() / "o2").string() + " " +
          (dir.path() / "s").string());
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.output;
  const std::string est =
      ceac::test::svg_words((dir.path() / "o2/figures/fig8_reaching_paths_P01.svg").string());
  EXPECT_NE(est.find("pen at acquisition"), std::string::npos) << est;
  EXPECT_NE(est.find("\nT9"), std::string::npos) << est;
}
