// rehab::bag: round trip of typed messages, the on-disk layout rosbag2 Humble reads (checked with the
// sqlite3 library and yaml-cpp directly), bad bags, the sequence audit, and the Trial of a session bag.
#include "rehab/bag/bag.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "../../../core/test/temp_dir.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "error_of.hpp"
#include "rehab/bag/audit.hpp"
#include "rehab/bag/rig_bag.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/io/load.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::bag {
namespace {

namespace fs = std::filesystem;
using JS = sensor_msgs::msg::JointState;
using JSP = sensor_msgs::msg::JointStatePubSubType;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(test::process_temp_dir()) / name;
  fs::remove_all(d);
  return d;
}

JS joint_state(std::uint64_t seq, double t, std::vector<std::string> names, std::vector<double> pos) {
  JS m;
  m.header().stamp(*components::to_stamp(t));
  m.header().frame_id(components::seq_frame_id(seq));
  m.name(std::move(names));
  m.position(std::move(pos));
  return m;
}

TopicInfo js_topic(const std::string& name) {
  return {name, "sensor_msgs/msg/JointState", "cdr", "- depth: 1", 0, 0, ""};
}

// A bag with `n` arm samples; returns its folder.
fs::path small_bag(const std::string& name, int n) {
  const fs::path dir = temp_dir(name);
  BagWriter w(dir.string());
  const auto id = w.add_topic(js_topic("/rehab/arm/joint_states"));
  for (int i = 0; i < n; ++i)
    w.write(id, 1000 + i,
            to_cdr<JSP>(joint_state(static_cast<std::uint64_t>(i), i * 0.01,
                                    {"right_shoulder_flexion", "right_elbow_flexion"}, {1.0 * i, -2.0 * i})));
  w.close();
  return dir;
}

void sql(const fs::path& db, const std::string& statement) {
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(h, statement.c_str(), nullptr, nullptr, &err);
  const std::string why = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(h);
  ASSERT_EQ(rc, SQLITE_OK) << why;
}

