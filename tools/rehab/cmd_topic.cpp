// `rehab topic list|echo|hz`: DDS tools on the components' domain (docs/CLI.md), like `ros2 topic`.
// Participants come from the components' QoS profiles file (loopback-only by default), through their runtime
// library; `list` uses a participant of its own with a listener for Fast DDS's built-in endpoint discovery.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cmd_rig.hpp"
#include "dds_cli.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "rehab/bag/rig_bag.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/topics.hpp"
#include "rehab/core/error.hpp"
#include "rehab_msgs/msg/ActuatorSafetyPubSubTypes.h"
#include "rehab_msgs/msg/CalibrationModelPubSubTypes.h"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

namespace rehab::cli {
namespace {

namespace dds = eprosima::fastdds::dds;
namespace rc = rehab::components;

// ---- YAML-ish printing, as `ros2 topic echo` ---------------------------------------------------------

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(15) << v;
  return s.str();
}

// Re-indents a block written at column 0 as the body of "key:" (prefix "  ") or of a list item ("- ").
std::string nest(const std::string& block, const std::string& first, const std::string& rest) {
  std::ostringstream out;
  std::istringstream in(block);
  std::string line;
  bool is_first = true;
  while (std::getline(in, line)) {
    out << (is_first ? first : rest) << line << "\n";
    is_first = false;
  }
  return out.str();
}

template <class T, class F>
void put_list(std::ostream& o, const std::string& key, const std::vector<T>& items, F&& item_text) {
  if (items.empty()) {
    o << key << ": []\n";
    return;
  }
  o << key << ":\n";
  for (const T& item : items) o << nest(item_text(item), "- ", "  ");
}

void put_numbers(std::ostream& o, const std::string& key, const std::vector<double>& v) {
  put_list(o, key, v, [](double x) { return num(x) + "\n"; });
}
void put_strings(std::ostream& o, const std::string& key, const std::vector<std::string>& v) {
  put_list(o, key, v, [](const std::string& x) { return x + "\n"; });
}

std::string time_text(std::int32_t sec, std::uint32_t nanosec) {
  return "sec: " + std::to_string(sec) + "\nnanosec: " + std::to_string(nanosec) + "\n";
}

std::string header_text(const std_msgs::msg::Header& h) {
  return "stamp:\n" + nest(time_text(h.stamp().sec(), h.stamp().nanosec()), "  ", "  ") +
         "frame_id: " + h.frame_id() + "\n";
}

std::string text(const sensor_msgs::msg::JointState& m) {
  std::ostringstream o;
  o << "header:\n" << nest(header_text(m.header()), "  ", "  ");
  put_strings(o, "name", m.name());
  put_numbers(o, "position", m.position());
  put_numbers(o, "velocity", m.velocity());
  put_numbers(o, "effort", m.effort());
  return o.str();
}

std::string text(const trajectory_msgs::msg::JointTrajectory& m) {
  std::ostringstream o;
  o << "header:\n" << nest(header_text(m.header()), "  ", "  ");
  put_strings(o, "joint_names", m.joint_names());
  put_list(o, "points", m.points(), [](const trajectory_msgs::msg::JointTrajectoryPoint& p) {
    std::ostringstream s;
    put_numbers(s, "positions", p.positions());
    put_numbers(s, "velocities", p.velocities());
    put_numbers(s, "accelerations", p.accelerations());
    put_numbers(s, "effort", p.effort());
    s << "time_from_start:\n"
      << nest(time_text(p.time_from_start().sec(), p.time_from_start().nanosec()), "  ", "  ");
    return s.str();
  });
  return o.str();
}

std::string text(const diagnostic_msgs::msg::DiagnosticArray& m) {
  std::ostringstream o;
  o << "header:\n" << nest(header_text(m.header()), "  ", "  ");
  put_list(o, "status", m.status(), [](const diagnostic_msgs::msg::DiagnosticStatus& st) {
    std::ostringstream s;
    s << "level: " << static_cast<int>(st.level()) << "\nname: " << st.name() << "\nmessage: " << st.message()
      << "\nhardware_id: " << st.hardware_id() << "\n";
    put_list(s, "values", st.values(), [](const diagnostic_msgs::msg::KeyValue& kv) {
      return "key: " + kv.key() + "\nvalue: " + kv.value() + "\n";
    });
    return s.str();
  });
  return o.str();
}

std::string text(const rehab_msgs::msg::LifecycleCommand& m) {
  std::ostringstream o;
  o << "header:\n"
    << nest(header_text(m.header()), "  ", "  ") << "node: " << m.node()
    << "\ntransition: " << static_cast<int>(m.transition()) << "\n";
  return o.str();
}

std::string text(const rehab_msgs::msg::CalibrationModel& m) {
  std::ostringstream o;
  o << "header:\n"
    << nest(header_text(m.header()), "  ", "  ") << "format_version: " << m.format_version()
    << "\ncreated_utc: " << m.created_utc() << "\nsha256: " << m.sha256() << "\nyaml: |\n"
    << nest(m.yaml(), "  ", "  ");
  return o.str();
}

std::string text(const rehab_msgs::msg::ActuatorSafety& m) {
  std::ostringstream o;
  o << "header:\n"
    << nest(header_text(m.header()), "  ", "  ") << "node: " << m.node()
    << "\nhardware_id: " << m.hardware_id() << "\nperiod: " << m.period()
    << "\nstate: " << static_cast<int>(m.state()) << " (" << m.state_name()
    << ")\ncause: " << static_cast<int>(m.cause()) << " (" << m.cause_name() << ")\ndetail: " << m.detail()
    << "\nestop_latched: " << (m.estop_latched() ? "true" : "false") << "\nstops: " << m.stops()
    << "\nestop_commands: " << m.estop_commands() << "\nrearm_commands: " << m.rearm_commands()
    << "\nlast_rearm_accepted: " << (m.last_rearm_accepted() ? "true" : "false")
    << "\nlast_rearm_reason: " << m.last_rearm_reason()
    << "\ndeadline_stop_latency_s: " << m.deadline_stop_latency_s() << "\n";
  put_numbers(o, "command_position", m.command_position());
  put_numbers(o, "command_velocity", m.command_velocity());
  put_numbers(o, "command_acceleration", m.command_acceleration());
  std::vector<double> limited(m.limited().begin(), m.limited().end());
  put_numbers(o, "limited", limited);
  return o.str();
}

// ---- the types `echo` and `hz` can read ----------------------------------------------------------------

struct Subscription {
  virtual ~Subscription() = default;
};

template <class Msg, class PubSubType>
struct TypedSubscription final : Subscription {
  TypedSubscription(rc::Participant& p, const rc::TopicSpec& spec, bool want_text,
                    std::function<void(std::string&&)> sink)
      : reader(p, spec, [want_text, sink = std::move(sink)](Msg&& m) { sink(want_text ? text(m) : ""); }) {}
  rc::Reader<Msg, PubSubType> reader;
};

// Called on a DDS listener thread for every sample: its text (empty unless asked for).
using Subscribe = std::function<std::unique_ptr<Subscription>(rc::Participant&, const rc::TopicSpec&, bool,
                                                              std::function<void(std::string&&)>)>;

struct KnownType {
  std::string ros_name;  // sensor_msgs/msg/JointState
  std::string dds_name;  // sensor_msgs::msg::dds_::JointState_
  Subscribe subscribe;
};

template <class Msg, class PubSubType>
KnownType known(const std::string& ros_name) {
  PubSubType support;
  return {ros_name, support.getName(),
          [](rc::Participant& p, const rc::TopicSpec& spec, bool want_text,
             std::function<void(std::string &&)> sink) -> std::unique_ptr<Subscription> {
            return std::make_unique<TypedSubscription<Msg, PubSubType>>(p, spec, want_text, std::move(sink));
          }};
}

struct KnownTypeTable {
  std::vector<KnownType> types;
  template <class Msg, class PubSubType>
  void add(const std::string& ros_name) {
    types.push_back(known<Msg, PubSubType>(ros_name));
  }
};

// The rig's types (bag::for_each_rig_type, the one list shared with record and play).
const std::vector<KnownType>& known_types() {
  static const std::vector<KnownType> types = [] {
    KnownTypeTable table;
    bag::for_each_rig_type(table);
    return table.types;
  }();
  return types;
}

std::string known_type_names() {
  std::string s;
  for (const KnownType& t : known_types()) s += (s.empty() ? "" : ", ") + t.ros_name;
  return s;
}

using rc::rig_topics;
using rc::RigTopic;

// "pkg::msg::dds_::Name_" -> "pkg/msg/Name"; anything else unchanged.
std::string ros_type_name(const std::string& dds_name) {
  const std::string marker = "::msg::dds_::";
  const auto at = dds_name.find(marker);
  if (at == std::string::npos || dds_name.empty() || dds_name.back() != '_') return dds_name;
  return dds_name.substr(0, at) + "/msg/" +
         dds_name.substr(at + marker.size(), dds_name.size() - at - marker.size() - 1);
}

// ---- discovery -----------------------------------------------------------------------------------------

// A participant without endpoints that records every topic (name -> type names) its built-in discovery
// reports from remote writers and readers.
class Discovery final : public dds::DomainParticipantListener {
 public:
  explicit Discovery(const DdsOptions& o) {
    dds::DomainParticipantQos qos = rc::participant_qos(o.participant_profile, o.settings(), "rehab/topic");
    // A discovery-server client hears only of the endpoints that match its own; listing every topic needs
    // what a SUPER_CLIENT gets: all the servers know.
    auto& protocol = qos.wire_protocol().builtin.discovery_config.discoveryProtocol;
    if (protocol == eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT)
      protocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::SUPER_CLIENT;
    participant_ = dds::DomainParticipantFactory::get_instance()->create_participant(
        static_cast<dds::DomainId_t>(o.domain), qos, this);
    if (participant_ == nullptr && !o.secure_dir.empty())
      throw rc::DdsError(rc::detail::participant_refused(o.settings(), "participant 'rehab/topic'"));
    if (participant_ == nullptr)
      throw rc::DdsError("cannot create the DDS participant 'rehab/topic' on domain " +
                         std::to_string(o.domain) + " with profile '" + o.participant_profile +
                         "' (domain ids 0-232)");
  }
  ~Discovery() override {
    if (dds::DomainParticipantFactory::get_instance()->delete_participant(participant_) !=
        ReturnCode_t::RETCODE_OK)
      std::cerr << "rehab topic: warning: deleting the discovery participant failed\n";
  }
  Discovery(const Discovery&) = delete;
  Discovery& operator=(const Discovery&) = delete;

