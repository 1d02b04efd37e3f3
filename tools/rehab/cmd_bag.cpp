// `rehab record`, `rehab play`, `rehab bag info` and `rehab bag reindex`: rosbag2-compatible bags (SQLite3
// or MCAP) of the rig's topics (docs/CLI.md, layout in docs/FORMATS.md "Bags"), like
// `ros2 bag record|play|info|reindex`. play and info read every rosbag2 sqlite3 era and MCAP.
//
//   rehab record -o out/session --idle 3 /rehab/arm/joint_states /rehab/leg/joint_states /rehab/leg/setpoints
//   rehab record -o out/s2 --storage mcap --compression lz4 /rehab/arm/joint_states
//   rehab play out/session --rate 2 --min-subscribers 1
//   rehab play out/imu_bag --min-subscribers 1      # an IMU bag: sensor_msgs/msg/Imu on its own topics
//   rehab bag info out/session
//   rehab bag info out/killed/killed_0.mcap --recover   # the intact messages of a damaged MCAP file
//   rehab bag reindex out/killed       # metadata.yaml again, from the .db3 or .mcap (a killed recorder)
//
// record audits the sequence numbers of the sample streams (docs/TOPICS.md) and exits 4 when samples were
// lost (unless --allow-loss); the bag is complete in every case, also after Ctrl-C.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "cli_common.hpp"
#include "cmd_rig.hpp"
#include "dds_cli.hpp"
#include "rehab/bag/audit.hpp"
#include "rehab/bag/bag.hpp"
#include "rehab/bag/rig_bag.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/core/error.hpp"

namespace rehab::cli {
namespace {

namespace fs = std::filesystem;
namespace rc = rehab::components;
using SteadyClock = std::chrono::steady_clock;

constexpr int kExitSamplesLost = 4;

std::string rig_topic_names() {
  std::string s;
  for (const rc::RigTopic& t : rc::rig_topics())
    s += (s.empty() ? "" : ", ") + bag::ros_topic_name(t.spec->name);
  return s;
}

std::string seconds_text(double s) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3) << s;
  return o.str();
}

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// ---- record ----------------------------------------------------------------------------------------------

struct RecordOptions {
  DdsOptions dds;
  std::string output;
  std::vector<std::string> topics;
  double duration_s = 0;
  double idle_s = 0;
  std::string idle_topic;
  std::uint64_t count = 0;
  bool allow_loss = false;
  std::string storage = "sqlite3";
  std::string compression = "zstd";
};

// The unit of the joint angles `rehab record` writes into every bag it makes (docs/FORMATS.md "Bags").
constexpr const char* kRecordedAngleUnit = "rad";

struct Received {
  std::size_t topic = 0;
  std::int64_t timestamp_ns = 0;
  std::vector<std::uint8_t> cdr;
  std::string frame_id;
};

class Inbox final {
 public:
  void push(Received&& r) {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(r));
  }
  std::deque<Received> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::deque<Received> out;
    out.swap(queue_);
    return out;
  }

 private:
  std::mutex mutex_;
  std::deque<Received> queue_;
};

// The rig topics named on the command line, DDS or ROS 2 names, each once, in the given order.
std::vector<const rc::RigTopic*> resolve_topics(const std::vector<std::string>& names) {
  std::vector<const rc::RigTopic*> out;
  for (const std::string& n : names) {
    const rc::RigTopic* t = bag::find_rig_topic(n);
    require(t != nullptr, "record: topic '" + n + "' is not a rehab-rig topic; known: " + rig_topic_names() +
                              " (DDS names rt/... work too)");
    require(bag::find_cdr_type(t->ros_type) != nullptr,
            "record: topic '" + n + "' has type " + t->ros_type + ", which cannot be recorded");
    if (std::find(out.begin(), out.end(), t) == out.end()) out.push_back(t);
  }
  require(!out.empty(), "record: name at least one topic");
  return out;
}

