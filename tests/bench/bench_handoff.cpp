// How a trunk sample reaches the control loop's thread (issue 15, item 2): the controller's
// hand-off (a DataReaderListener pushes into util::InboundQueue and rings a util::Doorbell; the
// loop waits on the doorbell and drains) against a Fast DDS WaitSet on the loop's own thread
// (it waits on the reader's data-available StatusCondition and takes the samples itself).
// Two participants of this process on loopback UDP (the platform's transport), the TrunkAngle
// type and QoS without a deadline (as the controller's reader), one topic per variant; blocks
// of samples alternate between the variants so that both see the same machine. Latency: just
// before write() -> the sample in hand on the loop thread. Prints one JSON document.
//   bench_handoff [samples_per_block=2000] [blocks=6] [rate_hz=1000] [domain=7]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "util/clock.hpp"
#include "util/guarded_main.hpp"
#include "util/inbound_queue.hpp"
#include "util/percentile.hpp"

namespace {

namespace dds = ceac::dds;
namespace fdds = ceac::dds::fdds;
namespace msg = ceac::msg;
namespace util = ceac::util;
using util::percentile;
using Trunk = dds::TrunkAngleTopic;

constexpr double kLoopPeriodS = 0.005;  // the controller's default loop period (200 Hz)

/// One sample per period, paced on the monotonic clock; publish_time_ns = just before write().
void write_block(dds::Writer<Trunk>& writer, int samples, double rate_hz, uint64_t first_seq) {
  const int64_t period_ns = static_cast<int64_t>(1e9 / rate_hz);
  const int64_t start = util::monotonic_ns();
  msg::TrunkAngle s;
  s.source_id("bench");
  s.valid(true);
  for (int i = 0; i < samples; ++i) {
    const int64_t due = start + i * period_ns;
    while (util::monotonic_ns() < due) {
      const int64_t left = due - util::monotonic_ns();
      if (left > 200'000) std::this_thread::sleep_for(std::chrono::nanoseconds(left - 100'000));
    }
    s.sequence_number(first_seq + static_cast<uint64_t>(i));
    s.phi_deg(0.01 * i);
    s.publish_time_ns(util::wall_ns());
    writer.write(s);
  }
}

/// The controller's way: listener -> InboundQueue + Doorbell -> the loop thread drains.
class ListenerHandoff {
 public:
  ListenerHandoff(dds::Participant& p, const std::string& topic)
      : queue_(64, &bell_),
        reader_(
            p,
            [this](const msg::TrunkAngle& s, const fdds::SampleInfo&) {
              queue_.push({s.sequence_number(), s.publish_time_ns()});
            },
            no_deadline(), topic) {}
  int32_t matched() const { return reader_.matched(); }
  /// On the loop thread: until `count` samples from `first_seq` on arrived (or 2 s of silence).
  std::vector<double> receive(uint64_t first_seq, int count) {
    std::vector<double> us;
    std::vector<Item> batch;
    batch.reserve(64);
    int64_t last = util::monotonic_ns();
    while (static_cast<int>(us.size()) < count && util::monotonic_ns() - last < 2'000'000'000) {
      bell_.wait_for(std::chrono::duration<double>(kLoopPeriodS));
      const int64_t now = util::wall_ns();
      batch.clear();
      queue_.drain(batch);
      for (const auto& it : batch)
        if (it.seq >= first_seq) us.push_back(static_cast<double>(now - it.publish_ns) * 1e-3);
      if (!batch.empty()) last = util::monotonic_ns();
    }
    return us;
  }

 private:
  struct Item {
    uint64_t seq;
    int64_t publish_ns;
  };
  static dds::EndpointOptions no_deadline() {
    dds::EndpointOptions o;
    o.deadline_s = 0.0;
    return o;
  }
  util::Doorbell bell_;
  util::InboundQueue<Item> queue_;
  dds::Reader<Trunk> reader_;
};

