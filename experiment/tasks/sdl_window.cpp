#include "tasks/sdl_window.hpp"

#include <SDL.h>

#include <stdexcept>

namespace ceac::tasks {

SdlWindow::SdlWindow(cv::Size size, const SdlWindowConfig& config) : size_(size) {
  if (SDL_InitSubSystem(SDL_INIT_VIDEO) != 0)
    throw std::runtime_error(std::string("SDL video: ") + SDL_GetError());
  const char* driver = SDL_GetCurrentVideoDriver();
  driver_ = driver ? driver : "?";
  const int x = SDL_WINDOWPOS_CENTERED_DISPLAY(config.display_index);
  Uint32 flags = SDL_WINDOW_SHOWN;
  if (config.fullscreen) flags |= SDL_WINDOW_FULLSCREEN_DESKTOP;
  window_ = SDL_CreateWindow(config.title.c_str(), x, x, size.width, size.height, flags);
  if (!window_) {
    const std::string why = SDL_GetError();
    SDL_QuitSubSystem(SDL_INIT_VIDEO);
    throw std::runtime_error("SDL window: " + why);
  }
  const Uint32 rflags = config.vsync ? SDL_RENDERER_PRESENTVSYNC : 0;
  sdl_renderer_ = SDL_CreateRenderer(window_, -1, rflags | SDL_RENDERER_ACCELERATED);
  if (!sdl_renderer_) sdl_renderer_ = SDL_CreateRenderer(window_, -1, rflags);  // software
  if (!sdl_renderer_) {
    const std::string why = SDL_GetError();
    SDL_DestroyWindow(window_);
    SDL_QuitSubSystem(SDL_INIT_VIDEO);
    throw std::runtime_error("SDL renderer: " + why);
  }
  SDL_RendererInfo info;
  if (SDL_GetRendererInfo(sdl_renderer_, &info) == 0) {
    renderer_ = info.name ? info.name : "?";
    vsync_ = (info.flags & SDL_RENDERER_PRESENTVSYNC) != 0;
  }
  // The image keeps its size; full screen scales it to the display without changing the aspect.
  SDL_RenderSetLogicalSize(sdl_renderer_, size.width, size.height);
  texture_ = SDL_CreateTexture(sdl_renderer_, SDL_PIXELFORMAT_BGR24, SDL_TEXTUREACCESS_STREAMING,
                               size.width, size.height);
  if (!texture_) {
    const std::string why = SDL_GetError();
    SDL_DestroyRenderer(sdl_renderer_);
    SDL_DestroyWindow(window_);
    SDL_QuitSubSystem(SDL_INIT_VIDEO);
    throw std::runtime_error("SDL texture: " + why);
  }
  SDL_ShowCursor(SDL_DISABLE);
}

SdlWindow::~SdlWindow() {
  if (texture_) SDL_DestroyTexture(texture_);
  if (sdl_renderer_) SDL_DestroyRenderer(sdl_renderer_);
  if (window_) SDL_DestroyWindow(window_);
  SDL_QuitSubSystem(SDL_INIT_VIDEO);
}

bool SdlWindow::present(const cv::Mat& bgr, const std::vector<cv::Rect>& changed) {
  if (bgr.type() != CV_8UC3 || bgr.size() != size_) {
    error_ = "frame size or type differs from the window's";
    return false;
  }
  auto upload = [&](const cv::Rect& r) {
    const SDL_Rect sr{r.x, r.y, r.width, r.height};
    return SDL_UpdateTexture(texture_, &sr, bgr.ptr(r.y, r.x), static_cast<int>(bgr.step)) == 0;
  };
  bool ok = true;
  if (changed.empty()) {
    ok = upload({0, 0, size_.width, size_.height});
  } else {
    for (const cv::Rect& r : changed)
      ok = upload(r & cv::Rect(0, 0, size_.width, size_.height)) && ok;
  }
  ok = SDL_RenderCopy(sdl_renderer_, texture_, nullptr, nullptr) == 0 && ok;
  SDL_RenderPresent(sdl_renderer_);
  if (!ok) error_ = SDL_GetError();
  return ok;
}

bool SdlWindow::poll_quit() {
  bool quit = false;
  SDL_Event e;
  while (SDL_PollEvent(&e)) {
    if (e.type == SDL_QUIT) quit = true;
    if (e.type == SDL_KEYDOWN && e.key.keysym.sym == SDLK_ESCAPE) quit = true;
  }
  return quit;
}

}  // namespace ceac::tasks
