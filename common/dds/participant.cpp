#include "dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <cstdlib>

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
  transport.use_builtin_transports = false;
  transport.user_transports.push_back(
      std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.emplace_back("127.0.0.1");
  transport.user_transports.push_back(udp);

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

}  // namespace

ParticipantOptions options_from_environment(ParticipantOptions base) {
  if (const char* v = std::getenv("CEAC_DDS_DOMAIN")) base.domain_id = std::atoi(v);
  if (const char* v = std::getenv("CEAC_DDS_PROFILES")) base.profiles_file = v;
  if (const char* v = std::getenv("CEAC_DDS_PROFILE")) base.profile = v;
  return base;
}

Participant::Participant(const ParticipantOptions& options) : domain_id_(options.domain_id) {
  if (options.domain_id < 0 || options.domain_id > 232)
    throw DdsError("DDS domain " + std::to_string(options.domain_id) + " is out of range 0..232");
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (!options.profiles_file.empty() &&
      factory->load_XML_profiles_file(options.profiles_file) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot load Fast DDS profiles file '" + options.profiles_file + "'");
  if (!options.profile.empty()) {
    participant_ = factory->create_participant_with_profile(options.domain_id, options.profile);
    if (participant_ == nullptr)
      throw DdsError("cannot create DDS participant from profile '" + options.profile +
                     "' on domain " + std::to_string(options.domain_id));
  } else {
    participant_ = factory->create_participant(options.domain_id, loopback_qos(options));
    if (participant_ == nullptr)
      throw DdsError("cannot create DDS participant on domain " + std::to_string(options.domain_id));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create DDS publisher / subscriber");
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

}  // namespace ceac::dds