TEST(Bag, TypedMessagesRoundTrip) {
  const fs::path dir = temp_dir("round_trip");
  JS arm = joint_state(7, 1.25, {"right_shoulder_flexion", "right_elbow_flexion"}, {12.5, std::nan("")});
  diagnostic_msgs::msg::DiagnosticArray diag;
  diag.header().frame_id("x");
  diag.status().resize(1);
  diag.status()[0].name("rehab/mapper");
  diag.status()[0].level(1);
  diag.status()[0].values().resize(1);
  diag.status()[0].values()[0].key("state");
  diag.status()[0].values()[0].value("active");
  {
    BagWriter w(dir.string());
    const auto a = w.add_topic(js_topic("/rehab/arm/joint_states"));
    const auto d = w.add_topic({"/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "cdr", "", 0, 0, ""});
    w.write(a, 2'000'000'000, to_cdr<JSP>(arm));
    w.write(d, 1'500'000'000, to_cdr<diagnostic_msgs::msg::DiagnosticArrayPubSubType>(diag));
    w.write(a, 3'000'000'000, to_cdr<JSP>(arm));
    EXPECT_EQ(w.message_count(), 3u);
  }  // the destructor closes
  const BagReader r(dir.string());
  EXPECT_EQ(r.info().message_count, 3u);
  EXPECT_EQ(r.info().starting_time_ns, 1'500'000'000);
  EXPECT_EQ(r.info().duration_ns, 1'500'000'000);
  ASSERT_EQ(r.info().topics.size(), 2u);
  ASSERT_NE(r.topic("/rehab/arm/joint_states"), nullptr);
  EXPECT_EQ(r.topic("/rehab/arm/joint_states")->message_count, 2u);
  const auto msgs = r.messages();
  ASSERT_EQ(msgs.size(), 3u);
  EXPECT_EQ(msgs[0].timestamp_ns, 1'500'000'000);  // by timestamp, not insertion
  const auto back =
      from_cdr<diagnostic_msgs::msg::DiagnosticArrayPubSubType, diagnostic_msgs::msg::DiagnosticArray>(
          msgs[0].data, "test");
  EXPECT_EQ(back.status()[0].values()[0].value(), "active");
  const JS a = from_cdr<JSP, JS>(msgs[1].data, "test");
  EXPECT_EQ(a.header().frame_id(), "seq=7");
  EXPECT_EQ(a.name(), arm.name());
  EXPECT_EQ(a.position()[0], 12.5);
  EXPECT_TRUE(std::isnan(a.position()[1]));
  EXPECT_EQ(msgs[1].data, msgs[2].data);
  EXPECT_EQ(msgs[1].data[0], 0);  // CDR encapsulation header
  EXPECT_LE(msgs[1].data[1], 1);
}

TEST(Bag, LayoutIsRosbag2HumbleSqlite3) {
  const fs::path dir = small_bag("layout", 5);
  const fs::path db = dir / "layout_0.db3";
  ASSERT_TRUE(fs::exists(db));
  EXPECT_FALSE(fs::exists(dir / "layout_0.db3-wal"));
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  auto columns = [&](const std::string& table) {
    std::vector<std::string> names;
    sqlite3_stmt* st = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(h, ("PRAGMA table_info(" + table + ");").c_str(), -1, &st, nullptr),
              SQLITE_OK);
    while (sqlite3_step(st) == SQLITE_ROW)
      names.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(st, 1)));
    sqlite3_finalize(st);
    return names;
  };
  EXPECT_EQ(columns("schema"), (std::vector<std::string>{"schema_version", "ros_distro"}));
  EXPECT_EQ(columns("topics"),
            (std::vector<std::string>{"id", "name", "type", "serialization_format", "offered_qos_profiles"}));
  EXPECT_EQ(columns("messages"), (std::vector<std::string>{"id", "topic_id", "timestamp", "data"}));
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT schema_version, ros_distro FROM schema;", -1, &st, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 3);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 1)), "humble");
  sqlite3_finalize(st);
  ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT name, type, serialization_format FROM topics;", -1, &st, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), "/rehab/arm/joint_states");
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 1)), "sensor_msgs/msg/JointState");
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 2)), "cdr");
  sqlite3_finalize(st);
  sqlite3_close(h);

  const YAML::Node meta = YAML::LoadFile((dir / "metadata.yaml").string())["rosbag2_bagfile_information"];
  EXPECT_EQ(meta["version"].as<int>(), 5);
  EXPECT_EQ(meta["storage_identifier"].as<std::string>(), "sqlite3");
  EXPECT_EQ(meta["relative_file_paths"][0].as<std::string>(), "layout_0.db3");
  EXPECT_EQ(meta["message_count"].as<int>(), 5);
  EXPECT_EQ(meta["starting_time"]["nanoseconds_since_epoch"].as<long long>(), 1000);
  EXPECT_EQ(meta["duration"]["nanoseconds"].as<long long>(), 4);
  EXPECT_EQ(meta["topics_with_message_count"][0]["message_count"].as<int>(), 5);
  EXPECT_EQ(meta["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"].as<std::string>(),
            "- depth: 1");
  EXPECT_EQ(meta["files"][0]["path"].as<std::string>(), "layout_0.db3");
  EXPECT_EQ(meta["compression_format"].as<std::string>(), "");
}

TEST(Bag, NeverOverwrites) {
  const fs::path dir = small_bag("exists", 1);
  const std::string e = error_of([&] { BagWriter w(dir.string()); });
  EXPECT_NE(e.find("already exists"), std::string::npos) << e;
  EXPECT_EQ(BagReader(dir.string()).info().message_count, 1u);
}