void write_audit(const std::string& path, const std::vector<bag::SeqAudit>& audits, bool lost) {
  std::ofstream f(path);
  f << "# rehab record: sequence audit of every recorded topic (docs/FORMATS.md \"Bags\")\n"
    << "lost: " << (lost ? "true" : "false") << "\ntopics:\n";
  for (const bag::SeqAudit& a : audits) f << a.yaml();
  require(static_cast<bool>(f), path + ": cannot write");
}

int run_record(const RecordOptions& o) {
  const std::vector<const rc::RigTopic*> topics = resolve_topics(o.topics);
  // --idle watches one topic (--idle-topic; default the arm stream when recorded, which ends with the
  // session, unlike /diagnostics or the actuator's state that keep coming), else every topic.
  std::optional<std::size_t> idle_topic;
  const std::string idle_name = o.idle_topic.empty() ? "/rehab/arm/joint_states" : o.idle_topic;
  for (std::size_t i = 0; i < topics.size(); ++i)
    if (topics[i] == bag::find_rig_topic(idle_name)) idle_topic = i;
  require(idle_topic || o.idle_topic.empty(), "record: --idle-topic " + o.idle_topic + " is not recorded");
  std::error_code ec;
  require(!fs::exists(o.output, ec),
          o.output + ": already exists; a bag is never overwritten (choose another -o)");
  rc::load_profiles(o.dds.qos_profiles);
  StopOnSignal stop;
  // The participant and its readers first: one the DDS-Security permissions refuse leaves no bag behind.
  rc::Participant participant(o.dds.domain, o.dds.participant_profile, o.dds.settings(), "rehab/record");
  auto inbox = std::make_shared<Inbox>();
  std::vector<std::unique_ptr<bag::Endpoint>> readers;
  for (std::size_t i = 0; i < topics.size(); ++i)
    readers.push_back(bag::find_cdr_type(topics[i]->ros_type)
                          ->subscribe(participant, bag::recorder_spec(*topics[i]->spec),
                                      [inbox, i](std::vector<std::uint8_t>&& cdr, std::string&& frame_id) {
                                        inbox->push({i, wall_ns(), std::move(cdr), std::move(frame_id)});
                                      }));
  bag::WriterOptions wo;
  wo.storage = o.storage == "mcap" ? bag::Storage::kMcap : bag::Storage::kSqlite3;
  wo.compression = o.compression;
  wo.angle_unit = kRecordedAngleUnit;
  bag::BagWriter writer(o.output, wo);
  std::vector<std::int64_t> ids;
  std::vector<bag::SeqAudit> audits;
  for (std::size_t i = 0; i < topics.size(); ++i) {
    const rc::RigTopic& t = *topics[i];
    const std::string ros_name = bag::ros_topic_name(t.spec->name);
    ids.push_back(writer.add_topic(
        {ros_name, t.ros_type, "cdr", bag::offered_qos_yaml(participant, *t.spec), 0, 0, ""}));
    audits.emplace_back(ros_name);
  }
  std::cout << "Recording " << topics.size() << " topics on domain " << o.dds.domain << " to " << o.output
            << "\n"
            << std::flush;

  const auto start = SteadyClock::now();
  auto last_flush = start;
  std::string why = "Ctrl-C";
  bool any_watched = false;
  auto last_watched = start;
  std::uint64_t after_count = 0;  // arrived once --count messages were recorded: not recorded
  auto store = [&](std::deque<Received>&& batch) {
    for (Received& r : batch) {
      if (o.count > 0 && writer.message_count() >= o.count) {
        ++after_count;
        continue;
      }
      writer.write(ids[r.topic], r.timestamp_ns, r.cdr);
      if (r.frame_id != rc::kEndOfStreamFrameId) audits[r.topic].add(rc::parse_seq_frame_id(r.frame_id));
      if (!idle_topic || r.topic == *idle_topic) {
        any_watched = true;
        last_watched = SteadyClock::now();
      }
    }
  };
  while (!stop.stopped()) {
    std::deque<Received> batch = inbox->take();
    const auto now = SteadyClock::now();
    if (!batch.empty()) store(std::move(batch));
    if (now - last_flush > std::chrono::milliseconds(500)) {
      writer.flush();
      last_flush = now;
    }
    const double elapsed = std::chrono::duration<double>(now - start).count();
    if (o.duration_s > 0 && elapsed >= o.duration_s) {
      why = "--duration " + seconds_text(o.duration_s) + " s";
      break;
    }
    if (o.count > 0 && writer.message_count() >= o.count) {
      why = "--count " + std::to_string(o.count);
      break;
    }
    if (o.idle_s > 0 && any_watched &&
        std::chrono::duration<double>(now - last_watched).count() >= o.idle_s) {
      why = "--idle: no " + (idle_topic ? audits[*idle_topic].topic() : std::string("message")) + " for " +
            seconds_text(o.idle_s) + " s";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (std::size_t i = 0; i < readers.size(); ++i) audits[i].set_middleware_lost(readers[i]->lost());
  readers.clear();  // no callback after this
  store(inbox->take());
  const bag::BagInfo info = writer.close();

  bool lost = false;
  for (const bag::SeqAudit& a : audits) lost = lost || a.lost_any();
  write_audit((fs::path(o.output) / "audit.yaml").string(), audits, lost);
  std::cout << "Stopped (" << why << ") after "
            << seconds_text(std::chrono::duration<double>(SteadyClock::now() - start).count()) << " s"
            << (after_count > 0
                    ? " (" + std::to_string(after_count) + " messages after the stop not recorded)"
                    : "")
            << ". Sequence audit:\n";
  for (const bag::SeqAudit& a : audits) std::cout << "  " << a.line() << "\n";
  std::cout << "Bag written to " << o.output << " (" << info.message_count << " messages, "
            << info.topics.size() << " topics; " << fs::path(info.db_file).filename().string()
            << ", metadata.yaml, audit.yaml)\n";
  if (lost) {
    std::cerr << "rehab record: samples were lost (see " << (fs::path(o.output) / "audit.yaml").string()
              << ")" << (o.allow_loss ? "; --allow-loss: exit 0" : "") << "\n";
    return o.allow_loss ? 0 : kExitSamplesLost;
  }
  return 0;
}

// ---- play ------------------------------------------------------------------------------------------------

constexpr SteadyClock::duration kMinPass = std::chrono::milliseconds(10);  // shortest --loop pass
constexpr double kMaxOffsetNs = 1e17;  // about 3 years of play: far beyond a session, far below int64

// When each message is due after the start of a pass (timestamps are sorted), overflow-checked: a bag whose
// timestamps overflow int64 differences, or whose span at `rate` exceeds kMaxOffsetNs, is refused up front.
template <class Plan>
std::vector<SteadyClock::duration> play_offsets(const Plan& plan, const std::string& db, double rate) {
  std::vector<SteadyClock::duration> out;
  out.reserve(plan.size());
  if (plan.empty()) return out;
  const std::int64_t t0 = plan.front().first->timestamp_ns;
  for (const auto& [m, t] : plan) {
    std::int64_t d = 0;
    require(!__builtin_sub_overflow(m->timestamp_ns, t0, &d) && d >= 0,
            db + ": " + t->info->name + " message at " + std::to_string(m->timestamp_ns) +
                " ns: its distance from the first message (" + std::to_string(t0) +
                " ns) is negative or overflows 64-bit nanoseconds");
    const double scaled = static_cast<double>(d) / rate;
    require(scaled <= kMaxOffsetNs, db + ": " + t->info->name + " message at " +
                                        std::to_string(m->timestamp_ns) + " ns is " + std::to_string(d) +
                                        " ns after the first: too far to play at x" + std::to_string(rate));
    out.push_back(std::chrono::duration_cast<SteadyClock::duration>(
        std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(scaled)))));
  }
  return out;
}

