#include "tasks/recorder.hpp"

#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace ceac::tasks {

FrameRecorder::FrameRecorder(std::string dir, RecorderConfig config)
    : dir_(std::move(dir)), config_(std::move(config)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_))
    throw std::runtime_error("cannot create output folder '" + dir_ + "': " + ec.message());
  if (!(config_.fps > 0.0)) throw std::runtime_error("recorder: fps must be > 0");
  if (!(config_.scale > 0.0 && config_.scale <= 1.0))
    throw std::runtime_error("recorder: scale must be in (0, 1]");
  worker_ = std::thread([this] { run(); });
}

FrameRecorder::~FrameRecorder() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
}

cv::Mat FrameRecorder::take_buffer(const cv::Mat& like) {
  // Called with mutex_ held.
  while (!pool_.empty()) {
    cv::Mat m = std::move(pool_.back());
    pool_.pop_back();
    if (m.size() == like.size() && m.type() == like.type()) return m;
  }
  return cv::Mat(like.size(), like.type());
}

void FrameRecorder::prefill_pool(cv::Size size) {
  // The render thread's copy into a fresh buffer first faults its pages in: 4-9 ms for a 1080p
  // frame on the development VM, several times in the first second of every trial. Here, on the
  // worker, at load, the buffers are made and touched once. Four cover an encoder that keeps up
  // (one or two frames in flight) without holding queue_frames x 6 MB for good.
  const size_t want = std::min<size_t>(4, config_.queue_frames + 2);
  size_t have = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const cv::Mat& m : pool_) have += m.size() == size && m.type() == CV_8UC3;
  }
  std::vector<cv::Mat> made;
  for (; have < want; ++have) made.emplace_back(size, CV_8UC3, cv::Scalar::all(0));
  std::lock_guard<std::mutex> lock(mutex_);
  for (cv::Mat& m : made)
    if (pool_.size() < config_.queue_frames + 2) pool_.push_back(std::move(m));
}

void FrameRecorder::begin_trial(const std::string& trial_id, cv::Size size) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Job job;
    job.kind = Kind::kBegin;
    job.name = trial_id;
    job.size = size;
    jobs_.push_back(std::move(job));
    open_ = true;
  }
  wake_.notify_one();
}

void FrameRecorder::frame(const cv::Mat& image, int64_t shown_ns) {
  Job job;
  job.kind = Kind::kFrame;
  job.t_ns = shown_ns;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!open_) return;
    ++stats_.shown;
    if (queued_frames_ < config_.queue_frames) {
      job.image = take_buffer(image);
      job.whole = kWhole;
      job.shown = kWhole;
      ++queued_frames_;
      ++stats_.whole_copies;
    } else {
      ++stats_.not_encoded;
    }
  }
  // The copy is made outside the lock: the buffer is ours until it is queued.
  if (!job.image.empty()) image.copyTo(job.image);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

bool FrameRecorder::take_delta(const ScreenDelta& delta, Job& job, bool need_shown) {
  const int shown = delta.shown;
  bool whole = false;
  size_t bytes = 0, n_patches = 0;
  std::array<bool, ScreenDelta::kCanvases> send{};
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // What to pass on: the changes of each canvas the worker has an exact copy of (or that was
    // reset); the shown canvas whole if its copy is not exact.
    for (int c = 0; c < ScreenDelta::kCanvases; ++c) {
      const ScreenDelta::Canvas& d = delta.canvases[c];
      if (!d.reset.empty()) valid_[c] = true;
      if (c == shown && !valid_[c] && need_shown) continue;  // copied whole below
      // The patches are rows of 3-byte pixels (the renderer's BGR canvases); any other image is
      // copied whole when shown.
      if (!d.rects.empty() && !(d.image && d.image->type() == CV_8UC3)) valid_[c] = false;
      send[c] = valid_[c] && !d.rects.empty();
      if (!send[c]) continue;
      for (const cv::Rect& r : d.rects) bytes += static_cast<size_t>(r.area()) * 3;
      n_patches += d.rects.size();
    }
    whole = need_shown && shown >= 0 && !valid_[shown] && delta.canvases[shown].image &&
            !delta.canvases[shown].image->empty();
    const bool fits = queued_patch_bytes_ + bytes <= config_.queue_patch_bytes &&
                      (!whole || queued_frames_ < config_.queue_frames);
    if (!fits || (need_shown && shown < 0)) {
      // Skipped: whatever this delta changed is no longer exact in the worker's copies.
      for (int c = 0; c < ScreenDelta::kCanvases; ++c)
        if (delta.canvases[c].touched()) valid_[c] = false;
      return false;
    }
    if (whole) {
      job.image = take_buffer(*delta.canvases[shown].image);
      job.whole = shown;
      ++queued_frames_;
      ++stats_.whole_copies;
      valid_[shown] = true;
    }
    queued_patch_bytes_ += bytes;
    stats_.patches += n_patches;
    stats_.patch_bytes += bytes;
    if (!pixel_pool_.empty()) {
      job.pixels = std::move(pixel_pool_.back());
      pixel_pool_.pop_back();
    }
  }
  // The copies are made outside the lock: the buffers are ours until queued.
  job.shown = need_shown ? shown : -1;
  for (int c = 0; c < ScreenDelta::kCanvases; ++c) job.resets[c] = delta.canvases[c].reset;
  if (whole) delta.canvases[shown].image->copyTo(job.image);
  job.pixels.resize(bytes);
  job.patches.reserve(n_patches);
  size_t at = 0;
  for (int c = 0; c < ScreenDelta::kCanvases; ++c) {
    if (!send[c]) continue;
    const cv::Mat& image = *delta.canvases[c].image;
    for (const cv::Rect& r : delta.canvases[c].rects) {
      const size_t row = static_cast<size_t>(r.width) * 3;
      job.patches.push_back({c, r, at});
      for (int y = 0; y < r.height; ++y, at += row)
        std::memcpy(job.pixels.data() + at,
                    image.ptr<uint8_t>(r.y + y) + static_cast<ptrdiff_t>(r.x) * 3, row);
    }
  }
  return true;
}