  // Every DDS topic seen: its type names, and the writers and readers alive on it now (by GUID).
  struct TopicSeen {
    std::set<std::string> types;
    std::set<std::string> writers;
    std::set<std::string> readers;
  };
  std::map<std::string, std::set<std::string>> topics() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::map<std::string, std::set<std::string>> out;
    for (const auto& [name, seen] : topics_) out[name] = seen.types;
    return out;
  }
  std::optional<TopicSeen> topic(const std::string& dds_name) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = topics_.find(dds_name);
    if (it == topics_.end()) return std::nullopt;
    return it->second;
  }

 private:
  template <class Guid>
  void update(const std::string& topic, const std::string& type, const Guid& guid, bool alive, bool writer) {
    std::ostringstream id;
    id << guid;
    std::lock_guard<std::mutex> lock(mutex_);
    TopicSeen& seen = topics_[topic];
    seen.types.insert(type);
    std::set<std::string>& endpoints = writer ? seen.writers : seen.readers;
    if (alive)
      endpoints.insert(id.str());
    else
      endpoints.erase(id.str());
  }
  void on_publisher_discovery(dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using W = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    if (info.status == W::CHANGED_QOS_WRITER) return;
    update(info.info.topicName().to_string(), info.info.typeName().to_string(), info.info.guid(),
           info.status == W::DISCOVERED_WRITER, true);
  }
  void on_subscriber_discovery(dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using R = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
    if (info.status == R::CHANGED_QOS_READER) return;
    update(info.info.topicName().to_string(), info.info.typeName().to_string(), info.info.guid(),
           info.status == R::DISCOVERED_READER, false);
  }

  dds::DomainParticipant* participant_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, TopicSeen> topics_;
};

