#include "dds/health.hpp"

#include <unistd.h>

#include <algorithm>

#include "util/clock.hpp"

namespace ceac::dds {

namespace {
std::string hostname() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof(buffer) - 1) != 0) return "unknown";
  return buffer;
}
}  // namespace

HealthReporter::HealthReporter(Participant& participant, std::string service, double period_s)
    : writer_(std::make_unique<Writer<HeartbeatTopic>>(participant)),
      service_(std::move(service)),
      host_(hostname()),
      period_s_(period_s),
      start_ns_(util::monotonic_ns()) {
  sink_ = [this](const msg::Heartbeat& beat) { writer_->write(beat); };
  start();
}

HealthReporter::HealthReporter(Sink sink, std::string service, double period_s)
    : sink_(std::move(sink)),
      service_(std::move(service)),
      host_(hostname()),
      period_s_(period_s),
      start_ns_(util::monotonic_ns()) {
  start();
}

void HealthReporter::start() {
  thread_ = std::thread([this] { run(); });
}

HealthReporter::~HealthReporter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  StatusChange stopping;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping = {msg::SERVICE_STOPPING, detail_};
  }
  publish(&stopping);
  // The last beat says the service stopped on purpose: let the (reliable) writer deliver it
  // before it is deleted, at most 0.5 s (with DDS-Security it was lost on exit).
  if (writer_) writer_->native()->wait_for_acknowledgments(to_duration(0.5));
}

void HealthReporter::set_status(msg::ServiceStatus status, std::string detail) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (status == status_ && detail == detail_) return;
    status_ = status;
    detail_ = std::move(detail);
    if (pending_.size() >= kMaxPendingChanges) {
      // Keep the faults: drop the oldest change that is not one (or the oldest of all).
      auto victim = std::find_if(pending_.begin(), pending_.end(), [](const StatusChange& c) {
        return c.status != msg::SERVICE_FAULT;
      });
      pending_.erase(victim != pending_.end() ? victim : pending_.begin());
      status_changes_dropped_.fetch_add(1);
    }
    pending_.push_back({status_, detail_});
  }
  status_changes_.fetch_add(1);
  wake_.notify_one();
}

msg::ServiceStatus HealthReporter::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

void HealthReporter::set_counter(const std::string& name, uint64_t value) {
  std::lock_guard<std::mutex> lock(mutex_);
  counters_[name] = value;
}

void HealthReporter::add_counter(const std::string& name, uint64_t delta) {
  std::lock_guard<std::mutex> lock(mutex_);
  counters_[name] += delta;
}

void HealthReporter::add_counter_source(const std::string& name,
                                        const std::atomic<uint64_t>* value) {
  std::lock_guard<std::mutex> lock(mutex_);
  counter_sources_.emplace_back(name, value);
}

void HealthReporter::set_loop(const util::LoopSnapshot& loop) {
  std::lock_guard<std::mutex> lock(mutex_);
  loop_ = loop;
}

void HealthReporter::publish_now() { publish(); }

void HealthReporter::publish(const StatusChange* change) {
  msg::Heartbeat beat;
  beat.service(service_);
  beat.host(host_);
  beat.pid(static_cast<uint32_t>(getpid()));
  beat.uptime_ns(util::monotonic_ns() - start_ns_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    beat.status(change ? change->status : status_);
    beat.detail(change ? change->detail : detail_);
    CounterMap counters = counters_;
    for (const auto& [name, source] : counter_sources_)
      counters[name] = source->load(std::memory_order_relaxed);
    for (const auto& [name, value] : counters) {
      msg::Counter counter;
      counter.name(name);
      counter.value(value);
      beat.counters().push_back(counter);
    }
    msg::LoopStats& loop = beat.loop();
    loop.iterations(loop_.iterations);
    loop.period_target_s(loop_.period_target_s);
    loop.period_mean_s(loop_.period_mean_s);
    loop.period_p99_s(loop_.period_p99_s);
    loop.period_max_s(loop_.period_max_s);
    loop.overruns(loop_.overruns);
  }
  // Outside the state mutex: a write that blocks stalls only the heartbeat's own thread.
  std::lock_guard<std::mutex> lock(publish_mutex_);
  beat.sequence_number(sequence_.load() + 1);
  beat.wall_time_ns(util::wall_ns());
  sink_(beat);
  sequence_.fetch_add(1);
}

void HealthReporter::run() {
  const auto period = std::chrono::duration<double>(period_s_);
  auto next_beat = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    if (!pending_.empty()) {
      const StatusChange change = std::move(pending_.front());
      pending_.pop_front();
      lock.unlock();
      publish(&change);
      lock.lock();
      continue;
    }
    if (std::chrono::steady_clock::now() >= next_beat) {
      lock.unlock();
      publish();
      lock.lock();
      next_beat = std::chrono::steady_clock::now() +
                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      continue;
    }
    wake_.wait_until(lock, next_beat, [this] { return stop_ || !pending_.empty(); });
  }
}

void InputHealth::update(int64_t last_sample_mono_ns, int64_t now_mono_ns) {
  if (last_sample_mono_ns == 0) return;
  const State state =
      now_mono_ns - last_sample_mono_ns > quiet_after_ns_ ? State::kQuiet : State::kFlowing;
  if (state == state_) return;
  state_ = state;
  if (state == State::kQuiet)
    health_.set_status(msg::SERVICE_DEGRADED, quiet_);
  else
    health_.set_status(msg::SERVICE_OK, flowing_);
}

}  // namespace ceac::dds