struct PlayOptions {
  DdsOptions dds;
  std::string bag;
  double rate = 1.0;
  std::vector<std::string> topics;
  bool loop = false;
  bool recover = false;
  std::string unmarked_angle_unit;  // --angle-unit
  int min_subscribers = 0;
  double wait_timeout_s = 10.0;
};

struct PlayedTopic {
  const bag::TopicInfo* info;
  const rc::RigTopic* rig;
  const bag::CdrType* type;
  std::unique_ptr<bag::CdrPublisher> publisher;
  // An IMU topic (sensor_msgs/msg/Imu) is no rig topic: played on its own name with the IMU profiles
  // (a ROS 2 driver's SensorDataQoS), its spec owned here.
  std::shared_ptr<const rc::TopicSpec> own_spec;
  const rc::TopicSpec& spec() const { return own_spec ? *own_spec : *rig->spec; }
};

// IMU bags (rehab imu synth, ros2 bag record of a driver): one sensor_msgs/msg/Imu topic per segment, on
// any name, for the sensor bridge's source.kind imu (docs/IMU.md).
constexpr const char* kImuType = "sensor_msgs/msg/Imu";

std::vector<PlayedTopic> playable_topics(const bag::BagReader& reader,
                                         const std::vector<std::string>& wanted) {
  const std::string& db = reader.info().db_file;
  std::vector<PlayedTopic> out;
  for (const bag::TopicInfo& t : reader.info().topics) {
    if (!wanted.empty() && std::none_of(wanted.begin(), wanted.end(), [&](const std::string& w) {
          return bag::ros_topic_name(w) == t.name;
        }))
      continue;
    if (t.type == kImuType) {
      const bag::CdrType* imu_type = bag::find_cdr_type(t.type);
      require(imu_type != nullptr, db + ": topic " + t.name + ": sensor_msgs/msg/Imu is not a known type");
      auto spec = std::make_shared<const rc::TopicSpec>(
          rc::TopicSpec{bag::dds_topic_name(t.name), "rehab_imu_writer", "rehab_imu_reader"});
      out.push_back({&t, nullptr, imu_type, nullptr, spec});
      continue;
    }
    const rc::RigTopic* rig = bag::find_rig_topic(t.name);
    require(rig != nullptr, db + ": topic " + t.name + " is not a rehab-rig topic (" + rig_topic_names() +
                                "); choose the topics to play with --topics");
    require(rig->ros_type == t.type,
            db + ": topic " + t.name + " is recorded as " + t.type + " but the rig's is " + rig->ros_type);
    const bag::CdrType* type = bag::find_cdr_type(t.type);
    require(type != nullptr, db + ": topic " + t.name + " has unknown type " + t.type +
                                 " (known: " + bag::known_cdr_type_names() + ")");
    out.push_back({&t, rig, type, nullptr, nullptr});
  }
  for (const std::string& w : wanted)
    require(reader.topic(bag::ros_topic_name(w)) != nullptr, db + ": holds no topic " + w);
  require(!out.empty(), db + ": no topic to play");
  return out;
}

