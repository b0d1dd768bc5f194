#include "dds/health.hpp"

#include <unistd.h>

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
    : writer_(participant),
      service_(std::move(service)),
      host_(hostname()),
      period_s_(period_s),
      start_ns_(util::monotonic_ns()) {
  thread_ = std::thread([this] { run(); });
}

HealthReporter::~HealthReporter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    status_ = msg::SERVICE_STOPPING;
    publish_locked();
  }
  wake_.notify_all();
  thread_.join();
}

void HealthReporter::set_status(msg::ServiceStatus status, std::string detail) {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool changed = status != status_ || detail != detail_;
  status_ = status;
  detail_ = std::move(detail);
  if (changed) publish_locked();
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

void HealthReporter::set_loop(const util::LoopSnapshot& loop) {
  std::lock_guard<std::mutex> lock(mutex_);
  loop_ = loop;
}

void HealthReporter::publish_now() {
  std::lock_guard<std::mutex> lock(mutex_);
  publish_locked();
}

void HealthReporter::publish_locked() {
  msg::Heartbeat beat;
  beat.service(service_);
  beat.host(host_);
  beat.pid(static_cast<uint32_t>(getpid()));
  beat.sequence_number(sequence_.fetch_add(1) + 1);
  beat.wall_time_ns(util::wall_ns());
  beat.uptime_ns(util::monotonic_ns() - start_ns_);
  beat.status(status_);
  beat.detail(detail_);
  for (const auto& [name, value] : counters_) {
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
  writer_.write(beat);
}

void HealthReporter::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    publish_locked();
    wake_.wait_for(lock, std::chrono::duration<double>(period_s_), [this] { return stop_; });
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