// ---- options and commands ------------------------------------------------------------------------------

bool time_left(SteadyClock::time_point end, double duration_s) {
  return duration_s <= 0 || SteadyClock::now() < end;
}

struct ListOptions {
  double spin_time_s = 2.0;
  bool show_types = false;
  bool dds_names = false;
};

// Returns false when discovery found no topic at all (said on stderr).
bool run_list(const DdsOptions& o, const ListOptions& l) {
  rc::load_profiles(o.qos_profiles);
  StopOnSignal stop;
  Discovery discovery(o);
  const auto end = deadline(l.spin_time_s);
  while (SteadyClock::now() < end && !stop.stopped()) sleep_a_bit();
  std::size_t shown = 0;
  const auto all = discovery.topics();
  for (const auto& [topic, types] : all) {
    const std::optional<std::string> ros = rc::ros_topic_name_of(topic);
    if (!ros && !l.dds_names) continue;  // not a ROS 2 topic (as ros2 topic list, which hides them)
    std::string names;
    for (const std::string& t : types) names += (names.empty() ? "" : ", ") + ros_type_name(t);
    std::cout << (l.dds_names ? topic : *ros);
    if (l.show_types) std::cout << " [" << names << "]";
    std::cout << "\n";
    ++shown;
  }
  if (shown == 0)
    std::cerr << "rehab topic list: no " << (all.empty() || l.dds_names ? "" : "ROS 2 ")
              << "topics seen on domain " << o.domain << " within " << num(l.spin_time_s)
              << " s (--spin-time): is the rig running, on this domain (--domain, ROS_DOMAIN_ID) and "
                 "participant profile?\n";
  return shown > 0;
}