TEST(Bag, BadBagsAreClearErrors) {
  {
    const fs::path dir = small_bag("no_meta", 2);
    fs::remove(dir / "metadata.yaml");
    const std::string e = error_of([&] { BagReader r(dir.string()); });
    EXPECT_NE(e.find("metadata.yaml: missing"), std::string::npos) << e;
  }
  {
    const fs::path dir = small_bag("schema", 2);
    sql(dir / "schema_0.db3", "UPDATE schema SET schema_version = 2;");
    const std::string e = error_of([&] { BagReader r(dir.string()); });
    EXPECT_NE(e.find("schema_0.db3: schema version 2 is not supported"), std::string::npos) << e;
  }
  {
    const fs::path dir = small_bag("count", 3);
    sql(dir / "count_0.db3", "DELETE FROM messages WHERE id = 2;");
    const std::string e = error_of([&] { BagReader r(dir.string()); });
    EXPECT_NE(e.find("holds 2 messages but"), std::string::npos) << e;
  }
  {
    const fs::path dir = small_bag("truncated", 3);
    sql(dir / "truncated_0.db3", "UPDATE messages SET data = substr(data, 1, 20) WHERE id = 2;");
    const BagReader r(dir.string());
    const std::string e = error_of([&] { session_trial(r); });
    EXPECT_NE(
        e.find("truncated_0.db3: /rehab/arm/joint_states message 1: the CDR payload (20 bytes) is truncated"),
        std::string::npos)
        << e;
  }
  {
    const fs::path dir = small_bag("garbage", 1);
    sql(dir / "garbage_0.db3", "UPDATE messages SET data = x'ff';");
    const std::string e = error_of([&] { BagReader(dir.string()).messages(); });
    EXPECT_NE(e.find("garbage_0.db3: message 1: 1 bytes, shorter than the CDR encapsulation header"),
              std::string::npos)
        << e;
  }
  {
    const fs::path dir = small_bag("no_db", 1);
    fs::remove(dir / "no_db_0.db3");
    const std::string e = error_of([&] { BagReader r(dir.string()); });
    EXPECT_NE(e.find("no_db_0.db3: missing"), std::string::npos) << e;
  }
  {
    const fs::path dir = small_bag("bad_yaml", 1);
    std::ofstream(dir / "metadata.yaml")
        << "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: rosbag_v2\n";
    const std::string e = error_of([&] { BagReader r(dir.string()); });
    EXPECT_NE(e.find("storage_identifier 'rosbag_v2' is not sqlite3 or mcap"), std::string::npos) << e;
  }
  EXPECT_EQ(find_cdr_type("geometry_msgs/msg/Twist"), nullptr);
  EXPECT_NE(find_cdr_type("sensor_msgs/msg/JointState"), nullptr);
}

// A failed switch back to a rollback journal (another connection reads the file) must not cost the bag its
// metadata.yaml: a warning, the bag stays in WAL mode, and it reads back whole.
TEST(Bag, CloseWritesMetadataWhenTheJournalSwitchFails) {
  const fs::path dir = temp_dir("journal_busy");
  BagWriter w(dir.string());
  const auto id = w.add_topic(js_topic("/rehab/arm/joint_states"));
  for (int i = 0; i < 3; ++i)
    w.write(id, 10 + i,
            to_cdr<JSP>(joint_state(static_cast<std::uint64_t>(i), i * 0.01, {"a", "b"}, {1, 2})));
  w.flush();
  sqlite3* reader = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "journal_busy_0.db3").c_str(), &reader), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(reader, "BEGIN; SELECT COUNT(*) FROM messages;", nullptr, nullptr, nullptr),
            SQLITE_OK);
  testing::internal::CaptureStderr();
  EXPECT_NO_THROW(w.close());
  const std::string warned = testing::internal::GetCapturedStderr();
  sqlite3_exec(reader, "COMMIT;", nullptr, nullptr, nullptr);
  sqlite3_close(reader);
  EXPECT_NE(warned.find("warning"), std::string::npos) << warned;
  ASSERT_TRUE(fs::exists(dir / "metadata.yaml"));
  EXPECT_EQ(BagReader(dir.string()).info().message_count, 3u);
}

