#pragma once
// A generated type whose instance-key computation may be called from two threads at once.
#include <fastdds/rtps/common/InstanceHandle.h>

#include <mutex>

namespace ceac::dds {

/// fastddsgen 2.3.0's `getKey` serialises the key into a buffer, and hashes it with an MD5
/// state, that are members of the type object. A participant registers one type object per
/// type name, shared by all its writers and readers of that type: a process that both writes
/// and reads a keyed type (the controller writes its heartbeat and watches the others') calls
/// `getKey` on its writer's thread and on Fast DDS's receive thread, which corrupts the key
/// (a data race ThreadSanitizer reports). This wrapper serialises the call. It costs an
/// uncontended lock per keyed sample, on threads that are not the control loop's.
template <typename PubSub>
class KeyGuardedType final : public PubSub {
 public:
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override {
    const std::lock_guard<std::mutex> lock(key_mutex_);
    return PubSub::getKey(data, handle, force_md5);
  }

 private:
  std::mutex key_mutex_;
};

}  // namespace ceac::dds
