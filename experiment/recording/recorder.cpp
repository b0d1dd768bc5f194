#include "recording/recorder.hpp"

#include <chrono>

namespace ceac::recording {

Recorder::Recorder(StoreWriter& store, RecorderConfig config, ErrorCallback on_error)
    : store_(store), config_(config), on_error_(std::move(on_error)) {
  thread_ = std::thread([this] { run(); });
}

Recorder::~Recorder() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

bool Recorder::enqueue(Record&& record) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counters_.received;
  if (queue_.size() >= config_.max_queued ||
      queued_bytes_ + record.payload.size() > config_.max_queued_bytes) {
    ++counters_.dropped_queue_full;
    return false;
  }
  queued_bytes_ += record.payload.size();
  queue_.push_back(std::move(record));
  ++enqueued_;
  // No notify: the writer wakes on its period, which is what batches the inserts.
  return true;
}

void Recorder::flush() {
  std::unique_lock<std::mutex> lock(mutex_);
  const uint64_t target = enqueued_;
  flush_requested_ = true;
  wake_.notify_all();
  done_.wait(lock, [&] { return handled_ >= target; });
}

RecorderCounters Recorder::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  RecorderCounters c = counters_;
  c.queued = queue_.size();
  return c;
}

void Recorder::run() {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(config_.commit_period_s));
  std::vector<Record> batch;
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    if (queue_.empty()) {
      if (stop_) break;
      // Woken early only by flush() / stop; otherwise one commit per period at most.
      wake_.wait_for(lock, period, [&] { return stop_ || flush_requested_; });
      if (queue_.empty()) {
        flush_requested_ = false;
        done_.notify_all();
        continue;
      }
    }
    if (queue_.size() <= config_.max_batch) {
      batch.swap(queue_);
    } else {
      batch.assign(std::make_move_iterator(queue_.begin()),
                   std::make_move_iterator(queue_.begin() + config_.max_batch));
      queue_.erase(queue_.begin(), queue_.begin() + config_.max_batch);
    }
    size_t bytes = 0;
    for (const auto& r : batch) bytes += r.payload.size();
    queued_bytes_ -= bytes;
    lock.unlock();
    const auto started = std::chrono::steady_clock::now();
    const BatchResult result = store_.write_batch(batch);
    lock.lock();
    handled_ += batch.size();
    std::string report;
    bool notify = false;
    if (result.ok) {
      counters_.committed += result.inserted;
      counters_.duplicates += result.duplicates;
      ++counters_.batches;
      if (failing_) {
        failing_ = false;
        notify = true;
      }
    } else {
      ++counters_.write_errors;
      counters_.unstored += batch.size();
      failing_ = true;
      notify = true;
      report = result.error;
    }
    batch.clear();
    done_.notify_all();
    if (notify && on_error_) {
      lock.unlock();
      on_error_(report);
      lock.lock();
    }
    // Keep the commit rhythm: sleep the rest of the period unless a backlog is waiting.
    if (queue_.empty()) flush_requested_ = false;
    if (!stop_ && !flush_requested_ && queue_.size() < config_.max_batch) {
      const auto next = started + period;
      wake_.wait_until(lock, next, [&] { return stop_ || flush_requested_; });
    }
  }
  done_.notify_all();
}

}  // namespace ceac::recording
