#include "dds/clock_probe.hpp"

#include <unistd.h>

#include <chrono>

#include "util/clock.hpp"

namespace ceac::dds {

std::string local_hostname() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof(buffer) - 1) != 0) return "unknown";
  return buffer;
}

ClockResponder::ClockResponder(Participant& participant, std::string host, clock::WallClock clock)
    : host_(std::move(host)),
      clock_(clock),
      writer_(participant),
      reader_(participant, [this](const msg::TimeRequest& r, const fdds::SampleInfo&) {
        // t2 as close to the arrival as the listener gets; the answer is the thread's.
        queue_.push(Pending{r, clock_.now_ns()});
      }) {
  thread_ = std::thread([this] { run(); });
}

ClockResponder::~ClockResponder() {
  stop_ = true;
  bell_.ring();
  thread_.join();
}

void ClockResponder::run() {
  std::vector<Pending> batch;
  batch.reserve(queue_.capacity());
  while (!stop_) {
    bell_.wait_for(std::chrono::milliseconds(200));
    batch.clear();
    queue_.drain(batch);
    for (const Pending& p : batch) {
      msg::TimeResponse r;
      r.host(host_);
      r.requester(p.request.requester());
      r.sequence_number(p.request.sequence_number());
      r.t1_ns(p.request.t1_ns());
      r.t2_ns(p.t2_ns);
      r.t3_ns(clock_.now_ns());
      if (writer_.write(r)) answered_.fetch_add(1);
    }
  }
}

ClockProber::ClockProber(Participant& participant, std::string requester, clock::WallClock clock,
                         Options options)
    : requester_(std::move(requester)),
      clock_(clock),
      options_(std::move(options)),
      requests_(participant),
      offsets_(options_.publish_offsets ? std::make_unique<Writer<ClockOffsetTopic>>(participant)
                                        : nullptr),
      responses_(participant, [this](const msg::TimeResponse& r, const fdds::SampleInfo&) {
        if (r.requester() != requester_) return;  // another prober's answer
        queue_.push(Answer{r, clock_.now_ns(), util::monotonic_ns()});
      }) {
  if (options_.reference_host.empty()) options_.reference_host = local_hostname();
  if (options_.period_s <= 0) options_.period_s = 1.0;
  thread_ = std::thread([this] { run(); });
}

ClockProber::~ClockProber() {
  stop_ = true;
  bell_.ring();
  thread_.join();
}

void ClockProber::take(const Answer& a) {
  const clock::ProbeTimes p{a.response.t1_ns(), a.response.t2_ns(), a.response.t3_ns(), a.t4_ns};
  clock::OffsetEstimate estimate;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Host& h = hosts_.try_emplace(a.response.host(), Host{clock::OffsetEstimator(options_.window)})
                  .first->second;
    ++h.responses;
    h.last_mono_ns = a.arrival_mono_ns;
    if (!h.estimator.add(p).ok()) return;
    estimate = h.estimator.estimate();
  }
  if (!offsets_) return;
  msg::ClockOffset o;
  o.host(a.response.host());
  o.reference_host(options_.reference_host);
  o.measured_time_ns(estimate.measured_ns);
  o.offset_ns(estimate.offset_ns);
  o.round_trip_ns(estimate.round_trip_ns);
  o.samples(static_cast<uint32_t>(estimate.samples));
  offsets_->write(o);
}

void ClockProber::run() {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(options_.period_s));
  auto next_send = std::chrono::steady_clock::now();
  std::vector<Answer> batch;
  batch.reserve(queue_.capacity());
  uint64_t sequence = 0;
  while (!stop_) {
    if (std::chrono::steady_clock::now() >= next_send) {
      msg::TimeRequest r;
      r.requester(requester_);
      r.sequence_number(++sequence);
      r.t1_ns(clock_.now_ns());
      if (requests_.write(r)) sent_.fetch_add(1);
      next_send += period;
      if (next_send < std::chrono::steady_clock::now())
        next_send = std::chrono::steady_clock::now() + period;  // after a stall: no burst
    }
    bell_.wait_for(std::min<std::chrono::steady_clock::duration>(
        next_send - std::chrono::steady_clock::now(), std::chrono::milliseconds(200)));
    batch.clear();
    queue_.drain(batch);
    for (const Answer& a : batch) take(a);
  }
}

std::vector<HostClock> ClockProber::hosts() const {
  std::vector<HostClock> out;
  const int64_t now = util::monotonic_ns();
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [name, h] : hosts_) {
    HostClock c;
    c.host = name;
    c.estimate = h.estimator.estimate();
    c.last = h.estimator.last();
    c.responses = h.responses;
    c.refused = h.estimator.refused();
    c.last_response_age_s = h.responses ? util::ns_to_s(now - h.last_mono_ns) : -1.0;
    out.push_back(c);
  }
  return out;
}

}  // namespace ceac::dds
