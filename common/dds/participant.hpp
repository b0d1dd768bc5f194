#pragma once
// A DomainParticipant with one publisher and one subscriber, every entity creation checked.
#include <fastdds/rtps/transport/TransportDescriptorInterface.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "key_guarded_type.hpp"

namespace ceac::dds {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ParticipantOptions {
  int domain_id = 0;          ///< DDS domain (0..232); tests use a unique one each
  std::string name = "ceac";  ///< participant name shown by discovery tools
  /// Fast DDS XML profiles file; empty = the file in FASTRTPS_DEFAULT_PROFILES_FILE, if any.
  std::string profiles_file;
  /// Participant profile in that file; empty = the built-in loopback set-up below.
  std::string profile;
  /// Built-in loopback set-up: UDPv4 on 127.0.0.1 only (no shared memory: participant.cpp),
  /// unicast discovery with initial peers for this many participants on the host (no multicast
  /// leaves the machine).
  int max_local_participants = 48;
  /// The built-in loopback set-up's transport; empty = UDPv4 on 127.0.0.1. Tests give a lossy
  /// one (Fast DDS's test_UDPv4Transport); it should listen on 127.0.0.1 only.
  std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> loopback_transport;
  /// Keep a record of the remote participants and readers this one discovers, for
  /// Participant::remote_readers() (the session runner waits for the logger with it).
  bool track_discovery = false;
  /// DDS-Security: the lab's security directory (`ceac security init`, docs/security.md); empty =
  /// unsecured. Applied whatever XML profile is loaded.
  std::string security_dir;
  /// The identity in security_dir to take; empty = the role named by `name` ("ceac-tracker" ->
  /// tracker, security/lab_security.hpp).
  std::string security_role;
};

/// Reads CEAC_DDS_DOMAIN / CEAC_DDS_PROFILES / CEAC_DDS_PROFILE / CEAC_SECURITY_DIR /
/// CEAC_SECURITY_ROLE from the environment into options (command-line flags, applied after, win).
ParticipantOptions options_from_environment(ParticipantOptions base = {});

class Participant {
 public:
  /// Throws DdsError if the participant (or its publisher / subscriber) cannot be created.
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  fdds::DomainParticipant* native() const { return participant_; }
  fdds::Publisher* publisher() const { return publisher_; }
  fdds::Subscriber* subscriber() const { return subscriber_; }
  int domain_id() const { return domain_id_; }

  /// The participant names of the remote readers of `topic` discovered so far, one entry per
  /// reader ("" while a reader's participant is not known by name). Readers that went away are
  /// dropped. Always empty unless ParticipantOptions::track_discovery.
  std::vector<std::string> remote_readers(const std::string& topic) const;

  /// The topic `name` of type `PubSub`, registering the type and creating the topic once. The
  /// type's key computation is guarded (KeyGuardedType): any writer and reader of it here may
  /// run on different threads.
  template <typename PubSub>
  fdds::Topic* topic(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    fdds::TypeSupport type(new KeyGuardedType<PubSub>());
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK &&
        participant_->find_type(type.get_type_name()).empty())
      throw DdsError("cannot register type " + type.get_type_name());
    fdds::Topic* topic =
        participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) throw DdsError("cannot create topic " + name);
    topics_.emplace(name, topic);
    return topic;
  }

 private:
  class DiscoveryRecord;
  std::unique_ptr<DiscoveryRecord> discovery_;  // outlives participant_ (declared first)
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  int domain_id_ = 0;
  std::mutex mutex_;
  std::map<std::string, fdds::Topic*> topics_;
};

}  // namespace ceac::dds
