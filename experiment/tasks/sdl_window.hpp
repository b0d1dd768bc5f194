#pragma once
// The lab display through SDL2 (what Pygame, the paper's display, uses): a window (full screen on
// the lab PC) with an accelerated renderer and vertical sync, so a frame is shown whole at the
// next refresh. Each frame uploads only the rectangles the renderer changed into a streaming
// texture. Headless CI runs it with SDL_VIDEODRIVER=dummy or offscreen (no vsync there).
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

struct SDL_Window;
struct SDL_Renderer;
struct SDL_Texture;

namespace ceac::tasks {

struct SdlWindowConfig {
  std::string title = "ceac-task";
  bool fullscreen = true;
  bool vsync = true;
  int display_index = 0;  ///< which monitor (the participant's)
};

class SdlWindow {
 public:
  /// Opens the window; throws std::runtime_error with SDL's reason.
  SdlWindow(cv::Size size, const SdlWindowConfig& config);
  ~SdlWindow();
  SdlWindow(const SdlWindow&) = delete;
  SdlWindow& operator=(const SdlWindow&) = delete;

  /// Uploads `changed` (all of it if empty) of the BGR image and presents; with vsync this
  /// returns after the flip. Returns false if SDL reported an error (see error()).
  bool present(const cv::Mat& bgr, const std::vector<cv::Rect>& changed);
  /// Handles window events; true once the window was asked to close or ESC was pressed.
  bool poll_quit();

  const std::string& driver() const { return driver_; }      ///< SDL video driver
  const std::string& renderer() const { return renderer_; }  ///< SDL render driver
  bool vsync() const { return vsync_; }                      ///< the renderer reported PRESENTVSYNC
  const std::string& error() const { return error_; }

 private:
  SDL_Window* window_ = nullptr;
  SDL_Renderer* sdl_renderer_ = nullptr;
  SDL_Texture* texture_ = nullptr;
  cv::Size size_;
  std::string driver_, renderer_, error_;
  bool vsync_ = false;
};

}  // namespace ceac::tasks
