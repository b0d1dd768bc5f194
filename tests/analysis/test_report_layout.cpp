// Where the report's words sit in a figure, read from its PNG's pixels (OpenCV decodes it): a bar
// panel's legend ("natural arm (grey)" / "prosthesis (red)") above its frame, not across it, and
// its two words not over each other in the narrow panels of a three-column grid (Fig. 9).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "report/report.hpp"
#include "support.hpp"

namespace ceac::test {
namespace {

/// The longest run of dark pixels (every channel below 80: the black frame, not the grey / red
/// bars, nor the grey / red words) in each row.
std::vector<int> dark_runs(const cv::Mat& img) {
  std::vector<int> runs(static_cast<size_t>(img.rows), 0);
  for (int y = 0; y < img.rows; ++y) {
    int run = 0;
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      run = (p[0] < 80 && p[1] < 80 && p[2] < 80) ? run + 1 : 0;
      runs[static_cast<size_t>(y)] = std::max(runs[static_cast<size_t>(y)], run);
    }
  }
  return runs;
}

TEST(ReportLayout, BarLegendSitsAboveThePanelFrameNotAcrossIt) {
  TempDir dir;
  report::FigureStyle style;
  style.dpi = 150;
  const std::string names[2] = {"natural arm", "prosthesis (CEAC)"};
  report::plot_bars(dir.file("bars"), style, "completion time", "completion time (s)", names,
                    {{"FAST", {7.1, 9.3}, {0.2, 1.4}, "ns", ""}});
  const cv::Mat img = cv::imread(dir.file("bars.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  const std::vector<int> runs = dark_runs(img);
  // The frame's bottom edge: the longest dark run of the lower half; its top edge: the longest
  // of the upper half. Words drawn over the top edge break it into pieces.
  const auto half = runs.begin() + img.rows / 2;
  const int top = *std::max_element(runs.begin(), half);
  const int bottom = *std::max_element(half, runs.end());
  ASSERT_GT(bottom, img.cols / 2) << "no frame found";
  EXPECT_GE(top, bottom - 3) << "the top edge of the frame is broken (words across it)";
}

/// Pixels of the natural arm's grey words (grey 150 blended with white) inside the span of the
/// prosthesis' red words, on the red words' line: the words are written over each other. The
/// red line is the lowest above the frame (the only red ink there); its top two rows are left
/// out, where the descenders of the line above may reach.
int grey_inside_red_words(const cv::Mat& img) {
  auto red = [](const cv::Vec3b& p) { return p[2] > p[1] + 60 && p[2] > p[0] + 60; };  // BGR
  auto grey = [](const cv::Vec3b& p) {
    return std::abs(p[2] - p[1]) < 6 && std::abs(p[1] - p[0]) < 6 && p[1] > 110 && p[1] < 200;
  };
  const std::vector<int> runs = dark_runs(img);
  const int frame_top =
      static_cast<int>(std::max_element(runs.begin(), runs.begin() + img.rows / 2) - runs.begin());
  int y0 = frame_top, y1 = -1;
  std::vector<int> red_x;
  for (int y = 0; y < frame_top; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (red(img.at<cv::Vec3b>(y, x))) {
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
        red_x.push_back(x);
      }
  if (red_x.empty()) return -1;  // no red words found: the check cannot run
  std::sort(red_x.begin(), red_x.end());
  // The red words of each panel: runs of red columns less than 40 px apart.
  std::vector<std::pair<int, int>> spans{{red_x.front(), red_x.front()}};
  for (int x : red_x) {
    if (x - spans.back().second > 40) spans.push_back({x, x});
    spans.back().second = x;
  }
  int n = 0;
  for (int y = y0 + 2; y <= y1; ++y)
    for (const auto& [a, b] : spans)
      for (int x = a; x <= b; ++x) n += grey(img.at<cv::Vec3b>(y, x));
  return n;
}

TEST(ReportLayout, BarLegendWordsDoNotOverlapInAThreeColumnGrid) {
  TempDir dir;
  report::FigureStyle style;
  style.dpi = 150;
  const std::string names[2] = {"natural arm", "prosthesis (CEAC)"};
  std::vector<report::BarPanel> panels;
  for (const char* title : {"completion time (s)", "path length ratio (-)", "SPARC (-)"})
    panels.push_back({title, title, {{"all", {27.0, 48.0}, {2.0, 5.0}, "n/a", ""}}});
  report::plot_bar_panels(dir.file("grid"), style, 1, 3, panels, names);
  const cv::Mat img = cv::imread(dir.file("grid.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(grey_inside_red_words(img), 0);
  // The two-column grid keeps them side by side (one line): checked on Fig. 6's layout.
  report::plot_bar_panels(dir.file("grid2"), style, 1, 2, {panels[0], panels[1]}, names);
  EXPECT_EQ(grey_inside_red_words(cv::imread(dir.file("grid2.png"), cv::IMREAD_COLOR)), 0);
}

}  // namespace
}  // namespace ceac::test
