#include "dds/qos.hpp"

#include <cmath>

namespace ceac::dds {

eprosima::fastrtps::Duration_t to_duration(double seconds) {
  const double whole = std::floor(seconds);
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(whole),
                                        static_cast<uint32_t>((seconds - whole) * 1e9));
}

namespace {
template <typename Qos>
void apply(Qos& q, const TopicQos& qos, const EndpointOptions& options) {
  const bool reliable = options.reliable < 0 ? qos.reliable : options.reliable == 1;
  q.reliability().kind =
      reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind =
      qos.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  const int depth = options.history_depth < 0 ? qos.history_depth : options.history_depth;
  if (depth == 0) {
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    // Fast DDS requires max_samples >= max_instances * max_samples_per_instance.
    q.resource_limits().max_instances = 100;
    q.resource_limits().max_samples_per_instance = 1000;
    q.resource_limits().max_samples = 100000;
    q.resource_limits().allocated_samples = 1000;
  } else {
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
  }
  const double deadline = options.deadline_s < 0 ? qos.deadline_s : options.deadline_s;
  if (deadline > 0) q.deadline().period = to_duration(deadline);
}
}  // namespace

fdds::DataWriterQos writer_qos(const Participant& participant, const char* topic,
                               const TopicQos& qos, const EndpointOptions& options) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  // An XML <data_writer profile_name="TOPIC"> wins over the table, when one is loaded.
  if (participant.publisher()->get_datawriter_qos_from_profile(topic, q) !=
      ReturnCode_t::RETCODE_OK) {
    apply(q, qos, options);
    // Writers must not block the control loop: a bounded, short blocking time for reliable ones.
    q.reliability().max_blocking_time = to_duration(0.01);
  }
  // Never data sharing, whatever a profile says: it is shared memory, with the killed-peer
  // failure of the SHM transport (participant.cpp).
  q.data_sharing().off();
  // A reliable reader asks for a lost datagram when it hears a heartbeat. At Fast DDS's default
  // period (3 s) a KEEP_LAST 16 writer at 60 Hz has long dropped the sample: a gap in the
  // recording. Every 100 ms repairs within the history; a profile's own period is kept.
  auto& times = q.reliable_writer_qos().times;
  if (q.reliability().kind == fdds::RELIABLE_RELIABILITY_QOS &&
      times.heartbeatPeriod == fdds::RTPSReliableWriterQos().times.heartbeatPeriod)
    times.heartbeatPeriod = to_duration(kReliableHeartbeatPeriod_s);
  return q;
}

fdds::DataReaderQos reader_qos(const Participant& participant, const char* topic,
                               const TopicQos& qos, const EndpointOptions& options) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  if (participant.subscriber()->get_datareader_qos_from_profile(topic, q) !=
      ReturnCode_t::RETCODE_OK)
    apply(q, qos, options);
  q.data_sharing().off();  // see writer_qos
  // An explicit "no deadline" from the code wins over a profile too: the controller's trunk
  // reader applies its deadline itself, off Fast DDS's receive path (services/controller).
  if (options.deadline_s == 0.0) q.deadline().period = eprosima::fastrtps::c_TimeInfinite;
  return q;
}

}  // namespace ceac::dds
