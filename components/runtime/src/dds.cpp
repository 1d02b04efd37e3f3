#include "rehab/components/dds.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <iostream>
#include <mutex>

#include "participant_network.hpp"

namespace rehab::components {

namespace dds = eprosima::fastdds::dds;

namespace {

std::string code_name(const ReturnCode_t& rc) {
  switch (rc()) {
    case ReturnCode_t::RETCODE_OK:
      return "OK";
    case ReturnCode_t::RETCODE_ERROR:
      return "ERROR";
    case ReturnCode_t::RETCODE_UNSUPPORTED:
      return "UNSUPPORTED";
    case ReturnCode_t::RETCODE_BAD_PARAMETER:
      return "BAD_PARAMETER";
    case ReturnCode_t::RETCODE_PRECONDITION_NOT_MET:
      return "PRECONDITION_NOT_MET";
    case ReturnCode_t::RETCODE_OUT_OF_RESOURCES:
      return "OUT_OF_RESOURCES";
    case ReturnCode_t::RETCODE_NOT_ENABLED:
      return "NOT_ENABLED";
    case ReturnCode_t::RETCODE_IMMUTABLE_POLICY:
      return "IMMUTABLE_POLICY";
    case ReturnCode_t::RETCODE_INCONSISTENT_POLICY:
      return "INCONSISTENT_POLICY";
    case ReturnCode_t::RETCODE_ALREADY_DELETED:
      return "ALREADY_DELETED";
    case ReturnCode_t::RETCODE_TIMEOUT:
      return "TIMEOUT";
    case ReturnCode_t::RETCODE_NO_DATA:
      return "NO_DATA";
    case ReturnCode_t::RETCODE_ILLEGAL_OPERATION:
      return "ILLEGAL_OPERATION";
    default:
      return "code " + std::to_string(rc());
  }
}

std::mutex profiles_mutex;
std::string loaded_profiles;  // path of the file loaded in this process, empty before

}  // namespace

void load_profiles(const std::string& xml_path) {
  std::lock_guard<std::mutex> lock(profiles_mutex);
  if (!loaded_profiles.empty()) {
    if (loaded_profiles == xml_path) return;
    throw DdsError("QoS profiles: '" + loaded_profiles + "' is loaded already; cannot load '" + xml_path +
                   "' as well (one profiles file per process)");
  }
  dds::DomainParticipantFactory* factory = dds::DomainParticipantFactory::get_instance();
  if (factory == nullptr) throw DdsError("Fast DDS: no DomainParticipantFactory instance");
  const ReturnCode_t rc = factory->load_XML_profiles_file(xml_path);
  if (rc != ReturnCode_t::RETCODE_OK)
    throw DdsError("QoS profiles '" + xml_path + "': cannot be loaded (" + code_name(rc) +
                   "); is it there, and valid Fast DDS 2.9 XML? Fast DDS logs the parse error above");
  loaded_profiles = xml_path;
}

dds::DomainParticipantQos participant_qos(const std::string& profile, const ParticipantSettings& settings,
                                          const std::string& name) {
  dds::DomainParticipantQos qos;
  const ReturnCode_t rc =
      dds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(profile, qos);
  if (rc != ReturnCode_t::RETCODE_OK)
    throw DdsError("participant profile '" + profile + "' is not in the loaded QoS profiles file (" +
                   code_name(rc) + ")");
  qos.name(name);
  apply_network_settings(settings, profile, qos);
  apply_security(settings, qos);
  return qos;
}

Participant::Participant(int domain_id, const std::string& profile, const ParticipantSettings& settings,
                         const std::string& name)
    : domain_id_(domain_id), name_(name), settings_(settings) {
  dds::DomainParticipantFactory* factory = dds::DomainParticipantFactory::get_instance();
  const dds::DomainParticipantQos qos = participant_qos(profile, settings, name);
  participant_ = factory->create_participant(static_cast<dds::DomainId_t>(domain_id), qos);
  if (participant_ == nullptr && !settings.secure_dir.empty())
    throw DdsError(detail::participant_refused(
        settings, "participant '" + name + "' on domain " + std::to_string(domain_id)));
  if (participant_ == nullptr)
    throw DdsError("cannot create the DDS participant '" + name + "' on domain " + std::to_string(domain_id) +
                   " with profile '" + profile + "' (domain ids 0-232; Fast DDS logs the cause above)");
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create the publisher/subscriber of participant '" + name + "'");
  }
}

Participant::~Participant() {
  ReturnCode_t rc = participant_->delete_contained_entities();
  if (rc != ReturnCode_t::RETCODE_OK)
    std::cerr << name_ << ": warning: deleting DDS entities failed (" << code_name(rc) << ")\n";
  rc = dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  if (rc != ReturnCode_t::RETCODE_OK)
    std::cerr << name_ << ": warning: deleting the DDS participant failed (" << code_name(rc) << ")\n";
}