void FrameRecorder::frame(const ScreenDelta& delta, int64_t shown_ns) {
  Job job;
  job.kind = Kind::kFrame;
  job.t_ns = shown_ns;
  bool open = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    open = open_;
    if (open) ++stats_.shown;
  }
  if (!open) {
    // Between trials the changes still go to the worker's copies (so that the next trial's first
    // frame needs no whole copy), but make no frame.
    job.kind = Kind::kApply;
    if (take_delta(delta, job, false)) {
      std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(job));
    }
    wake_.notify_one();
    return;
  }
  if (!take_delta(delta, job, true)) {
    job = Job{};
    job.kind = Kind::kFrame;
    job.t_ns = shown_ns;
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.not_encoded;
    jobs_.push_back(std::move(job));
  } else {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

void FrameRecorder::snapshot(const std::string& name, const ScreenDelta& delta) {
  Job job;
  job.kind = Kind::kSnapshot;
  job.name = name;
  if (!take_delta(delta, job, true)) {
    // Over the bounds: the frame is copied (a snapshot is an event, a few a trial).
    job = Job{};
    job.kind = Kind::kSnapshot;
    job.name = name;
    const ScreenDelta::Canvas* c = delta.shown >= 0 ? &delta.canvases[delta.shown] : nullptr;
    if (!c || !c->image || c->image->empty()) return;
    job.image = c->image->clone();
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

void FrameRecorder::end_trial(int64_t end_ns) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!open_) return;
    Job job;
    job.kind = Kind::kEnd;
    job.t_ns = end_ns;
    jobs_.push_back(std::move(job));
    open_ = false;
  }
  wake_.notify_one();
}

void FrameRecorder::snapshot(const std::string& name, const cv::Mat& image) {
  Job job;
  job.kind = Kind::kSnapshot;
  job.name = name;
  job.image = image.clone();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

void FrameRecorder::flush() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [&] { return jobs_.empty() && !busy_; });
}

RecorderStats FrameRecorder::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void FrameRecorder::run() {
  // Lowest first: the encoder must never hold a core the render thread wants. A thread may lower
  // its own priority without privileges (SCHED_IDLE: Linux >= 2.6.39 lets it switch into it).
  bool priority_set = true;
  const auto tid = static_cast<pid_t>(::syscall(SYS_gettid));
  if (config_.worker_priority == RecorderConfig::Priority::kIdle) {
    sched_param p{};
    p.sched_priority = 0;
    priority_set = ::sched_setscheduler(tid, SCHED_IDLE, &p) == 0;
  } else if (config_.worker_priority == RecorderConfig::Priority::kNice19) {
    priority_set = ::setpriority(PRIO_PROCESS, static_cast<id_t>(tid), 19) == 0;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  stats_.worker_priority_set = priority_set;
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
    if (jobs_.empty()) break;  // stop_ with nothing left
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    busy_ = true;
    lock.unlock();
    handle(job);
    lock.lock();
    busy_ = false;
    if (job.whole >= 0) --queued_frames_;
    // A whole copy went into the worker's canvas; the buffer it replaced comes back here.
    if (job.whole >= 0 && !job.image.empty() && pool_.size() < config_.queue_frames + 2)
      pool_.push_back(std::move(job.image));
    queued_patch_bytes_ -= job.pixels.size();
    if (job.pixels.capacity() > 0 && pixel_pool_.size() < 16)
      pixel_pool_.push_back(std::move(job.pixels));
    if (jobs_.empty()) idle_.notify_all();
  }
  lock.unlock();
  if (trial_) close_trial(-1);
  lock.lock();
  idle_.notify_all();
}