TEST(Bag, EmptyMessageIsAZeroLengthBlob) {
  const fs::path dir = temp_dir("empty_message");
  {
    BagWriter w(dir.string());
    const auto id = w.add_topic(js_topic("/rehab/arm/joint_states"));
    w.write(id, 1, {});
  }
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "empty_message_0.db3").c_str(), &h), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT typeof(data), length(data) FROM messages;", -1, &st, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), "blob");
  EXPECT_EQ(sqlite3_column_int(st, 1), 0);
  sqlite3_finalize(st);
  sqlite3_close(h);
}

// As ros2 bag reindex: metadata.yaml rebuilt from the database gives the bag back.
TEST(Bag, ReindexRebuildsMetadata) {
  const fs::path dir = small_bag("reindex", 7);
  const BagInfo before = BagReader(dir.string()).info();
  fs::remove(dir / "metadata.yaml");
  const BagInfo info = reindex(dir.string());
  EXPECT_EQ(info.message_count, 7u);
  const BagReader r(dir.string());
  EXPECT_EQ(r.info().message_count, before.message_count);
  EXPECT_EQ(r.info().starting_time_ns, before.starting_time_ns);
  EXPECT_EQ(r.info().duration_ns, before.duration_ns);
  ASSERT_EQ(r.info().topics.size(), 1u);
  EXPECT_EQ(r.info().topics[0].message_count, 7u);
  EXPECT_EQ(r.info().topics[0].offered_qos_profiles, "- depth: 1");
  EXPECT_EQ(r.messages().size(), 7u);
  const fs::path none = temp_dir("reindex_none");
  fs::create_directories(none);
  const std::string e = error_of([&] { reindex(none.string()); });
  EXPECT_NE(e.find("holds 0 .db3 files"), std::string::npos) << e;
}

// A recorder killed after committing 10 messages (3 more uncommitted): reindex gives back the 10.
TEST(Bag, ReindexRecoversAKilledRecorder) {
  const fs::path dir = temp_dir("killed");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    BagWriter w(dir.string());
    const auto id = w.add_topic(js_topic("/rehab/arm/joint_states"));
    for (int i = 0; i < 13; ++i) {
      w.write(id, 100 + i,
              to_cdr<JSP>(joint_state(static_cast<std::uint64_t>(i), i * 0.01, {"a", "b"}, {1, 2})));
      if (i == 9) w.flush();
    }
    _exit(0);  // no close(), no destructor: as a kill
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_FALSE(fs::exists(dir / "metadata.yaml"));
  const std::string unindexed = error_of([&] { BagReader r(dir.string()); });
  EXPECT_NE(unindexed.find("metadata.yaml: missing, but the folder holds killed_0.db3"), std::string::npos)
      << unindexed;
  EXPECT_NE(unindexed.find("Run `rehab bag reindex " + dir.string() + "`"), std::string::npos) << unindexed;
  const BagInfo info = reindex(dir.string());
  EXPECT_EQ(info.message_count, 10u);
  const BagReader r(dir.string());
  EXPECT_EQ(r.info().message_count, 10u);
  EXPECT_EQ(r.info().starting_time_ns, 100);
  EXPECT_EQ(r.info().duration_ns, 9);
  EXPECT_FALSE(fs::exists(dir / "killed_0.db3-wal"));
}

