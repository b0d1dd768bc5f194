#pragma once
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <string>

#include "dds/participant.hpp"
#include "dds/topics.hpp"

namespace ceac::dds {

/// Overrides on top of a topic's QoS for one endpoint.
struct EndpointOptions {
  double deadline_s = -1.0;  ///< < 0: the topic's default; 0: none (readers: even when an XML
                             ///< profile gives one); > 0: this period (s)
  int history_depth = -1;    ///< < 0: the topic's default; 0: KEEP_ALL; > 0: KEEP_LAST depth
  int reliable = -1;         ///< < 0: the topic's default; 0: best effort; 1: reliable
};

/// Heartbeat period of every reliable writer whose profile does not set one (s): how soon a
/// reader can ask for a lost datagram again (Fast DDS's default is 3 s).
constexpr double kReliableHeartbeatPeriod_s = 0.1;

fdds::DataWriterQos writer_qos(const Participant& participant, const char* topic,
                               const TopicQos& qos, const EndpointOptions& options);
fdds::DataReaderQos reader_qos(const Participant& participant, const char* topic,
                               const TopicQos& qos, const EndpointOptions& options);

eprosima::fastrtps::Duration_t to_duration(double seconds);

}  // namespace ceac::dds