const cv::Mat* FrameRecorder::picture() const {
  if (pending_canvas_ < 0 || canvases_[pending_canvas_].empty()) return nullptr;
  return &canvases_[pending_canvas_];
}

void FrameRecorder::apply(Job& job) {
  // Before the first change to the canvas the waiting picture is on: a snapshot's changes come
  // between frames, so that picture is kept aside until its slot is written.
  if (job.kind == Kind::kSnapshot && pending_slot_ >= 0 && pending_canvas_ >= 0 &&
      pending_canvas_ != kHeld) {
    bool touches = job.whole == pending_canvas_ || !job.resets[pending_canvas_].empty();
    for (const Patch& p : job.patches) touches |= p.canvas == pending_canvas_;
    if (touches) {
      canvases_[pending_canvas_].copyTo(canvases_[kHeld]);
      small_ok_[kHeld] = small_ok_[pending_canvas_];
      if (small_ok_[kHeld]) small_[pending_canvas_].copyTo(small_[kHeld]);
      pending_canvas_ = kHeld;
    }
  }
  for (int c = 0; c < ScreenDelta::kCanvases; ++c) {
    if (job.resets[c].empty()) continue;
    job.resets[c].copyTo(canvases_[c]);
    job.resets[c].release();  // the renderer may write its layer again
    small_ok_[c] = false;
  }
  if (job.whole >= 0) {
    std::swap(canvases_[job.whole], job.image);
    small_ok_[job.whole] = false;
  }
  for (const Patch& p : job.patches) {
    cv::Mat& canvas = canvases_[p.canvas];
    if ((p.rect & cv::Rect(0, 0, canvas.cols, canvas.rows)) != p.rect) continue;  // never sent
    const size_t row = static_cast<size_t>(p.rect.width) * 3;
    for (int y = 0; y < p.rect.height; ++y)
      std::memcpy(canvas.ptr<uint8_t>(p.rect.y + y) + static_cast<ptrdiff_t>(p.rect.x) * 3,
                  job.pixels.data() + p.offset + y * row, row);
    if (!small_ok_[p.canvas]) continue;
    // The video-size copy follows the same rectangle, widened to whole f x f blocks: an area
    // average by an integer factor is per block, so this is exactly the whole image resized.
    const int f = factor_;
    const int x0 = p.rect.x / f * f, y0 = p.rect.y / f * f;
    const int x1 = std::min(canvas.cols, (p.rect.x + p.rect.width + f - 1) / f * f);
    const int y1 = std::min(canvas.rows, (p.rect.y + p.rect.height + f - 1) / f * f);
    const cv::Rect block(x0 / f, y0 / f, (x1 - x0) / f, (y1 - y0) / f);
    cv::Mat dst = small_[p.canvas](block);
    cv::resize(canvas(cv::Rect(x0, y0, x1 - x0, y1 - y0)), dst, block.size(), 0, 0, cv::INTER_AREA);
  }
}

void FrameRecorder::write_slot(const cv::Mat* image) {
  const cv::Mat* video = nullptr;
  if (image && (video_.isOpened() || config_.picture_tap)) {
    if (image->size() == video_size_) {
      video = image;
    } else if (factor_ > 1 && pending_canvas_ >= 0 && image == &canvases_[pending_canvas_] &&
               image->cols == video_size_.width * factor_ &&
               image->rows == video_size_.height * factor_) {
      // Kept at video size as the patches come (apply()): resized whole only after a reset.
      if (!small_ok_[pending_canvas_]) {
        cv::resize(*image, small_[pending_canvas_], video_size_, 0, 0, cv::INTER_AREA);
        small_ok_[pending_canvas_] = true;
      }
      video = &small_[pending_canvas_];
    } else {
      // A repeated slot encodes the same scaled picture again.
      if (!scaled_current_) cv::resize(*image, scaled_, video_size_, 0, 0, cv::INTER_AREA);
      scaled_current_ = true;
      video = &scaled_;
    }
  }
  if (config_.picture_tap)
    config_.picture_tap(image ? *image : cv::Mat(), video ? *video : cv::Mat());
  if (video_.isOpened()) {
    // No picture only when the very first frame's pixels were skipped: a black slot keeps the
    // time line.
    video_.write(video ? *video : cv::Mat::zeros(video_size_, CV_8UC3));
  }
  ++next_slot_;
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.video_frames;
}

