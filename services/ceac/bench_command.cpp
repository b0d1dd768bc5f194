// ceac bench latency: the control path's latency across processes on loopback, from a UDP
// datagram's arrival at ceac-tracker to the command applied at ceac-controller's elbow interface
// (both stamps taken inside the services, CLOCK_REALTIME of this machine), next to a raw-UDP
// C++ baseline with the same number of hops (datagram -> process A -> UDP -> process B, stamped
// at the same two points), measured in the same run. With --secure, the platform runs a second
// time with DDS-Security (the lab's governance: everything authenticated and encrypted,
// docs/security.md), in the same run. Prints one JSON document.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "dds/endpoint.hpp"
#include "security/lab_security.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/inbound_queue.hpp"
#include "util/percentile.hpp"
#include "util/process_group.hpp"
#include "util/receive_stamp.hpp"

namespace ceac::cli {

namespace {

struct BenchArgs {
  std::vector<double> rates_hz{90.0, 1000.0};
  int samples = 10000;
  int domain = 199;
  int port = 47000;
  bool secure = false;       ///< also run the platform secured
  std::string security_dir;  ///< the lab's; empty = a throw-away one made for the run
};

struct Stats {
  size_t n = 0;
  double p50_us = 0, p99_us = 0, max_us = 0;
};

Stats summarise(const std::vector<double>& us) {
  Stats s;
  s.n = us.size();
  if (us.empty()) return s;
  s.p50_us = util::percentile(us, 0.5);
  s.p99_us = util::percentile(us, 0.99);
  s.max_us = *std::max_element(us.begin(), us.end());
  return s;
}

nlohmann::json to_json(const Stats& s, size_t sent) {
  return {{"samples", s.n},
          {"sent", sent},
          {"p50_us", s.p50_us},
          {"p99_us", s.p99_us},
          {"max_us", s.max_us}};
}

int udp_socket(int bind_port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (bind_port > 0) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(bind_port));
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0)
      throw std::runtime_error("cannot bind 127.0.0.1:" + std::to_string(bind_port));
  }
  return fd;
}

void send_to(int fd, int port, const std::string& text) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  sendto(fd, text.data(), text.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof(a));
}

/// A tracker row `index,time,x,y,z,qw,qx,qy,qz` of a trunk flexed by phi_deg about the x axis.
std::string pose_row(int seq, double t_s, double phi_deg) {
  char row[160];
  const double h = phi_deg * M_PI / 360.0;
  std::snprintf(row, sizeof(row), "%d,%.6f,0,1.4,0,%.9f,%.9f,0,0", seq, t_s, std::cos(h),
                -std::sin(h));
  return row;
}

/// The bench's trunk motion: 10 deg sine at 1/(2 pi) Hz in sample time.
double bench_phi_deg(int i, double rate) { return 10.0 * std::sin(i / rate); }

/// Waits until the monotonic clock reaches `due_ns`: sleeps to within 0.1 ms, then spins.
void wait_until_ns(int64_t due_ns) {
  while (util::monotonic_ns() < due_ns) {
    const int64_t left = due_ns - util::monotonic_ns();
    if (left > 200'000) std::this_thread::sleep_for(std::chrono::nanoseconds(left - 100'000));
  }
}

/// Sends `samples` rows row(i) at `rate` to `port`, paced on the monotonic clock (the same pacing
/// for the baseline and the services). between(i), the bench's own bookkeeping, runs half a
/// period after row i is sent: on two cores, work done right after the send competes with the
/// path for the very sample it measures (it made every 256th sample a p99 sample).
void pace(int fd, int port, int samples, double rate, const std::function<std::string(int)>& row,
          const std::function<void(int)>& between = {}) {
  const int64_t start = util::monotonic_ns();
  const int64_t period = static_cast<int64_t>(1e9 / rate);
  for (int i = 0; i < samples; ++i) {
    const int64_t due = start + i * period;
    wait_until_ns(due);
    send_to(fd, port, row(i));
    if (between) {
      wait_until_ns(due + period / 2);
      between(i);
    }
  }
}

