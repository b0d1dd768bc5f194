#include "dds/participant.hpp"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "security/lab_security.hpp"

namespace ceac::dds {

using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

namespace {

Locator_t loopback_locator(uint32_t port) {
  Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(locator, 127, 0, 0, 1);
  locator.port = port;
  return locator;
}

fdds::DomainParticipantQos loopback_qos(const ParticipantOptions& options) {
  fdds::DomainParticipantQos qos;
  qos.name(options.name);
  auto& transport = qos.transport();
  // UDPv4 on 127.0.0.1 only, and no shared-memory transport: Fast DDS 2.9 guards its shared
  // memory with boost interprocess mutexes locked with a 1 s timeout, and a peer killed while
  // holding one (or a wall-clock jump) makes that lock throw in a Fast DDS thread of a healthy
  // process, which std::terminate()s it. Loopback UDP costs microseconds; the loop has 5 ms.
  transport.use_builtin_transports = false;
  if (options.loopback_transport) {
    transport.user_transports.push_back(options.loopback_transport);
  } else {
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    transport.user_transports.push_back(udp);
  }

  auto& wire = qos.wire_protocol();
  auto& builtin = wire.builtin;
  builtin.avoid_builtin_multicast = true;
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.push_back(loopback_locator(0));
  wire.default_unicast_locator_list.push_back(loopback_locator(0));
  // Unicast discovery: announce to the well-known metatraffic port of every participant id.
  const auto domain = static_cast<uint32_t>(options.domain_id);
  for (int id = 0; id < options.max_local_participants; ++id)
    builtin.initialPeersList.push_back(
        loopback_locator(wire.port.getUnicastPort(domain, static_cast<uint32_t>(id))));
  // Faster detection of a vanished peer than the 20 s default.
  builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(5, 0);
  builtin.discovery_config.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(1, 0);
  return qos;
}

/// The dds.sec.* properties of the builtin plugins (Fast DDS 2.9 docs, "Security"): PKI-DH
/// authentication, Access-Permissions access control, AES-GCM-GMAC cryptography. Throws DdsError
/// naming the file when the role's files are missing or invalid (Fast DDS itself would only say
/// that the participant cannot be created).
void apply_security(const ParticipantOptions& options, fdds::DomainParticipantQos& qos) {
  const std::string role = options.security_role.empty()
                               ? security::role_of_participant(options.name)
                               : options.security_role;
  if (role.empty())
    throw DdsError("DDS-Security: participant '" + options.name +
                   "' has no security role; give one (--security-role / CEAC_SECURITY_ROLE)");
  if (auto s = security::check_role(options.security_dir, role); !s.ok())
    throw DdsError("DDS-Security (role " + role + "): " + s.message());
  const security::RoleFiles f = security::role_files(options.security_dir, role);
  auto& props = qos.properties().properties();
  auto set = [&props](const std::string& name, const std::string& value) {
    for (auto& p : props)
      if (p.name() == name) {
        p.value() = value;
        return;
      }
    props.emplace_back(name, value);
  };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set(auth + "identity_ca", "file://" + f.identity_ca);
  set(auth + "identity_certificate", "file://" + f.identity_certificate);
  set(auth + "private_key", "file://" + f.private_key);
  if (!f.identity_crl.empty()) set(auth + "identity_crl", "file://" + f.identity_crl);
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set(access + "permissions_ca", "file://" + f.permissions_ca);
  set(access + "governance", "file://" + f.governance);
  set(access + "permissions", "file://" + f.permissions);
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace

/// Remote participants by GUID prefix, remote readers by GUID. Callbacks run on Fast DDS's
/// discovery thread; queries on the caller's.
class Participant::DiscoveryRecord : public fdds::DomainParticipantListener {
 public:
  std::vector<std::string> readers_of(const std::string& topic) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> names;
    for (const auto& [guid, reader] : readers_)
      if (reader.topic == topic) {
        const auto it = participants_.find(reader.participant);
        names.push_back(it == participants_.end() ? std::string() : it->second);
      }
    return names;
  }

  void on_participant_discovery(
      fdds::DomainParticipant*,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto& prefix = info.info.m_guid.guidPrefix;
    if (info.status == Info::REMOVED_PARTICIPANT || info.status == Info::DROPPED_PARTICIPANT) {
      participants_.erase(prefix);
      for (auto it = readers_.begin(); it != readers_.end();)
        it = it->second.participant == prefix ? readers_.erase(it) : std::next(it);
    } else {
      participants_[prefix] = info.info.m_participantName.to_string();
    }
  }

  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto& guid = info.info.guid();
    if (info.status == Info::REMOVED_READER)
      readers_.erase(guid);
    else
      readers_[guid] = Reader{guid.guidPrefix, info.info.topicName().to_string()};
  }

