// The logger's cost per recorded sample: a ceac-logger (the binary given, so that two builds can
// be compared) records N TaskStates (a reliable KEEP_ALL writer: none lost) written at 5000/s;
// prints the logger's CPU time (user + system, /proc) and the wall time until all are committed.
//   bench_logger <ceac-logger> [samples=200000] [domain=139]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "dds/endpoint.hpp"
#include "logger_harness.hpp"
#include "recording/codec.hpp"
#include "recording/store.hpp"
#include "support.hpp"
#include "synthetic.hpp"
#include "util/clock.hpp"
#include "util/guarded_main.hpp"

namespace {

/// utime + stime of a process (s).
double cpu_s(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string f;
  unsigned long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && fields >> f; ++i) {
    if (i == 14) utime = std::stoul(f);
    if (i == 15) stime = std::stoul(f);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

int run(int argc, char** argv) {
  namespace dds = ceac::dds;
  namespace msg = ceac::msg;
  namespace test = ceac::test;
  namespace recording = ceac::recording;
  namespace util = ceac::util;
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_logger <ceac-logger> [samples] [domain]\n");
    return 2;
  }
  const int samples = argc > 2 ? std::atoi(argv[2]) : 200000;
  const int domain = argc > 3 ? std::atoi(argv[3]) : 139;
  test::TempDir dir;
  test::Process logger(argv[1], {"--db", dir.file("bench.db"), "--domain", std::to_string(domain)},
                       dir.file("logger.log"));
  dds::Participant p(test::participant_options("bench-logger", domain));
  test::LoggerHealth health(p);
  dds::EndpointOptions keep_all;
  keep_all.history_depth = 0;
  dds::Writer<dds::TaskStateTopic> frames(p, keep_all);
  if (!test::eventually([&] { return frames.matched() > 0 && health.ok(); },
                        std::chrono::seconds(20))) {
    std::fprintf(stderr, "logger did not come up:\n%s\n", logger.log().c_str());
    return 1;
  }
  const uint64_t before = health.counter("committed");
  const double cpu0_s = cpu_s(logger.pid());
  const auto t0 = std::chrono::steady_clock::now();
  // 5000 samples/s in bursts of 50: a steady load the logger keeps up with, so that the CPU per
  // sample is its work, not a wait of the writer for acknowledgements.
  for (int i = 0; i < samples; ++i) {
    const msg::TaskState s = test::task_state(static_cast<uint64_t>(i), util::wall_ns(), i % 9);
    while (!frames.write(s)) {  // the history is full: the logger has not acknowledged yet
    }
    if (i % 50 == 49) std::this_thread::sleep_until(t0 + std::chrono::milliseconds(10 * (i / 50)));
  }
  frames.native()->wait_for_acknowledgments(dds::to_duration(60.0));
  const bool all = test::eventually(
      [&] { return health.counter("committed") >= before + static_cast<uint64_t>(samples); },
      std::chrono::seconds(120));
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu1_s = cpu_s(logger.pid());
  logger.kill(SIGINT);
  logger.wait();
  recording::StoreReader store(dir.file("bench.db"));
  const uint64_t stored = store.count(dds::TaskStateTopic::name);
  std::printf(
      "%s: %d TaskStates, %llu stored%s, logger CPU %.2f s (%.2f us/sample), wall %.2f s "
      "(%.0f samples/s)\n",
      argv[1], samples, static_cast<unsigned long long>(stored), all ? "" : " (timeout)",
      cpu1_s - cpu0_s, (cpu1_s - cpu0_s) * 1e6 / samples, wall_s, samples / wall_s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return ceac::util::guarded_main("bench_logger", run, argc, argv);
}
