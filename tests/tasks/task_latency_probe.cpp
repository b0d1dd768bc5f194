// Latency probe (not a ctest): drives a running ceac-task with a drawing trial at the real 60 Hz
// mocap rate, so that its --latency-report measures pen sample in -> frame written / shown.
//   ceac-task --config deploy/task.yaml --headless --output /tmp/t --domain 45 --latency-report
//   l.json & task_latency_probe 45 20      # domain, seconds
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <thread>

#include "contracts/contracts.hpp"
#include "dds/endpoint.hpp"
#include "tasks/geometry.hpp"
#include "util/clock.hpp"

namespace contracts = ceac::contracts;
using A = contracts::TaskAction;

namespace {

int run(int argc, char** argv) {
  namespace cdds = ceac::dds;
  cdds::ParticipantOptions options;
  options.domain_id = argc > 1 ? std::atoi(argv[1]) : 45;
  const double seconds = argc > 2 ? std::atof(argv[2]) : 20.0;
  options.name = "latency-probe";
  cdds::Participant participant(options);
  cdds::Writer<cdds::MocapFrameTopic> frames(participant);
  cdds::Writer<cdds::TaskCommandTopic> commands(participant);
  while (commands.matched() == 0 || frames.matched() == 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ceac::msg::TaskCommand c;
  c.request_id(1);
  c.action(contracts::to_string(A::kLoad));
  c.trial_id("latency");
  c.task("drawing");
  c.path("experimental_large");
  c.speed("MEDIUM");
  c.zone_feedback(true);
  commands.write(c);
  c.request_id(2);
  c.action(contracts::to_string(A::kStart));
  commands.write(c);
  const auto path = ceac::tasks::load_path(std::string(CEAC_SOURCE_DIR) +
                                           "/experiment/paths/experimental_large.csv");
  const auto t0 = std::chrono::steady_clock::now();
  for (uint64_t k = 0;
       std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds;
       ++k) {
    const auto xy = ceac::tasks::point_at(path, std::fmod(k * 0.1 / 60.0, path.length_m()));
    ceac::msg::MocapFrame f;
    f.source_id("sim");
    f.frame(k);
    f.sample_time_ns(ceac::util::wall_ns());
    f.publish_time_ns(ceac::util::wall_ns());
    f.pen_m({xy.x(), xy.y(), 0.0});
    f.pen_valid(true);
    frames.write(f);
    std::this_thread::sleep_until(t0 + std::chrono::nanoseconds((k + 1) * 16'666'667));
  }
  std::printf("sent %.0f s of 60 Hz frames\n", seconds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {  // e.g. no participant: say why instead of terminate()
    std::fprintf(stderr, "task_latency_probe: %s\n", e.what());
    return 1;
  }
}