void run_info(const DdsOptions& o, const std::string& topic, double spin_time_s) {
  rc::load_profiles(o.qos_profiles);
  StopOnSignal stop;
  const std::string dds_name = rc::dds_topic_name_of(topic);
  Discovery discovery(o);
  const auto end = deadline(spin_time_s);
  while (SteadyClock::now() < end && !stop.stopped()) sleep_a_bit();
  const std::optional<Discovery::TopicSeen> seen = discovery.topic(dds_name);
  std::set<std::string> types;
  for (const RigTopic& t : rig_topics())
    if (t.spec->name == dds_name) types.insert(t.ros_type);
  if (seen)
    for (const std::string& t : seen->types) types.insert(ros_type_name(t));
  std::string type;
  for (const std::string& t : types) type += (type.empty() ? "" : ", ") + t;
  if (!seen && type.empty())
    throw InputError("topic '" + topic +
                     "' is not a rehab-rig topic and no writer or reader of it was seen on domain " +
                     std::to_string(o.domain) + " within " + num(spin_time_s) + " s (--spin-time)");
  std::cout << "Type: " << type << "\n"
            << "Publisher count: " << (seen ? seen->writers.size() : 0) << "\n"
            << "Subscription count: " << (seen ? seen->readers.size() : 0) << "\n";
}

// The topic's spec and type: the rig's table first, else what discovery sees within `wait_s`.
std::pair<rc::TopicSpec, const KnownType*> resolve(const DdsOptions& o, const std::string& name,
                                                   double wait_s, const StopOnSignal& stop) {
  const std::string topic = rc::dds_topic_name_of(name);
  std::string ros_type;
  rc::TopicSpec spec{topic, "rehab_stream_writer", "rehab_stream_reader"};
  for (const RigTopic& t : rig_topics())
    if (t.spec->name == topic) {
      spec = *t.spec;
      ros_type = t.ros_type;
    }
  if (ros_type.empty()) {
    Discovery discovery(o);
    const auto end = deadline(wait_s);
    std::set<std::string> types;
    while (types.empty() && SteadyClock::now() < end && !stop.stopped()) {
      const auto all = discovery.topics();
      const auto it = all.find(topic);
      if (it != all.end()) types = it->second;
      if (types.empty()) sleep_a_bit();
    }
    if (types.empty()) {
      std::string rig;
      for (const RigTopic& t : rig_topics())
        rig += (rig.empty() ? "" : ", ") + bag::ros_topic_name(t.spec->name);
      throw InputError("topic '" + name +
                       "' is not a rehab-rig topic and no writer or reader of it was seen on " + "domain " +
                       std::to_string(o.domain) + " within " + num(wait_s) +
                       " s (--wait); rehab-rig topics: " + rig);
    }
    ros_type = ros_type_name(*types.begin());
  }
  for (const KnownType& k : known_types())
    if (k.ros_name == ros_type) return {spec, &k};
  throw InputError("topic '" + name + "' has type " + ros_type +
                   ", which rehab topic cannot read; known types: " + known_type_names());
}

