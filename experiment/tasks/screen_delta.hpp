#pragma once
// What a renderer changed in its images since it was last asked, so that a copy of the screen
// kept elsewhere (the recorder's, on its own thread) can follow it by copying a few small
// rectangles instead of the whole frame.
//
// The renderer draws into a few persistent images ("canvases": the two drawing composites, the
// reaching / calibration frame, the blank frame) and each frame shows one of them. For each
// canvas the delta says whether it was reset (made a copy of `reset`, an image the renderer
// never writes again while anyone else holds it) and which rectangles were drawn since. Every
// pixel that changed since the last delta is inside a rectangle or, after a reset, differs
// from `reset` only inside a rectangle; the rectangles' pixels are read from `image` when the
// delta is taken (they are the current ones).
#include <array>
#include <opencv2/core.hpp>
#include <vector>

namespace ceac::tasks {

struct ScreenDelta {
  static constexpr int kCanvases = 4;
  struct Canvas {
    const cv::Mat* image = nullptr;  ///< the renderer's image (valid until its next render)
    cv::Mat reset;                   ///< not empty: the canvas became a copy of this, then...
    std::vector<cv::Rect> rects;     ///< ... these regions were drawn
    bool touched() const { return !reset.empty() || !rects.empty(); }
  };
  std::array<Canvas, kCanvases> canvases;
  int shown = -1;  ///< the canvas the last frame shows (-1: nothing rendered yet)
};

}  // namespace ceac::tasks