/// A WaitSet on the loop thread: no listener; the loop takes the samples itself.
class WaitSetHandoff {
 public:
  WaitSetHandoff(dds::Participant& p, const std::string& topic) : participant_(p) {
    dds::EndpointOptions o;
    o.deadline_s = 0.0;
    reader_ = p.subscriber()->create_datareader(p.topic<Trunk::pubsub>(topic),
                                                dds::reader_qos(p, topic.c_str(), Trunk::qos, o));
    if (reader_ == nullptr) throw dds::DdsError("cannot create the WaitSet reader on " + topic);
    reader_->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
    if (waitset_.attach_condition(reader_->get_statuscondition()) != dds::ReturnCode_t::RETCODE_OK)
      throw dds::DdsError("cannot attach the reader's condition to the WaitSet");
  }
  ~WaitSetHandoff() {
    waitset_.detach_condition(reader_->get_statuscondition());
    participant_.subscriber()->delete_datareader(reader_);
  }
  WaitSetHandoff(const WaitSetHandoff&) = delete;
  WaitSetHandoff& operator=(const WaitSetHandoff&) = delete;
  int32_t matched() const {
    fdds::SubscriptionMatchedStatus st;
    reader_->get_subscription_matched_status(st);
    return st.current_count;
  }
  std::vector<double> receive(uint64_t first_seq, int count) {
    std::vector<double> us;
    fdds::ConditionSeq active;
    msg::TrunkAngle s;
    fdds::SampleInfo info;
    const auto timeout = dds::to_duration(kLoopPeriodS);
    int64_t last = util::monotonic_ns();
    while (static_cast<int>(us.size()) < count && util::monotonic_ns() - last < 2'000'000'000) {
      waitset_.wait(active, timeout);
      bool any = false;
      while (reader_->take_next_sample(&s, &info) == dds::ReturnCode_t::RETCODE_OK) {
        const int64_t now = util::wall_ns();
        any = true;
        if (info.valid_data && s.sequence_number() >= first_seq)
          us.push_back(static_cast<double>(now - s.publish_time_ns()) * 1e-3);
      }
      if (any) last = util::monotonic_ns();
    }
    return us;
  }

 private:
  dds::Participant& participant_;
  fdds::DataReader* reader_ = nullptr;
  fdds::WaitSet waitset_;
};

nlohmann::json summary(const std::vector<double>& us, const std::vector<double>& block_p50s,
                       int sent) {
  return {{"samples", us.size()},          {"sent", sent},
          {"p50_us", percentile(us, 0.5)}, {"p99_us", percentile(us, 0.99)},
          {"max_us", percentile(us, 1.0)}, {"block_p50_us", block_p50s}};
}

int run(int argc, char** argv) {
  const int samples = argc > 1 ? std::max(10, std::atoi(argv[1])) : 2000;
  const int blocks = argc > 2 ? std::max(2, std::atoi(argv[2])) : 6;
  const double rate_hz = argc > 3 ? std::max(1.0, std::atof(argv[3])) : 1000.0;
  const int domain = argc > 4 ? std::atoi(argv[4]) : 7;

  dds::ParticipantOptions wo;
  wo.domain_id = domain;
  wo.name = "bench-handoff-writer";
  dds::Participant writer_side(wo);
  dds::ParticipantOptions ro = wo;
  ro.name = "bench-handoff-loop";
  dds::Participant loop_side(ro);
  const std::string listener_topic = "bench/handoff/listener", waitset_topic = "bench/handoff/ws";
  dds::Writer<Trunk> to_listener(writer_side, {}, listener_topic);
  dds::Writer<Trunk> to_waitset(writer_side, {}, waitset_topic);
  ListenerHandoff listener(loop_side, listener_topic);
  WaitSetHandoff waitset(loop_side, waitset_topic);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while ((listener.matched() == 0 || waitset.matched() == 0 || to_listener.matched() == 0 ||
          to_waitset.matched() == 0) &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (listener.matched() == 0 || waitset.matched() == 0)
    throw std::runtime_error("bench_handoff: the readers did not match in 20 s");

  std::vector<double> all[2], block_p50[2];
  int sent[2] = {0, 0};
  uint64_t seq = 1;
  for (int b = 0; b < blocks; ++b) {
    const int v = b % 2;  // 0: listener + doorbell, 1: WaitSet
    const uint64_t first = seq;
    std::vector<double> got;
    std::thread loop(
        [&] { got = v == 0 ? listener.receive(first, samples) : waitset.receive(first, samples); });
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the loop is waiting
    write_block(v == 0 ? to_listener : to_waitset, samples, rate_hz, first);
    loop.join();
    seq += static_cast<uint64_t>(samples);
    sent[v] += samples;
    block_p50[v].push_back(percentile(got, 0.5));
    all[v].insert(all[v].end(), got.begin(), got.end());
  }
  nlohmann::json out = {
      {"benchmark",
       "write() -> sample on the loop thread: listener + InboundQueue + Doorbell vs "
       "WaitSet on the loop thread"},
      {"rate_hz", rate_hz},
      {"samples_per_block", samples},
      {"blocks", blocks},
      {"listener_doorbell", summary(all[0], block_p50[0], sent[0])},
      {"waitset", summary(all[1], block_p50[1], sent[1])}};
  const double l50 = percentile(all[0], 0.5), w50 = percentile(all[1], 0.5);
  out["waitset_over_listener_p50"] = l50 > 0 ? w50 / l50 : 0.0;
  out["waitset_over_listener_p99"] =
      percentile(all[0], 0.99) > 0 ? percentile(all[1], 0.99) / percentile(all[0], 0.99) : 0.0;
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return util::guarded_main("bench_handoff", run, argc, argv); }
