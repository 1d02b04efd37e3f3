// Thin, checked wrappers over Fast DDS 2.9: one participant per process, writers and readers created from the
// profiles of the one XML file (components/config/qos_profiles.xml). Every create_* and delete_* result is
// checked; a failure to create is a DdsError naming the entity, topic and profile; a failed write is counted
// and reported (Writer::write returns false), never a crash.
//
//   rehab::components::load_profiles("components/config/qos_profiles.xml");
//   Participant p(domain_id, "rehab_loopback", ParticipantSettings{}, "rehab/mapper");
//   ParticipantSettings secure;  secure.secure_dir = "keys";  secure.identity = "mapper";
//   Participant q(domain_id, "rehab_loopback", secure, "rehab/mapper");   // DDS-Security on
//   Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType> w(p, topics::kLegSetpoints);
//   Reader<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType> r(
//       p, topics::kArmJointStates, [](sensor_msgs::msg::JointState&& m) { ... });  // DDS listener thread
#pragma once

#include <atomic>
#include <cstdint>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "rehab/components/topics.hpp"

namespace rehab::components {

class DdsError final : public std::runtime_error {
 public:
  explicit DdsError(const std::string& what) : std::runtime_error(what) {}
};

// Loads the XML profiles file into the participant factory, once per process: a second call with the same
// path does nothing, with another path it is a DdsError. A missing or invalid file is a DdsError.
void load_profiles(const std::string& xml_path);

// What a deployment sets beside the XML profile (docs/DEPLOYMENT.md): addresses and files differ per rig and
// per host, and Fast DDS 2.9 XML has no variable substitution, so they come from params and flags and are
// applied to the profile's participant QoS.
struct ParticipantSettings {
  // Multi-host (participant_network.cpp). `interfaces`: the IPv4 addresses of this host's rig-network
  // interfaces the UDP transports may use (parameter dds.interfaces); empty: the profile's own.
  // `discovery_servers`: "IPv4:port" of discovery server id 0, 1, ... (an empty entry: no server of that id;
  // parameter dds.discovery_servers), for a discovery-server client profile (rehab_lan_ds).
  std::vector<std::string> interfaces;
  std::vector<std::string> discovery_servers;
  // DDS-Security (participant_security.cpp): with a key directory (`rehab keys init`), the participant
  // authenticates as `identity` (identities/<identity>/ of that directory), with its signed permissions and
  // the rig's signed governance; empty: no security.
  std::string secure_dir;
  std::string identity;

  // DDS-Security from `dir` as `identity`, nothing else set.
  static ParticipantSettings secured(std::string dir, std::string identity) {
    ParticipantSettings s;
    s.secure_dir = std::move(dir);
    s.identity = std::move(identity);
    return s;
  }
};

// The multi-host settings from their text form, the one of the params file and the command line:
// `interfaces` "10.0.0.2,10.0.1.2", `discovery_servers` "10.0.0.1:11811;10.0.0.3:11811" (the syntax of
// ROS_DISCOVERY_SERVER: the position is the server id). A malformed address or port is an InputError naming
// the parameter or flag it came from (`*_name`).
void parse_network_settings(const std::string& interfaces, const std::string& interfaces_name,
                            const std::string& discovery_servers, const std::string& discovery_servers_name,
                            ParticipantSettings& settings);

// The domain id as ROS 2 takes it from ROS_DOMAIN_ID: nullopt when the variable is unset or empty; a value
// that is not a whole number 0-232 is an InputError naming the variable.
std::optional<int> ros_domain_id();
// `text` as a domain id 0-232, or an InputError naming `where`.
int parse_domain_id(const std::string& text, const std::string& where);

// Sets the DDS-Security properties of `settings` on `qos` (nothing without a secure_dir). Every file is
// checked readable first: a missing one is an InputError naming it, before Fast DDS is asked.
void apply_security(const ParticipantSettings& settings, eprosima::fastdds::dds::DomainParticipantQos& qos);

// The QoS of a participant named `name` made from `profile` of the loaded XML file with `settings` applied
// (network, then security): what Participant uses, and a tool that creates its participant itself (with a
// listener) as well. A profile that is not there is a DdsError; settings that do not fit it are an
// InputError.
eprosima::fastdds::dds::DomainParticipantQos participant_qos(const std::string& profile,
                                                             const ParticipantSettings& settings,
                                                             const std::string& name);

// ", interfaces A,B, discovery servers S0;S1, secure as ID" (what is set; empty when nothing is): for
// start-up logs, the first line to read when hosts do not meet.
std::string describe(const ParticipantSettings& settings);

class Participant final {
 public:
  // `profile`: a <participant> profile of the loaded XML file; `settings`: the deployment's additions to it
  // (an InputError when they do not fit the profile); `name`: the participant name seen by tools.
  Participant(int domain_id, const std::string& profile, const ParticipantSettings& settings,
              const std::string& name);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // The topic of `spec`, created on first use (registering `type` if its name is new).
  eprosima::fastdds::dds::Topic* topic(const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type);
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  int domain_id() const { return domain_id_; }
  const std::string& name() const { return name_; }
  const ParticipantSettings& settings() const { return settings_; }

