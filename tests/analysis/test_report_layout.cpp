// Where the report's words sit in a figure, read from its PNG's pixels (OpenCV decodes it): a bar
// panel's legend ("natural arm (grey)" / "prosthesis (red)") above its frame, not across it.
#include <gtest/gtest.h>

#include <algorithm>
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
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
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

}  // namespace
}  // namespace ceac::test
