#include "recording/recorder.hpp"

#include <chrono>

namespace ceac::recording {

Recorder::Recorder(StoreWriter& store, RecorderConfig config, ErrorCallback on_error)
    : store_(store),
      config_(std::move(config)),
      on_error_(std::move(on_error)),
      detector_(config_.gaps) {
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

void Recorder::describe_participant(const std::string& prefix, const std::string& service,
                                    const std::string& host, bool stopping) {
  std::lock_guard<std::mutex> lock(gaps_mutex_);
  detector_.describe_participant(prefix, service, host);
  if (stopping) detector_.participant_stopped(prefix);
}

size_t Recorder::silent_streams(int64_t now_ns) const {
  std::lock_guard<std::mutex> lock(gaps_mutex_);
  return detector_.silent(now_ns);
}

// On the writer thread, after the batch's commit: the batch is in enqueue order, which for one
// stream (one reader) is its receipt order.
void Recorder::detect_gaps(const std::vector<Record>& batch) {
  if (config_.gap_topics.empty()) return;
  std::vector<GapRecord> gaps;
  {
    std::lock_guard<std::mutex> lock(gaps_mutex_);
    for (const Record& r : batch) {
      auto topic = config_.gap_topics.find(r.topic_id);
      if (topic == config_.gap_topics.end()) continue;
      if (auto gap = detector_.on_sample(topic->second, r.writer_guid, r.seq, r.receipt_ns))
        gaps.push_back(std::move(*gap));
    }
    for (GapRecord& g : detector_.take_ready()) gaps.push_back(std::move(g));
  }
  store_gaps(gaps);
}

void Recorder::store_gaps(const std::vector<GapRecord>& gaps) {
  if (gaps.empty()) return;
  std::string error;
  try {
    store_.add_gaps(gaps);
  } catch (const StoreError& e) {
    error = e.what();
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (error.empty()) {
      counters_.gaps += gaps.size();
    } else {
      ++counters_.write_errors;
      failing_ = true;  // the next successful commit reports the recovery
    }
  }
  if (!error.empty() && on_error_) on_error_(error);
}

bool Recorder::close_gaps(int64_t now_ns) {
  flush();
  std::vector<GapRecord> open;
  {
    std::lock_guard<std::mutex> lock(gaps_mutex_);
    open = detector_.take_ready();
    for (GapRecord& g : detector_.close(now_ns)) open.push_back(std::move(g));
  }
  const uint64_t errors_before = counters().write_errors;
  // The writer thread is idle (flushed, no producers): the store is this thread's now.
  store_gaps(open);
  return counters().write_errors == errors_before;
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
    detect_gaps(batch);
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