 private:
  int domain_id_;
  std::string name_;
  ParticipantSettings settings_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

namespace detail {
// Why a secure participant ("participant 'rehab/mapper' on domain 7"), or a writer or reader of one ("writer
// on 'rt/rehab/leg/setpoints'") was not created, and what to check: the DdsError's text.
std::string participant_refused(const ParticipantSettings& settings, const std::string& participant);
std::string endpoint_refused(const ParticipantSettings& settings, const std::string& endpoint);
eprosima::fastdds::dds::DataWriter* create_writer(Participant& p, const TopicSpec& spec,
                                                  eprosima::fastdds::dds::TypeSupport type);
eprosima::fastdds::dds::DataReader* create_reader(Participant& p, const TopicSpec& spec,
                                                  eprosima::fastdds::dds::TypeSupport type,
                                                  eprosima::fastdds::dds::DataReaderListener* listener);
void delete_writer(Participant& p, eprosima::fastdds::dds::DataWriter* w, const TopicSpec& spec);
void delete_reader(Participant& p, eprosima::fastdds::dds::DataReader* r, const TopicSpec& spec);
int matched(const eprosima::fastdds::dds::DataWriter* w);
int matched(const eprosima::fastdds::dds::DataReader* r);
bool wait_for_acknowledgments(eprosima::fastdds::dds::DataWriter* w, double seconds);
void report_write_failure(const TopicSpec& spec, std::uint64_t failures);
void report_handler_failure(const TopicSpec& spec, const char* what, std::uint64_t failures);
}  // namespace detail

template <class Msg, class PubSubType>
class Writer final {
 public:
  Writer(Participant& participant, const TopicSpec& spec)
      : participant_(participant),
        spec_(spec),
        writer_(detail::create_writer(participant, spec,
                                      eprosima::fastdds::dds::TypeSupport(new PubSubType()))) {}
  ~Writer() { detail::delete_writer(participant_, writer_, spec_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // False when Fast DDS refused the sample; counted in failures(), the first one reported on stderr.
  [[nodiscard]] bool write(Msg& msg) {
    if (writer_->write(&msg)) {
      ++written_;
      return true;
    }
    detail::report_write_failure(spec_, ++failures_);
    return false;
  }
  int matched() const { return detail::matched(writer_); }
  // True when every matched reliable reader acknowledged everything written, within `seconds`.
  bool wait_for_acknowledgments(double seconds) { return detail::wait_for_acknowledgments(writer_, seconds); }
  std::uint64_t written() const { return written_; }
  std::uint64_t failures() const { return failures_; }
  const TopicSpec& spec() const { return spec_; }

 private:
  Participant& participant_;
  TopicSpec spec_;
  eprosima::fastdds::dds::DataWriter* writer_;
  std::uint64_t written_ = 0;
  std::uint64_t failures_ = 0;
};

// What a reader may want to hear of its writers besides samples (DDS QoS statuses of the topic's profile),
// on the DDS listener thread. Totals are the middleware's running counts.
struct ReaderStatusHandlers {
  std::function<void(int total_missed)> deadline_missed;  // the profile's <deadline> passed without a sample
  std::function<void(int alive, int not_alive)> liveliness_changed;  // writers alive / lost their lease
};

// Calls `handler` on the DDS listener thread for every valid sample, in order; the handler must be quick
// (the component runtime queues the sample for the node's own thread, Node::post, or runs it at once when
// that thread is idle, Node::run_or_post: the mapping and its writes, tens of microseconds).
template <class Msg, class PubSubType>
class Reader final : private eprosima::fastdds::dds::DataReaderListener {
 public:
  using Handler = std::function<void(Msg&&)>;
  Reader(Participant& participant, const TopicSpec& spec, Handler handler, ReaderStatusHandlers status = {})
      : participant_(participant), spec_(spec), handler_(std::move(handler)), status_(std::move(status)) {
    reader_ =
        detail::create_reader(participant, spec, eprosima::fastdds::dds::TypeSupport(new PubSubType()), this);
  }
  ~Reader() override { detail::delete_reader(participant_, reader_, spec_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  int matched() const { return detail::matched(reader_); }
  std::uint64_t received() const { return received_.load(); }
  // Samples the middleware reports as lost (e.g. overwritten in a full KEEP_LAST history).
  std::uint64_t lost() const { return lost_.load(); }
  // Samples whose handler threw (reported on stderr once); the sample is dropped.
  std::uint64_t handler_failures() const { return handler_failures_.load(); }
  const TopicSpec& spec() const { return spec_; }

 private:
  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    Msg msg;
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) {
        ++received_;
        // An exception must not unwind into Fast DDS's listener thread (std::terminate): count it, say it
        // once.
        try {
          handler_(std::move(msg));
        } catch (const std::exception& e) {
          detail::report_handler_failure(spec_, e.what(), ++handler_failures_);
        }
      }
      msg = Msg();
    }
  }
  void on_sample_lost(eprosima::fastdds::dds::DataReader*,
                      const eprosima::fastdds::dds::SampleLostStatus& status) override {
    lost_.store(static_cast<std::uint64_t>(status.total_count));
  }
  void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& s) override {
    if (status_.deadline_missed) status_.deadline_missed(s.total_count);
  }
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& s) override {
    if (status_.liveliness_changed) status_.liveliness_changed(s.alive_count, s.not_alive_count);
  }

  Participant& participant_;
  TopicSpec spec_;
  Handler handler_;
  ReaderStatusHandlers status_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> handler_failures_{0};
  std::atomic<std::uint64_t> lost_{0};
};

}  // namespace rehab::components