struct Received {
  std::mutex mutex;
  std::deque<std::string> texts;
  std::deque<SteadyClock::time_point> arrivals;
};

void run_echo(const DdsOptions& o, const std::string& topic, int count, double duration_s, double wait_s) {
  rc::load_profiles(o.qos_profiles);
  StopOnSignal stop;
  const auto [spec, type] = resolve(o, topic, wait_s, stop);
  rc::Participant participant(o.domain, o.participant_profile, o.settings(), "rehab/topic");
  auto received = std::make_shared<Received>();
  auto subscription = type->subscribe(participant, spec, true, [received](std::string&& t) {
    std::lock_guard<std::mutex> lock(received->mutex);
    received->texts.push_back(std::move(t));
  });
  const auto end = deadline(duration_s);
  int printed = 0;
  while ((count <= 0 || printed < count) && time_left(end, duration_s) && !stop.stopped()) {
    std::deque<std::string> batch;
    {
      std::lock_guard<std::mutex> lock(received->mutex);
      batch.swap(received->texts);
    }
    for (const std::string& t : batch) {
      if (count > 0 && printed >= count) break;
      std::cout << t << "---\n";
      ++printed;
    }
    std::cout.flush();
    if (batch.empty()) sleep_a_bit();
  }
  subscription.reset();
  if (count > 0 && printed < count && !stop.stopped())
    throw InputError("topic '" + topic + "': " + std::to_string(printed) + " of " + std::to_string(count) +
                     " samples within " + num(duration_s) + " s (--duration)");
}

// Rate over the arrival times of the last `window` samples; false with fewer than two.
bool print_rate(const std::deque<SteadyClock::time_point>& arrivals) {
  if (arrivals.size() < 2) return false;
  std::vector<double> dt;
  for (std::size_t i = 1; i < arrivals.size(); ++i)
    dt.push_back(std::chrono::duration<double>(arrivals[i] - arrivals[i - 1]).count());
  double sum = 0;
  for (double d : dt) sum += d;
  const double mean = sum / static_cast<double>(dt.size());
  double var = 0;
  for (double d : dt) var += (d - mean) * (d - mean);
  const double sd = std::sqrt(var / static_cast<double>(dt.size()));
  std::cout << std::fixed << std::setprecision(3) << "average rate: " << (mean > 0 ? 1.0 / mean : 0.0) << "\n"
            << std::setprecision(6) << "\tmin: " << *std::min_element(dt.begin(), dt.end())
            << "s max: " << *std::max_element(dt.begin(), dt.end()) << "s std dev: " << sd
            << "s window: " << arrivals.size() << "\n"
            << std::defaultfloat;
  std::cout.flush();
  return true;
}

void run_hz(const DdsOptions& o, const std::string& topic, int window, double duration_s, double wait_s) {
  rc::load_profiles(o.qos_profiles);
  StopOnSignal stop;
  const auto [spec, type] = resolve(o, topic, wait_s, stop);
  rc::Participant participant(o.domain, o.participant_profile, o.settings(), "rehab/topic");
  auto received = std::make_shared<Received>();
  const auto max_size = static_cast<std::size_t>(window);
  auto subscription = type->subscribe(participant, spec, false, [received, max_size](std::string&&) {
    const auto now = SteadyClock::now();
    std::lock_guard<std::mutex> lock(received->mutex);
    received->arrivals.push_back(now);
    while (received->arrivals.size() > max_size) received->arrivals.pop_front();
  });
  const auto end = deadline(duration_s);
  auto next_print = SteadyClock::now() + std::chrono::seconds(1);
  bool any = false;
  auto report = [&] {
    std::deque<SteadyClock::time_point> copy;
    {
      std::lock_guard<std::mutex> lock(received->mutex);
      copy = received->arrivals;
    }
    any = print_rate(copy) || any;
  };
  while (time_left(end, duration_s) && !stop.stopped()) {
    sleep_a_bit();
    if (SteadyClock::now() >= next_print) {
      report();
      next_print += std::chrono::seconds(1);
    }
  }
  report();
  subscription.reset();
  if (!any) std::cerr << "rehab topic hz: " << topic << ": fewer than two samples received\n";
}

}  // namespace