// metadata.yaml is input: every field checked, InputError (exit 2) not a YAML exception.
TEST(Bag, MetadataIsCheckedAgainstTheDatabase) {
  auto edit = [](const fs::path& dir, const std::function<void(YAML::Node&)>& f) {
    YAML::Node root = YAML::LoadFile((dir / "metadata.yaml").string());
    YAML::Node bag = root["rosbag2_bagfile_information"];
    f(bag);
    std::ofstream(dir / "metadata.yaml") << root;
  };
  auto refused = [](const fs::path& dir) {
    try {
      BagReader r(dir.string());
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  {
    const fs::path dir = small_bag("files_map", 2);
    edit(dir, [](YAML::Node& b) { b["relative_file_paths"][0] = YAML::Load("{a: 1}"); });
    EXPECT_NE(refused(dir).find("relative_file_paths[0] is not a file name"), std::string::npos)
        << refused(dir);
  }
  for (const char* bad : {"../x/files_0.db3", "sub/files_0.db3", ".."}) {
    const fs::path dir = small_bag("files_path", 2);
    edit(dir, [&](YAML::Node& b) { b["relative_file_paths"][0] = bad; });
    EXPECT_NE(refused(dir).find("is not a file name in the bag folder"), std::string::npos) << bad;
  }
  {
    const fs::path dir = small_bag("dup_topic", 2);
    edit(dir,
         [](YAML::Node& b) { b["topics_with_message_count"].push_back(b["topics_with_message_count"][0]); });
    EXPECT_NE(refused(dir).find("topic /rehab/arm/joint_states is listed twice"), std::string::npos)
        << refused(dir);
  }
  {
    const fs::path dir = small_bag("start", 3);
    edit(dir, [](YAML::Node& b) { b["starting_time"]["nanoseconds_since_epoch"] = 5; });
    EXPECT_NE(refused(dir).find("starting_time 5 ns but the first message"), std::string::npos)
        << refused(dir);
  }
  {
    const fs::path dir = small_bag("duration", 3);
    edit(dir, [](YAML::Node& b) { b["duration"]["nanoseconds"] = 99; });
    EXPECT_NE(refused(dir).find("duration 99 ns but the messages"), std::string::npos) << refused(dir);
  }
  {
    const fs::path dir = small_bag("count_map", 3);
    edit(dir, [](YAML::Node& b) { b["message_count"] = YAML::Load("[1, 2]"); });
    EXPECT_NE(refused(dir).find("field 'message_count' is not a single value"), std::string::npos)
        << refused(dir);
  }
  {
    const fs::path dir = small_bag("topic_scalar", 3);
    edit(dir, [](YAML::Node& b) { b["topics_with_message_count"][0] = "oops"; });
    EXPECT_NE(refused(dir).find("'topic_metadata' is not in a map"), std::string::npos) << refused(dir);
    std::ofstream(dir / "metadata.yaml") << "just text\n";
    EXPECT_NE(refused(dir).find("not a map with 'rosbag2_bagfile_information'"), std::string::npos)
        << refused(dir);
  }
  // A recorder killed after a metadata.yaml of an earlier flush: fewer messages than the database holds.
  {
    const fs::path dir = small_bag("count_behind", 3);
    edit(dir, [](YAML::Node& b) {
      b["message_count"] = 2;
      b["topics_with_message_count"][0]["message_count"] = 2;
    });
    EXPECT_NE(refused(dir).find("holds 3 messages but"), std::string::npos) << refused(dir);
    EXPECT_NE(refused(dir).find("Run `rehab bag reindex " + dir.string() + "`"), std::string::npos)
        << refused(dir);
    edit(dir, [](YAML::Node& b) { b["topics_with_message_count"][0]["message_count"] = 3; });
    EXPECT_NE(refused(dir).find("holds 3 messages but " + (dir / "metadata.yaml").string() + " says 2"),
              std::string::npos)
        << refused(dir);
    EXPECT_NE(refused(dir).find("Run `rehab bag reindex " + dir.string() + "`"), std::string::npos)
        << refused(dir);
  }
  {
    const fs::path dir = small_bag("compressed", 3);
    edit(dir, [](YAML::Node& b) { b["compression_format"] = YAML::Load("{zstd: 1}"); });
    EXPECT_NE(refused(dir).find("compressed by rosbag2 (file or message mode) are not supported"),
              std::string::npos)
        << refused(dir);
  }
}

// rosbag2 Humble before 0.15.4 wrote no schema table (schema 2); Foxy had no offered_qos_profiles (1).
TEST(Bag, ReadsBagsWithoutASchemaTable) {
  const fs::path dir = small_bag("schema2", 4);
  sql(dir / "schema2_0.db3", "DROP TABLE schema;");
  {
    const BagReader r(dir.string());
    EXPECT_EQ(r.info().schema_version, 2);
    EXPECT_EQ(r.info().topics.at(0).offered_qos_profiles, "- depth: 1");
    EXPECT_EQ(r.messages().size(), 4u);
  }
  sql(dir / "schema2_0.db3", "ALTER TABLE topics DROP COLUMN offered_qos_profiles;");
  const BagReader r(dir.string());
  EXPECT_EQ(r.info().schema_version, 1);
  // No QoS column: metadata.yaml's QoS is the one there is.
  EXPECT_EQ(r.info().topics.at(0).offered_qos_profiles, "- depth: 1");
  EXPECT_EQ(r.messages().size(), 4u);
}

// One list of the rig's types: every rig topic's type can be recorded, played and echoed.
TEST(Bag, EveryRigTopicTypeIsInTheTypeList) {
  for (const components::RigTopic& t : components::rig_topics())
    EXPECT_NE(find_cdr_type(t.ros_type), nullptr) << t.spec->name << " " << t.ros_type;
}

TEST(Bag, TimestampsWhoseSpanOverflowsAreRefused) {
  const fs::path dir = temp_dir("span_overflow");
  BagWriter w(dir.string());
  const auto id = w.add_topic(js_topic("/rehab/arm/joint_states"));
  w.write(id, -9'000'000'000'000'000'000, {0, 1, 0, 0});
  const std::string e = error_of([&] { w.write(id, 9'000'000'000'000'000'000, {0, 1, 0, 0}); });
  EXPECT_NE(e.find("span_overflow_0.db3: topic /rehab/arm/joint_states: timestamp 9000000000000000000 ns is "
                   "too far"),
            std::string::npos)
      << e;
  w.close();
  EXPECT_EQ(BagReader(dir.string()).info().message_count, 1u);
}

// A crafted sequence length cannot make decoding allocate beyond the blob: it is refused as truncated.
TEST(Bag, CraftedSequenceLengthIsTruncatedNotAnAllocation) {
  std::vector<std::uint8_t> cdr = to_cdr<JSP>(joint_state(1, 0.0, {}, {}));
  // header (4) + stamp (8) + frame_id "seq=1" (4 + 6, padded to 4: 12) -> the name sequence length at 24.
  ASSERT_GE(cdr.size(), 28u);
  const std::uint32_t huge = 0xFFFFFFF0u;
  std::memcpy(cdr.data() + 24, &huge, 4);
  const std::string e = error_of([&] { from_cdr<JSP, JS>(cdr, "crafted"); });
  EXPECT_NE(e.find("crafted: the CDR payload"), std::string::npos) << e;
}

TEST(Bag, TopicNames) {
  EXPECT_EQ(ros_topic_name("rt/rehab/arm/joint_states"), "/rehab/arm/joint_states");
  EXPECT_EQ(dds_topic_name("/rehab/arm/joint_states"), "rt/rehab/arm/joint_states");
  ASSERT_NE(find_rig_topic("/rehab/leg/setpoints"), nullptr);
  EXPECT_EQ(find_rig_topic("rt/rehab/leg/setpoints"), find_rig_topic("/rehab/leg/setpoints"));
  EXPECT_EQ(find_rig_topic("/rehab/nothing"), nullptr);
}

// The recorder reads the streams and the setpoints transient local (it loses nothing of a session it was
// started before, docs/RELIABILITY.md), the diagnostics with a deeper history, every other topic with the
// topic's own reader profile.
TEST(Bag, RecorderReadsTheStreamsTransientLocal) {
  namespace t = components::topics;
  for (const components::TopicSpec* s : {&t::kArmJointStates, &t::kLegJointStates, &t::kHealthyJointStates,
                                         &t::kLegSetpoints, &t::kActuatorJointStates, &t::kActuatorSafety}) {
    const components::TopicSpec r = recorder_spec(*s);
    EXPECT_EQ(r.reader_profile, kRecorderReaderProfile) << s->name;
    EXPECT_EQ(r.name, s->name);
    EXPECT_EQ(r.writer_profile, s->writer_profile);
  }
  for (const components::TopicSpec* s : {&t::kRestoredCycle, &t::kCalibrationModel, &t::kLifecycleCommand})
    EXPECT_EQ(recorder_spec(*s).reader_profile, s->reader_profile) << s->name;
  // rt/diagnostics: volatile as its writers, with a deeper history than a node's own reader.
  EXPECT_EQ(recorder_spec(t::kDiagnostics).reader_profile, kRecorderDiagnosticsReaderProfile);
  // Every rig topic is in one list or the other.
  std::size_t streams = 0;
  for (const components::RigTopic& rt : components::rig_topics())
    streams += recorder_spec(*rt.spec).reader_profile == kRecorderReaderProfile;
  EXPECT_EQ(streams, 6u);
}

TEST(SeqAudit, CountsGapsDuplicatesAndOrder) {
  SeqAudit a("/x");
  for (std::uint64_t s : {5, 6, 8, 8, 7, 11}) a.add(s);
  a.add(std::nullopt);
  EXPECT_EQ(a.received(), 7u);
  EXPECT_EQ(a.numbered(), 5u);
  EXPECT_EQ(*a.first(), 5u);
  EXPECT_EQ(*a.last(), 11u);
  EXPECT_EQ(a.missing(), 2u);  // 9, 10
  EXPECT_EQ(a.duplicates(), 1u);
  EXPECT_EQ(a.out_of_order(), 1u);
  EXPECT_TRUE(a.lost_any());
  SeqAudit ok("/y");
  for (std::uint64_t s = 3; s < 100; ++s) ok.add(s);
  EXPECT_FALSE(ok.lost_any());
  ok.set_middleware_lost(1);
  EXPECT_TRUE(ok.lost_any());
  EXPECT_NE(a.yaml().find("missing: 2"), std::string::npos);
}

// The state is O(gaps): a seq far below the first or far above the last costs one range, not one entry per
// seq; late samples fill their gaps.
TEST(SeqAudit, LateSamplesFillGapsWithBoundedState) {
  SeqAudit a("/x");
  for (std::uint64_t s : {10, 12, 9, 9, 11, 12}) a.add(s);
  EXPECT_EQ(a.missing(), 0u);
  EXPECT_EQ(a.out_of_order(), 2u);  // 9 (below the first), 11 (filled its gap)
  EXPECT_EQ(a.duplicates(), 2u);    // 9, 12
  EXPECT_EQ(*a.first(), 9u);
  EXPECT_EQ(*a.last(), 12u);
  SeqAudit huge("/y");
  huge.add(std::uint64_t{1});
  huge.add(std::uint64_t{1} << 62);
  huge.add(std::uint64_t{5});
  huge.add(std::uint64_t{0});
  EXPECT_EQ(huge.missing(), (std::uint64_t{1} << 62) - 3);  // 2..2^62-1 except 5
  EXPECT_EQ(huge.out_of_order(), 2u);
  EXPECT_EQ(huge.duplicates(), 0u);
}

// A bag of the streams the sensor bridge publishes for a real trial gives back that trial, bit for bit.
TEST(SessionTrial, EqualsTheReplayedTrial) {
  const Trial trial = io::load_trial(
      std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_001.bvh", io::LoadOptions{});
  const fs::path dir = temp_dir("session");
  {
    BagWriter w(dir.string());
    const auto arm = w.add_topic(js_topic("/rehab/arm/joint_states"));
    const auto leg = w.add_topic(js_topic("/rehab/leg/joint_states"));
    const auto sp = w.add_topic(js_topic("/rehab/leg/setpoints"));
    for (std::size_t i = 0; i < trial.size(); ++i) {
      const double t = trial.time_s[i];
      const auto seq = static_cast<std::uint64_t>(i);
      const std::int64_t ns = static_cast<std::int64_t>(i) * 10'000'000;
      w.write(
          arm, ns,
          to_cdr<JSP>(joint_state(seq, t, {"right_shoulder_flexion", "right_elbow_flexion"},
                                  {trial.angle(Channel::kShoulder)[i], trial.angle(Channel::kElbow)[i]})));
      w.write(leg, ns,
              to_cdr<JSP>(joint_state(seq, t, {"left_hip_flexion", "left_knee_flexion"},
                                      {trial.angle(Channel::kHip)[i], trial.angle(Channel::kKnee)[i]})));
      w.write(sp, ns + 1,
              to_cdr<JSP>(joint_state(seq, t, {"left_hip_flexion", "left_knee_flexion"},
                                      i < 100 ? std::vector<double>{} : std::vector<double>{1.0, 2.0 * t})));
    }
  }
  const SessionTrial s = session_trial(BagReader(dir.string()));
  ASSERT_EQ(s.trial.size(), trial.size());
  EXPECT_EQ(s.trial.side, Side::kRightArmLeftLeg);
  EXPECT_NEAR(s.trial.rate_hz, trial.rate_hz, 1e-9);
  for (std::size_t i = 0; i < trial.size(); ++i) {
    ASSERT_EQ(s.trial.time_s[i], trial.time_s[i]) << i;
    for (std::size_t c = 0; c < kChannelCount; ++c) {
      const double a = s.trial.angles_deg[c][i], b = trial.angles_deg[c][i];
      ASSERT_TRUE(std::memcmp(&a, &b, sizeof a) == 0) << "channel " << c << " sample " << i;
    }
  }
  ASSERT_TRUE(s.setpoints.has_value());
  ASSERT_EQ(s.setpoints->size(), trial.size());
  EXPECT_FALSE((*s.setpoints)[99].valid);
  EXPECT_TRUE((*s.setpoints)[100].valid);
  EXPECT_EQ((*s.setpoints)[100].knee_deg, 2.0 * trial.time_s[100]);
}

// Stamps off a uniform grid (a session fed over UDP: the sender's clock) name the sample and the reason.
TEST(SessionTrial, NonUniformStampsNameTheSample) {
  const fs::path dir = temp_dir("jitter");
  {
    BagWriter w(dir.string());
    const auto arm = w.add_topic(js_topic("/rehab/arm/joint_states"));
    const auto leg = w.add_topic(js_topic("/rehab/leg/joint_states"));
    for (std::uint64_t i = 0; i < 50; ++i) {
      const double t = 100.0 + i * 0.01 + (i == 17 ? 0.0004 : 0.0);
      w.write(arm, 0,
              to_cdr<JSP>(joint_state(i, t, {"left_shoulder_flexion", "left_elbow_flexion"}, {1, 2})));
      w.write(leg, 0, to_cdr<JSP>(joint_state(i, t, {"right_hip_flexion", "right_knee_flexion"}, {1, 2})));
    }
  }
  const std::string e = error_of([&] { session_trial(BagReader(dir.string())); });
  EXPECT_NE(e.find("jitter_0.db3: /rehab/arm/joint_states seq 17: stamp"), std::string::npos) << e;
  EXPECT_NE(e.find("off the uniform"), std::string::npos) << e;
  EXPECT_NE(e.find("the sender's clock"), std::string::npos) << e;
}

TEST(SessionTrial, LostSamplesAreAnError) {
  const fs::path dir = temp_dir("gappy");
  {
    BagWriter w(dir.string());
    const auto arm = w.add_topic(js_topic("/rehab/arm/joint_states"));
    const auto leg = w.add_topic(js_topic("/rehab/leg/joint_states"));
    for (std::uint64_t i = 0; i < 50; ++i) {
      if (i == 20) continue;
      w.write(arm, 0,
              to_cdr<JSP>(joint_state(i, i * 0.01, {"left_shoulder_flexion", "left_elbow_flexion"}, {1, 2})));
      w.write(leg, 0,
              to_cdr<JSP>(joint_state(i, i * 0.01, {"right_hip_flexion", "right_knee_flexion"}, {1, 2})));
    }
  }
  const std::string e = error_of([&] { session_trial(BagReader(dir.string())); });
  EXPECT_NE(e.find("gappy_0.db3: /rehab/arm/joint_states lacks 1 samples between seq 0 and 49"),
            std::string::npos)
      << e;
}

}  // namespace
}  // namespace rehab::bag
