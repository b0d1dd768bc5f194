#include "tasks/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace ceac::tasks {

FrameRecorder::FrameRecorder(std::string dir, RecorderConfig config)
    : dir_(std::move(dir)), config_(config) {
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
      ++queued_frames_;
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
  std::unique_lock<std::mutex> lock(mutex_);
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
    if (job.kind == Kind::kFrame && !job.image.empty()) {
      --queued_frames_;
      if (pool_.size() < config_.queue_frames + 2) pool_.push_back(std::move(job.image));
    }
    if (jobs_.empty()) idle_.notify_all();
  }
  lock.unlock();
  if (trial_) close_trial(-1);
  lock.lock();
  idle_.notify_all();
}

void FrameRecorder::write_slot(const cv::Mat& image) {
  if (video_.isOpened() && image.empty()) {
    // Only when the very first frame's pixels were skipped: a black slot keeps the time line.
    video_.write(cv::Mat::zeros(video_size_, CV_8UC3));
  } else if (video_.isOpened()) {
    if (config_.scale < 1.0) {
      cv::resize(image, scaled_, video_size_, 0, 0, cv::INTER_AREA);
      video_.write(scaled_);
    } else {
      video_.write(image);
    }
  }
  ++next_slot_;
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.video_frames;
}

void FrameRecorder::close_trial(int64_t end_ns) {
  if (!trial_) return;
  if (pending_slot_ >= 0) {
    write_slot(pending_);
    // The last picture stays on screen until the end of the trial.
    // An end far beyond the last frame is another clock's time, not a 10 s still screen.
    const int64_t max_end = next_slot_ + static_cast<int64_t>(10.0 * config_.fps);
    const int64_t end_slot =
        end_ns < 0
            ? next_slot_
            : std::min<int64_t>(max_end, std::llround((end_ns - t0_ns_) * 1e-9 * config_.fps));
    uint64_t repeats = 0;
    while (next_slot_ < end_slot) {
      write_slot(pending_);
      ++repeats;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.repeated += repeats;
  }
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
      pending_.release();
      video_size_ = {std::max(2, static_cast<int>(std::lround(job.size.width * config_.scale))),
                     std::max(2, static_cast<int>(std::lround(job.size.height * config_.scale)))};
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
      if (!trial_) return;
      if (shown_in_trial_ == 0) t0_ns_ = job.t_ns;
      const int64_t slot =
          std::max<int64_t>(0, std::llround((job.t_ns - t0_ns_) * 1e-9 * config_.fps));
      uint64_t repeats = 0, replaced = 0;
      if (pending_slot_ >= 0 && slot > pending_slot_) {
        write_slot(pending_);
        while (next_slot_ < slot) {
          write_slot(pending_);
          ++repeats;
        }
      } else if (pending_slot_ >= 0) {
        ++replaced;  // a second frame in the same slot: the later one is what was on screen
      }
      if (!job.image.empty()) job.image.copyTo(pending_);
      pending_slot_ = std::max(pending_slot_, slot);
      if (index_)
        index_ << shown_in_trial_ << ',' << (job.t_ns) << ',' << (job.t_ns - t0_ns_) * 1e-9 << ','
               << pending_slot_ << ',' << (job.image.empty() ? 0 : 1) << '\n';
      ++shown_in_trial_;
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.repeated += repeats;
      stats_.replaced += replaced;
      return;
    }
    case Kind::kEnd:
      close_trial(job.t_ns);
      return;
    case Kind::kSnapshot: {
      bool ok = false;
      try {
        ok = cv::imwrite(dir_ + "/" + job.name + ".png", job.image);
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