/// The baseline: two forked processes relaying over raw UDP, stamping where the services do.
Stats run_baseline(int port, int samples, double rate) {
  const int a_port = port + 1, b_port = port + 2, report_port = port + 3;
  const int report = udp_socket(report_port);
  // Each child stamps a datagram's arrival with the kernel's receive time (SO_TIMESTAMPNS), as
  // ceac-tracker's UDP source does (hw/tracker/sources.cpp): a stamp taken after recv() would
  // leave the process's wake-up out of the baseline and in the platform's figure.
  auto child = [](int in_port, auto handle) {
    const pid_t pid = fork();
    if (pid == 0) {
      const int fd = udp_socket(in_port);
      const int on = 1;
      if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)) != 0) _exit(2);
      char buf[512];
      for (;;) {
        iovec iov{buf, sizeof(buf) - 1};
        alignas(cmsghdr) char control[util::kReceiveStampControlBytes];
        msghdr msg{};
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = control;
        msg.msg_controllen = sizeof(control);
        const ssize_t n = recvmsg(fd, &msg, 0);
        if (n <= 0) continue;
        const int64_t arrival_ns = util::kernel_receive_ns(msg, util::wall_ns());
        buf[n] = 0;
        if (std::strcmp(buf, "quit") == 0) _exit(0);
        handle(fd, buf, arrival_ns);
      }
    }
    return pid;
  };
  // A: like the tracker, stamps the arrival (kernel time) and parses the row, then forwards.
  const pid_t a = child(a_port, [b_port](int fd, const char* row, int64_t arrival) {
    double v[9];
    std::sscanf(row, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4],
                &v[5], &v[6], &v[7], &v[8]);
    char out[128];
    std::snprintf(out, sizeof(out), "%lld,%.0f", static_cast<long long>(arrival), v[0]);
    send_to(fd, b_port, out);
  });
  // B: like the controller, stamps when it "applies" the command, then reports.
  const pid_t b = child(b_port, [report_port](int fd, const char* msg, int64_t) {
    const int64_t applied = util::wall_ns();
    char out[160];
    std::snprintf(out, sizeof(out), "%.127s,%lld", msg, static_cast<long long>(applied));
    send_to(fd, report_port, out);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::vector<double> us;
  std::thread collector([&] {
    char buf[256];
    pollfd p{report, POLLIN, 0};
    while (poll(&p, 1, 1000) > 0) {
      const ssize_t n = recv(report, buf, sizeof(buf) - 1, 0);
      if (n <= 0) break;
      buf[n] = 0;
      long long arrival = 0, applied = 0;
      double seq = 0;
      if (std::sscanf(buf, "%lld,%lf,%lld", &arrival, &seq, &applied) == 3)
        us.push_back(static_cast<double>(applied - arrival) * 1e-3);
    }
  });
  const int sender = udp_socket(0);
  pace(sender, a_port, samples, rate,
       [rate](int i) { return pose_row(i, i / rate, bench_phi_deg(i, rate)); });
  collector.join();
  send_to(sender, a_port, "quit");
  send_to(sender, b_port, "quit");
  waitpid(a, nullptr, 0);
  waitpid(b, nullptr, 0);
  close(sender);
  close(report);
  return summarise(us);
}

std::string sibling(const std::string& program) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? program : (self.parent_path() / program).string();
}

/// The platform: ceac-tracker (UDP source) -> DDS -> ceac-controller (sim elbow).
/// `security_dir` non-empty: every participant secured with it (the bench reads as the monitor).
Stats run_platform(int domain, int port, int samples, double rate, const std::string& security_dir,
                   std::string* log) {
  std::ostringstream out;
  util::ProcessGroup group(out);
  const std::string d = std::to_string(domain);
  std::vector<std::string> secure_args;
  if (!security_dir.empty()) secure_args = {"--security", security_dir};
  // Deadline above the slowest rate's period: this measures latency, not stall handling.
  std::vector<std::string> controller{sibling("ceac-controller"),
                                      "--sim",
                                      "--domain",
                                      d,
                                      "--deadline",
                                      "1.0",
                                      "--log-level",
                                      "warn"};
  controller.insert(controller.end(), secure_args.begin(), secure_args.end());
  group.start({"controller", controller, {}, true, 0});
  std::vector<std::string> tracker{
      sibling("ceac-tracker"), "--source", "udp", "--port", std::to_string(port), "--domain", d,
      "--log-level", "warn",
      // The benchmark's synthetic rows (made-up times): nobody to calibrate, no age to check.
      "--calibration-file", "none", "--calibrate-on-first-pose", "--max-age", "0"};
  tracker.insert(tracker.end(), secure_args.begin(), secure_args.end());
  group.start({"tracker", tracker, {}, true, 0});

  dds::ParticipantOptions options;
  options.domain_id = domain;
  options.name = "ceac-bench";
  options.security_dir = security_dir;
  options.security_role = "monitor";
  dds::Participant participant(options);
  // (input sequence number, input -> command latency in us), drained by this thread into the map
  // (the first command per input counts). Drained at least every 256 inputs: room for bursts.
  util::InboundQueue<std::pair<uint64_t, double>> latencies(1 << 16);
  std::map<uint64_t, double> latency_by_seq;
  std::vector<std::pair<uint64_t, double>> drained;
  drained.reserve(latencies.capacity());
  auto drain = [&] {
    drained.clear();
    latencies.drain(drained);
    for (const auto& [seq, l] : drained) latency_by_seq.emplace(seq, l);
  };
  dds::Reader<dds::ElbowCommandTopic> commands(
      participant,
      [&](const msg::ElbowCommand& c, const dds::fdds::SampleInfo&) {
        if (c.input_sample_time_ns() == 0) return;
        latencies.push({c.input_sequence_number(),
                        static_cast<double>(c.time_ns() - c.input_sample_time_ns()) * 1e-3});
      },
      dds::EndpointOptions{-1, 0, -1});
  // Warm-up: until samples flow end to end.
  const int sender = udp_socket(0);
  const auto warm_end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  int warm = 0;
  while (std::chrono::steady_clock::now() < warm_end) {
    send_to(sender, port, pose_row(warm, warm / rate, bench_phi_deg(warm, rate)));
    ++warm;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    group.poll(0);
    drain();
    if (latency_by_seq.size() > 20) break;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  drain();
  latency_by_seq.clear();
  // The timed run restarts the device clock above the warm-up's, so dt stays positive.
  pace(
      sender, port, samples, rate,
      [&](int i) {
        return pose_row(1'000'000 + i, warm / 100.0 + 1.0 + i / rate, bench_phi_deg(i, rate));
      },
      [&](int i) {
        if (i % 256 == 0) {
          group.poll(0);
          drain();
        }
      });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  close(sender);
  drain();
  if (latencies.dropped() > 0)
    throw std::runtime_error("bench: " + std::to_string(latencies.dropped()) +
                             " controller commands dropped in the hand-off");
  std::vector<double> us;
  for (const auto& [seq, l] : latency_by_seq)
    if (seq >= 1'000'000) us.push_back(l);
  group.stop_all(5.0);
  *log = out.str();
  return summarise(us);
}

}  // namespace