dds::Topic* Participant::topic(const TopicSpec& spec, dds::TypeSupport type) {
  const auto it = topics_.find(spec.name);
  if (it != topics_.end()) {
    if (it->second->get_type_name() != type.get_type_name())
      throw DdsError("topic '" + spec.name + "' is used with two types: " + it->second->get_type_name() +
                     " and " + type.get_type_name());
    return it->second;
  }
  const std::string type_name = type.get_type_name();
  if (participant_->find_type(type_name).empty()) {
    const ReturnCode_t rc = type.register_type(participant_);
    if (rc != ReturnCode_t::RETCODE_OK)
      throw DdsError("cannot register type " + type_name + " (" + code_name(rc) + ")");
  }
  dds::Topic* t = participant_->create_topic(spec.name, type_name, dds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw DdsError("cannot create topic '" + spec.name + "' of type " + type_name);
  topics_.emplace(spec.name, t);
  return t;
}

namespace detail {

dds::DataWriter* create_writer(Participant& p, const TopicSpec& spec, dds::TypeSupport type) {
  dds::Topic* topic = p.topic(spec, type);
  dds::DataWriter* w = p.publisher()->create_datawriter_with_profile(topic, spec.writer_profile);
  dds::DataWriterQos known;  // the profile is there: then only the permissions can have refused it
  if (w == nullptr && !p.settings().secure_dir.empty() &&
      p.publisher()->get_datawriter_qos_from_profile(spec.writer_profile, known) == ReturnCode_t::RETCODE_OK)
    throw DdsError(detail::endpoint_refused(p.settings(), "writer on '" + spec.name + "'"));
  if (w == nullptr)
    throw DdsError("cannot create a writer on '" + spec.name + "' with profile '" + spec.writer_profile +
                   "' (is the profile in the QoS profiles file?)");
  return w;
}

dds::DataReader* create_reader(Participant& p, const TopicSpec& spec, dds::TypeSupport type,
                               dds::DataReaderListener* listener) {
  dds::Topic* topic = p.topic(spec, type);
  dds::DataReader* r = p.subscriber()->create_datareader_with_profile(topic, spec.reader_profile, listener);
  dds::DataReaderQos known;
  if (r == nullptr && !p.settings().secure_dir.empty() &&
      p.subscriber()->get_datareader_qos_from_profile(spec.reader_profile, known) == ReturnCode_t::RETCODE_OK)
    throw DdsError(detail::endpoint_refused(p.settings(), "reader on '" + spec.name + "'"));
  if (r == nullptr)
    throw DdsError("cannot create a reader on '" + spec.name + "' with profile '" + spec.reader_profile +
                   "' (is the profile in the QoS profiles file?)");
  return r;
}

void delete_writer(Participant& p, dds::DataWriter* w, const TopicSpec& spec) {
  const ReturnCode_t rc = p.publisher()->delete_datawriter(w);
  if (rc != ReturnCode_t::RETCODE_OK)
    std::cerr << p.name() << ": warning: deleting the writer of '" << spec.name << "' failed ("
              << code_name(rc) << ")\n";
}

void delete_reader(Participant& p, dds::DataReader* r, const TopicSpec& spec) {
  ReturnCode_t rc = r->set_listener(nullptr);
  if (rc == ReturnCode_t::RETCODE_OK) rc = p.subscriber()->delete_datareader(r);
  if (rc != ReturnCode_t::RETCODE_OK)
    std::cerr << p.name() << ": warning: deleting the reader of '" << spec.name << "' failed ("
              << code_name(rc) << ")\n";
}

int matched(const dds::DataWriter* w) {
  dds::PublicationMatchedStatus s;
  if (w->get_publication_matched_status(s) != ReturnCode_t::RETCODE_OK) return -1;
  return s.current_count;
}

int matched(const dds::DataReader* r) {
  dds::SubscriptionMatchedStatus s;
  if (r->get_subscription_matched_status(s) != ReturnCode_t::RETCODE_OK) return -1;
  return s.current_count;
}

bool wait_for_acknowledgments(dds::DataWriter* w, double seconds) {
  const auto sec = static_cast<std::int32_t>(seconds);
  const auto nsec = static_cast<std::uint32_t>((seconds - sec) * 1e9);
  return w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(sec, nsec)) == ReturnCode_t::RETCODE_OK;
}

void report_write_failure(const TopicSpec& spec, std::uint64_t failures) {
  if (failures == 1)
    std::cerr << "error: writing to '" << spec.name
              << "' failed; later failures are only counted (diagnostics: write_failures)\n";
}

void report_handler_failure(const TopicSpec& spec, const char* what, std::uint64_t failures) {
  if (failures == 1)
    std::cerr << "error: a sample of '" << spec.name << "' was dropped: " << what
              << " (later ones are only counted)\n";
}

}  // namespace detail
}  // namespace rehab::components