void add_topic_command(CLI::App& app) {
  auto* topic = app.add_subcommand(
      "topic", "Topics of the rig: list, info, echo, hz (as ros2 topic; ROS or DDS names)");
  topic->require_subcommand(1);

  auto* list = topic->add_subcommand(
      "list", "ROS 2 topics seen on the domain within --spin-time (exit 1 when none is seen)");
  auto list_opts = std::make_shared<DdsOptions>();
  auto list_how = std::make_shared<ListOptions>();
  list_opts->add_to(*list);
  list->add_option("--spin-time,--duration", list_how->spin_time_s, "seconds of discovery before listing")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  list->add_flag("-t,--show-types", list_how->show_types, "the topic's type after its name");
  list->add_flag("--dds-names", list_how->dds_names, "DDS names (rt/...), non-ROS DDS topics included");
  list->callback([=] {
    bool found = true;
    with_dds_errors("rehab topic", [&] { found = run_list(*list_opts, *list_how); });
    if (!found) throw CLI::RuntimeError(1);
  });

  auto* info = topic->add_subcommand("info", "A topic's type and its publisher and subscription counts");
  auto info_opts = std::make_shared<DdsOptions>();
  auto info_topic = std::make_shared<std::string>();
  auto info_spin = std::make_shared<double>(2.0);
  info_opts->add_to(*info);
  info->add_option("topic", *info_topic, "ROS 2 name (/rehab/arm/joint_states) or DDS name (rt/...)")
      ->required();
  info->add_option("--spin-time", *info_spin, "seconds of discovery before counting")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  info->callback(
      [=] { with_dds_errors("rehab topic", [&] { run_info(*info_opts, *info_topic, *info_spin); }); });

  struct Common {
    DdsOptions dds;
    std::string topic;
    double duration_s = 0;
    double wait_s = 5;
  };
  auto add_common = [](CLI::App& cmd, Common& c) {
    c.dds.add_to(cmd);
    cmd.add_option("topic", c.topic, "ROS 2 name (/rehab/arm/joint_states) or DDS name (rt/...)")->required();
    cmd.add_option("--duration", c.duration_s, "stop after this many seconds (0: at Ctrl-C)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1e6));
    cmd.add_option("--wait", c.wait_s, "for a topic not of the rig: seconds to discover its type")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 3600.0));
  };

  auto* echo = topic->add_subcommand("echo", "Print the samples of a topic (YAML-ish, '---' after each)");
  auto echo_opts = std::make_shared<Common>();
  auto count = std::make_shared<int>(0);
  add_common(*echo, *echo_opts);
  auto* count_option = echo->add_option("--count", *count, "stop after this many samples (0: no limit)")
                           ->capture_default_str()
                           ->check(CLI::Range(0, 1000000000));
  auto once = std::make_shared<bool>(false);
  echo->add_flag("--once", *once, "print the first sample, then exit (as --count 1)")->excludes(count_option);
  echo->callback([=] {
    if (*once) *count = 1;
    with_dds_errors("rehab topic", [&] {
      run_echo(echo_opts->dds, echo_opts->topic, *count, echo_opts->duration_s, echo_opts->wait_s);
    });
  });

  auto* hz = topic->add_subcommand("hz", "Rate of a topic: average, min/max/std dev of the interval");
  auto hz_opts = std::make_shared<Common>();
  auto window = std::make_shared<int>(10000);
  add_common(*hz, *hz_opts);
  hz->add_option("--window", *window, "samples in the window")
      ->capture_default_str()
      ->check(CLI::Range(2, 10000000));
  hz->callback([=] {
    with_dds_errors("rehab topic", [&] {
      run_hz(hz_opts->dds, hz_opts->topic, *window, hz_opts->duration_s, hz_opts->wait_s);
    });
  });
}

}  // namespace rehab::cli