// What --recover left out of a damaged bag, on stderr: read, but not silently.
void warn_problems(const char* command, const bag::BagReader& reader) {
  for (const std::string& p : reader.info().problems)
    std::cerr << command << ": warning: " << reader.info().db_file << ": " << p << "\n";
}

void run_play(const PlayOptions& o) {
  const bag::BagReader reader(o.bag, {o.recover, o.unmarked_angle_unit});
  warn_problems("rehab play", reader);
  std::unique_ptr<rc::Participant> participant;  // outlives the publishers in `topics`
  std::vector<PlayedTopic> topics = playable_topics(reader, o.topics);
  std::vector<std::pair<const bag::Message*, PlayedTopic*>> plan;
  const std::vector<bag::Message> messages = reader.messages();
  for (const bag::Message& m : messages)
    for (PlayedTopic& t : topics)
      if (t.info->id == m.topic_id) plan.emplace_back(&m, &t);
  // Every sample is decoded once before anything is sent: a bad bag is refused whole, not half played.
  for (std::size_t i = 0; i < plan.size(); ++i)
    plan[i].second->type->check(plan[i].first->data, reader.info().db_file + ": " +
                                                         plan[i].second->info->name + " message at " +
                                                         std::to_string(plan[i].first->timestamp_ns) + " ns");
  const std::vector<SteadyClock::duration> due = play_offsets(plan, reader.info().db_file, o.rate);
  // A bag of degrees (its marker, or --angle-unit deg for a rehab-rig 0.1 bag) is played in radians, as the
  // wire is now, so that a rig of today never takes them for radians; a bag that does not say is refused.
  // Converted once before the first is sent (only then: a radians bag plays its own bytes).
  std::vector<std::vector<std::uint8_t>> converted;
  // IMU messages hold no joint angle: a bag of IMU topics only needs no angle unit.
  const bool has_angles =
      std::any_of(topics.begin(), topics.end(), [](const PlayedTopic& t) { return !t.own_spec; });
  const bool in_degrees = has_angles && bag::angle_unit_to_play(reader.info()) == "deg";
  if (in_degrees) {
    converted.reserve(plan.size());
    for (const auto& [m, t] : plan)
      converted.push_back(bag::degrees_message_in_radians(t->info->type, m->data,
                                                          reader.info().db_file + ": " + t->info->name));
  }
  if (in_degrees)
    std::cerr << "rehab play: " << o.bag << " holds angles in degrees ("
              << bag::angle_unit_source(reader.info())
              << "): played in radians, as the rig's topics carry them (docs/TOPICS.md)\n";
  // One pass lasts the bag's span plus one mean message period, at least kMinPass: --loop over a bag of a
  // single timestamp paces itself instead of spinning.
  const SteadyClock::duration span = due.empty() ? SteadyClock::duration::zero() : due.back();
  const SteadyClock::duration pass = std::max<SteadyClock::duration>(
      due.size() > 1 ? span + span / static_cast<long>(due.size() - 1) : span, kMinPass);
  rc::load_profiles(o.dds.qos_profiles);
  StopOnSignal stop;
  participant = std::make_unique<rc::Participant>(o.dds.domain, o.dds.participant_profile, o.dds.settings(),
                                                  "rehab/play");
  for (PlayedTopic& t : topics) t.publisher = t.type->advertise(*participant, t.spec());
  std::cout << "Playing " << plan.size() << " messages of " << topics.size() << " topics from " << o.bag
            << " at x" << o.rate << " on domain " << o.dds.domain << "\n"
            << std::flush;

  // As the sensor bridge: wait for the expected subscribers on every topic, then start anyway (warning).
  const auto wait_end = SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(
                                                 std::chrono::duration<double>(o.wait_timeout_s));
  auto matched = [&] {
    int m = 1 << 30;
    for (const PlayedTopic& t : topics) m = std::min(m, t.publisher->matched());
    return m;
  };
  while (matched() < o.min_subscribers && !stop.stopped() &&
         (o.wait_timeout_s <= 0 || SteadyClock::now() < wait_end))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (matched() < o.min_subscribers && !stop.stopped())
    std::cerr << "rehab play: warning: starting with fewer than " << o.min_subscribers
              << " subscribers on every topic (--wait-timeout)\n";

  std::uint64_t sent = 0, failed = 0;
  const auto started = SteadyClock::now();
  auto anchor = SteadyClock::now();
  auto sleep_until = [&](SteadyClock::time_point when) {
    while (SteadyClock::now() < when && !stop.stopped())
      std::this_thread::sleep_for(
          std::min<SteadyClock::duration>(when - SteadyClock::now(), std::chrono::milliseconds(20)));
  };
  bool first_pass = true;
  do {
    if (plan.empty()) break;
    if (!first_pass) {
      anchor += pass;
      sleep_until(anchor);
    }
    first_pass = false;
    for (std::size_t i = 0; i < plan.size(); ++i) {
      const auto& [m, t] = plan[i];
      if (stop.stopped()) break;
      sleep_until(anchor + due[i]);
      if (stop.stopped()) break;
      if (t->publisher->publish(in_degrees ? converted[i] : m->data,
                                reader.info().db_file + ": " + t->info->name))
        ++sent;
      else
        ++failed;
    }
  } while (o.loop && !stop.stopped());
  for (PlayedTopic& t : topics)
    if (t.publisher->matched() > 0 && !t.publisher->wait_for_acknowledgments(5.0))
      std::cerr << "rehab play: warning: not every " << t.info->name << " message was acknowledged\n";
  std::cout << "Played " << sent << " messages in "
            << seconds_text(std::chrono::duration<double>(SteadyClock::now() - started).count()) << " s"
            << (stop.stopped() ? " (stopped)" : "") << "\n";
  if (failed > 0) throw rc::DdsError(std::to_string(failed) + " writes failed");
}