void add_bench_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks that need the real processes");
  CLI::App* latency = bench->add_subcommand(
      "latency", "UDP datagram at the tracker -> command at the elbow, vs raw UDP");
  latency->add_option("--rates", args->rates_hz, "Pose rates (Hz)")
      ->delimiter(',')
      ->check(util::finite_positive(1e5));
  latency->add_option("--samples", args->samples, "Samples per rate")
      ->check(CLI::Range(100, 10000000));
  latency->add_option("--domain", args->domain, "DDS domain for the run");
  latency->add_option("--port", args->port, "First of 4 UDP ports on 127.0.0.1");
  latency->add_flag("--secure", args->secure,
                    "Also run the platform with DDS-Security, in the same run");
  latency->add_option("--security", args->security_dir,
                      "Security directory for --secure (default: a throw-away lab)");
  bench->require_subcommand(1);
  latency->callback([args, &run] {
    run = [args]() -> int {
      nlohmann::json report;
      report["benchmark"] =
          "control-path latency, UDP arrival at ceac-tracker -> command applied in ceac-controller";
      report["samples_per_rate"] = args->samples;
      report["runs"] = nlohmann::json::array();
      std::string security_dir = args->security_dir;
      std::filesystem::path throwaway;
      if (args->secure && security_dir.empty()) {
        throwaway = std::filesystem::temp_directory_path() /
                    ("ceac-bench-security-" + std::to_string(getpid()));
        security::InitOptions lab;
        lab.dir = throwaway.string();
        lab.days = 1;
        security::init(lab);
        security_dir = lab.dir;
      }
      for (double rate : args->rates_hz) {
        std::cerr << "ceac bench latency: " << rate << " Hz, " << args->samples << " samples ("
                  << args->samples / rate << " s each for the baseline and the platform)"
                  << std::endl;
        const Stats baseline = run_baseline(args->port, args->samples, rate);
        std::string log;
        const Stats platform =
            run_platform(args->domain, args->port, args->samples, rate, "", &log);
        nlohmann::json r;
        r["rate_hz"] = rate;
        r["udp_baseline"] = to_json(baseline, args->samples);
        r["platform"] = to_json(platform, args->samples);
        r["p50_ratio"] = baseline.p50_us > 0 ? platform.p50_us / baseline.p50_us : 0.0;
        r["p99_ratio"] = baseline.p99_us > 0 ? platform.p99_us / baseline.p99_us : 0.0;
        if (platform.n == 0) r["platform_log"] = log;
        if (args->secure) {
          std::string secure_log;
          const Stats secured = run_platform(args->domain, args->port, args->samples, rate,
                                             security_dir, &secure_log);
          r["platform_secure"] = to_json(secured, args->samples);
          r["secure_p50_cost_us"] = secured.p50_us - platform.p50_us;
          r["secure_p99_cost_us"] = secured.p99_us - platform.p99_us;
          if (secured.n == 0) r["platform_secure_log"] = secure_log;
        }
        report["runs"].push_back(r);
      }
      if (!throwaway.empty()) std::filesystem::remove_all(throwaway);
      std::cout << report.dump(2) << std::endl;
      return 0;
    };
  });
}

}  // namespace ceac::cli