 private:
  struct Reader {
    eprosima::fastrtps::rtps::GuidPrefix_t participant;
    std::string topic;
  };
  mutable std::mutex mutex_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::string> participants_;
  std::map<eprosima::fastrtps::rtps::GUID_t, Reader> readers_;
};

ParticipantOptions options_from_environment(ParticipantOptions base) {
  if (const char* v = std::getenv("CEAC_DDS_DOMAIN")) base.domain_id = std::atoi(v);
  if (const char* v = std::getenv("CEAC_DDS_PROFILES")) base.profiles_file = v;
  if (const char* v = std::getenv("CEAC_DDS_PROFILE")) base.profile = v;
  if (const char* v = std::getenv("CEAC_SECURITY_DIR")) base.security_dir = v;
  if (const char* v = std::getenv("CEAC_SECURITY_ROLE")) base.security_role = v;
  return base;
}

Participant::Participant(const ParticipantOptions& options) : domain_id_(options.domain_id) {
  if (options.track_discovery) discovery_ = std::make_unique<DiscoveryRecord>();
  // Discovery callbacks only (StatusMask::none): no data-status callback reaches a participant
  // listener, so every writer with a deadline keeps its own listener (the 2.9.1 pitfall).
  const auto mask = fdds::StatusMask::none();
  if (options.domain_id < 0 || options.domain_id > 232)
    throw DdsError("DDS domain " + std::to_string(options.domain_id) + " is out of range 0..232");
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (!options.profiles_file.empty() &&
      factory->load_XML_profiles_file(options.profiles_file) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot load Fast DDS profiles file '" + options.profiles_file + "'");
  fdds::DomainParticipantQos qos;
  if (!options.profile.empty()) {
    if (factory->get_participant_qos_from_profile(options.profile, qos) != ReturnCode_t::RETCODE_OK)
      throw DdsError("no participant profile '" + options.profile + "' in the loaded XML profiles");
    // The profile's QoS with this process's name: a profile names no participant, and Fast DDS
    // would call every one "RTPSParticipant" (`ceac session --require-logger` looks for
    // "ceac-logger").
    qos.name(options.name);
  } else {
    qos = loopback_qos(options);
  }
  if (!options.security_dir.empty()) apply_security(options, qos);
  participant_ = factory->create_participant(options.domain_id, qos, discovery_.get(), mask);
  if (participant_ == nullptr)
    throw DdsError(
        "cannot create DDS participant" +
        (options.profile.empty() ? std::string() : " from profile '" + options.profile + "'") +
        " on domain " + std::to_string(options.domain_id) +
        (options.security_dir.empty() ? std::string()
                                      : " with DDS-Security from " + options.security_dir));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create DDS publisher / subscriber");
  }
}

std::vector<std::string> Participant::remote_readers(const std::string& topic) const {
  return discovery_ ? discovery_->readers_of(topic) : std::vector<std::string>{};
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->set_listener(nullptr);
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

}  // namespace ceac::dds