void FrameRecorder::close_trial(int64_t end_ns) {
  if (!trial_) return;
  if (pending_slot_ >= 0) {
    write_slot(picture());
    // The last picture stays on screen until the end of the trial.
    // An end far beyond the last frame is another clock's time, not a 10 s still screen.
    const int64_t max_end = next_slot_ + static_cast<int64_t>(10.0 * config_.fps);
    const int64_t end_slot =
        end_ns < 0
            ? next_slot_
            : std::min<int64_t>(max_end, std::llround((end_ns - t0_ns_) * 1e-9 * config_.fps));
    uint64_t repeats = 0;
    while (next_slot_ < end_slot) {
      write_slot(picture());
      ++repeats;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.repeated += repeats;
  }
  pending_slot_ = -1;
  pending_canvas_ = -1;
  if (video_.isOpened()) video_.release();
  if (index_.is_open()) index_.close();
  trial_ = false;
}

void FrameRecorder::handle(Job& job) {
  auto error = [&] {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.errors;
  };
  switch (job.kind) {
    case Kind::kBegin: {
      close_trial(-1);
      trial_ = true;
      shown_in_trial_ = 0;
      next_slot_ = 0;
      pending_slot_ = -1;
      pending_canvas_ = -1;
      scaled_current_ = false;
      video_size_ = {std::max(2, static_cast<int>(std::lround(job.size.width * config_.scale))),
                     std::max(2, static_cast<int>(std::lround(job.size.height * config_.scale)))};
      {
        // An integer factor (0.5 of 1920 x 1080): the video-size copies follow the patches.
        const double inv = 1.0 / config_.scale;
        const int f = static_cast<int>(std::lround(inv));
        factor_ = f >= 2 && std::abs(inv - f) < 1e-9 && job.size.width == video_size_.width * f &&
                          job.size.height == video_size_.height * f
                      ? f
                      : 0;
        small_ok_.fill(false);
      }
      if (config_.video &&
          !video_.open(dir_ + "/" + job.name + ".avi", cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                       config_.fps, video_size_, true))
        error();
      index_.open(dir_ + "/" + job.name + ".frames.csv");
      if (!index_) error();
      index_ << "frame,shown_ns,t_s,video_frame,encoded\n";
      prefill_pool(job.size);
      return;
    }
    case Kind::kFrame: {
      if (!trial_) {
        apply(job);  // the copies stay exact
        return;
      }
      if (shown_in_trial_ == 0) t0_ns_ = job.t_ns;
      const int64_t slot =
          std::max<int64_t>(0, std::llround((job.t_ns - t0_ns_) * 1e-9 * config_.fps));
      uint64_t repeats = 0, replaced = 0;
      // The waiting picture is the last frame's, on the worker's canvases as they are before this
      // frame's changes: its slots are written first.
      if (pending_slot_ >= 0 && slot > pending_slot_) {
        write_slot(picture());
        while (next_slot_ < slot) {
          write_slot(picture());
          ++repeats;
        }
      } else if (pending_slot_ >= 0) {
        ++replaced;  // a second frame in the same slot: the later one is what was on screen
      }
      apply(job);
      const bool encoded = job.shown >= 0;
      // Skipped pixels: the slot keeps the previous picture.
      if (encoded) {
        pending_canvas_ = job.shown;
        scaled_current_ = false;
      }
      pending_slot_ = std::max(pending_slot_, slot);
      if (index_)
        index_ << shown_in_trial_ << ',' << (job.t_ns) << ',' << (job.t_ns - t0_ns_) * 1e-9 << ','
               << pending_slot_ << ',' << (encoded ? 1 : 0) << '\n';
      ++shown_in_trial_;
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.repeated += repeats;
      stats_.replaced += replaced;
      return;
    }
    case Kind::kEnd:
      close_trial(job.t_ns);
      return;
    case Kind::kApply:
      apply(job);
      return;
    case Kind::kSnapshot: {
      const cv::Mat* image = &job.image;
      if (job.shown >= 0) {
        apply(job);
        image = &canvases_[job.shown];
      }
      bool ok = false;
      try {
        ok = !image->empty() && cv::imwrite(dir_ + "/" + job.name + ".png", *image);
      } catch (const cv::Exception&) {
        ok = false;
      }
      if (!ok) {
        error();
        return;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.snapshots;
      return;
    }
  }
}

}  // namespace ceac::tasks