// ---- bag info --------------------------------------------------------------------------------------------

void run_info(const std::string& path, const bag::ReadOptions& options) {
  const bag::BagReader reader(path, options);
  const bag::BagInfo& i = reader.info();
  const std::string dir = i.dir;
  std::string storage = bag::to_string(i.storage);
  if (i.storage == bag::Storage::kSqlite3)
    storage += " (schema " + std::to_string(i.schema_version) +
               (i.ros_distro.empty() ? "" : ", " + i.ros_distro) + ")";
  else {
    std::string chunks;
    for (const std::string& c : i.compression) chunks += (chunks.empty() ? "" : ", ") + c;
    storage += " (chunks: " + (chunks.empty() ? std::string("none written") : chunks) + ")";
  }
  std::cout << "Files:             " << i.db_file << "\n"
            << "Bag size:          " << fs::file_size(i.db_file) << " bytes\n"
            << "Storage id:        " << storage << "\n"
            << "Metadata version:  "
            << (i.metadata_version > 0 ? std::to_string(i.metadata_version) : "none (a bare file)") << "\n"
            << "Duration:          " << seconds_text(static_cast<double>(i.duration_ns) * 1e-9) << " s\n"
            << "Start:             " << i.starting_time_ns << " ns since epoch\n"
            << "Messages:          " << i.message_count << "\n"
            << "Angle unit:        " << i.angle_unit << " (" << bag::angle_unit_source(i) << ")\n"
            << "Topic information:\n";
  for (const bag::TopicInfo& t : i.topics)
    std::cout << "  Topic: " << t.name << " | Type: " << t.type << " | Count: " << t.message_count
              << " | Serialization Format: " << t.serialization_format << "\n";
  if (!i.problems.empty()) {
    std::cout << "Damage (--recover: the intact messages above were read):\n";
    for (const std::string& p : i.problems) std::cout << "  " << p << "\n";
  }
  const fs::path audit = fs::path(dir) / "audit.yaml";
  std::error_code ec;
  if (!dir.empty() && fs::exists(audit, ec)) {
    std::ifstream f(audit);
    std::cout << "Sequence audit (" << audit.string() << "):\n" << f.rdbuf();
  }
}

}  // namespace

