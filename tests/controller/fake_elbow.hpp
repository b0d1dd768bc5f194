#pragma once
// An elbow backend for the controller node's tests: copies the command into its state (the
// ros2_control fake), counts calls, and can fail or hang a read on request.
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <vector>

#include "elbow/elbow_interface.hpp"

namespace ceac::test {

class FakeElbow : public hw::ElbowInterface {
 public:
  util::Status configure() override { return util::ok_status(); }
  util::Status activate() override {
    ++activations;
    if (fail_activate) return util::error_status("fake: activation refused");
    active = true;
    return util::ok_status();
  }
  void deactivate() override {
    active = false;
    ++deactivations;
  }
  bool emergency_stop() override {
    ++emergency_stops;
    active = false;
    return true;
  }
  util::Status read(hw::ElbowReading& out) override {
    ++reads;
    if (hang_next_read.exchange(false)) {
      hanging = true;
      std::unique_lock<std::mutex> lock(mutex_);
      release_cv_.wait(lock, [this] { return released_; });
      hanging = false;
    }
    out.flexion_deg = flexion_deg;
    out.extension_velocity_deg_s = last_command;
    return fail_read ? util::error_status("fake: read failure") : util::ok_status();
  }
  util::Status write(double v) override {
    if (!active) return util::error_status("fake: write while not active");
    if (fail_write) return util::error_status("fake: write failure");
    last_command = v;
    std::lock_guard<std::mutex> lock(mutex_);
    writes.push_back(v);
    return util::ok_status();
  }
  const char* backend() const override { return "fake"; }

  void release_read() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      released_ = true;
    }
    release_cv_.notify_all();
  }
  std::vector<double> written() {
    std::lock_guard<std::mutex> lock(mutex_);
    return writes;
  }

  std::atomic<double> flexion_deg{90.0};
  std::atomic<double> last_command{0.0};
  std::atomic<bool> active{false};
  std::atomic<bool> fail_read{false}, fail_write{false}, fail_activate{false};
  std::atomic<bool> hang_next_read{false}, hanging{false};
  std::atomic<int> activations{0}, deactivations{0}, emergency_stops{0}, reads{0};

 private:
  std::mutex mutex_;
  std::condition_variable release_cv_;
  bool released_ = false;
  std::vector<double> writes;
};

}  // namespace ceac::test