void add_bag_commands(CLI::App& app) {
  auto* record = app.add_subcommand(
      "record", "Record rig topics into a rosbag2-compatible bag (SQLite3 or MCAP), with a sequence audit");
  auto ro = std::make_shared<RecordOptions>();
  ro->dds.identity = "recorder";  // reads every rig topic, writes none (the access table)
  ro->dds.add_to(*record);
  record->add_option("-o,--output", ro->output, "Bag folder to create (never overwritten)")->required();
  record->add_option("topics", ro->topics, "Topics: ROS 2 (/rehab/arm/joint_states) or DDS (rt/...) names")
      ->required();
  record->add_option("--duration", ro->duration_s, "Stop after this many seconds (0: no limit)")
      ->check(CLI::Range(0.0, 1e7));
  record
      ->add_option("--idle", ro->idle_s,
                   "Stop this many seconds after the last message of --idle-topic, once one came (0: never)")
      ->check(CLI::Range(0.0, 1e7));
  record->add_option(
      "--idle-topic", ro->idle_topic,
      "The topic --idle watches (default: /rehab/arm/joint_states when recorded, else every topic)");
  record->add_option("--count", ro->count, "Stop after this many messages in all (0: no limit)");
  record->add_flag("--allow-loss", ro->allow_loss,
                   "Exit 0 even when the audit finds lost samples (default: exit 4)");
  record
      ->add_option("--storage", ro->storage,
                   "Storage: sqlite3 (a .db3) or mcap (an .mcap, definitions embedded)")
      ->capture_default_str()
      ->check(CLI::IsMember({"sqlite3", "mcap"}));
  record->add_option("--compression", ro->compression, "MCAP chunk compression: none, zstd or lz4")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "zstd", "lz4"}));
  record->callback([ro] {
    int status = 0;
    with_dds_errors("rehab record", [&] { status = run_record(*ro); });
    if (status != 0) throw CLI::RuntimeError(status);
  });

  auto* play = app.add_subcommand(
      "play", "Republish a bag's rig topics (and IMU topics, sensor_msgs/msg/Imu) with the recorded timing");
  auto po = std::make_shared<PlayOptions>();
  po->dds.add_to(*play);
  play->add_option(
          "bag", po->bag,
          "Bag folder (rehab record or ros2 bag record, sqlite3 or mcap) or a bare .db3 / .mcap file")
      ->required();
  play->add_flag(
      "--recover", po->recover,
      "Play the intact messages of a damaged MCAP file (truncated, bad chunk), warning what is lost");
  play->add_option("--angle-unit", po->unmarked_angle_unit,
                   "The unit of the joint angles of a bag without a unit marker: rad (any ros2 bag record, "
                   "REP 103) or deg (rehab-rig 0.1's recorder); required for such a bag, which is refused "
                   "rather than guessed; a marked bag that says otherwise is refused")
      ->check(CLI::IsMember({"rad", "deg"}));
  play->add_option("--rate", po->rate, "Times the recorded speed")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1e3));
  play->add_option("--topics", po->topics, "Only these topics (default: all of the bag)");
  play->add_flag("--loop", po->loop, "Start over at the end until Ctrl-C");
  play->add_option("--min-subscribers", po->min_subscribers, "Wait for this many subscribers on every topic")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  play->add_option("--wait-timeout", po->wait_timeout_s,
                   "... at most this long (0: forever), then play anyway")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  play->callback([po] { with_dds_errors("rehab play", [&] { run_play(*po); }); });

  auto* bagcmd = app.add_subcommand("bag", "Bags: info, reindex");
  bagcmd->require_subcommand(1);
  auto* info = bagcmd->add_subcommand("info", "What a bag holds: topics, counts, duration, the record audit");
  auto dir = std::make_shared<std::string>();
  auto read = std::make_shared<bag::ReadOptions>();
  info->add_option("bag", *dir, "Bag folder, or a bare .db3 / .mcap file")->required();
  info->add_flag("--recover", read->recover,
                 "Read the intact messages of a damaged MCAP file and list the damage");
  add_unmarked_angle_unit_option(*info, read->unmarked_angle_unit);
  info->callback([dir, read] { run_info(*dir, *read); });
  auto* reindex = bagcmd->add_subcommand(
      "reindex",
      "Rebuild a bag's metadata.yaml from its .db3 or .mcap file (as ros2 bag reindex; a killed recorder)");
  auto rdir = std::make_shared<std::string>();
  reindex->add_option("bag", *rdir, "Bag folder")->required();
  reindex->callback([rdir] {
    const bag::BagInfo i = bag::reindex(*rdir);
    // An MCAP file's faults (a killed recorder's file is truncated): what was lost, and how to read it.
    for (const std::string& p : i.problems)
      std::cerr << "rehab bag reindex: warning: " << i.db_file << ": " << p << "\n";
    if (!i.problems.empty())
      std::cerr << "rehab bag reindex: " << i.db_file << " is damaged: read it with --recover\n";
    std::cout << "Reindexed " << *rdir << ": " << i.message_count << " messages, " << i.topics.size()
              << " topics; " << (fs::path(*rdir) / "metadata.yaml").string() << " written\n";
  });
}

}  // namespace rehab::cli
