// rehab::bag reading every era: rosbag2 sqlite3 bags of schema 1-4 with metadata.yaml versions 4-9 and MCAP
// files (uncompressed, zstd, lz4; with and without a summary), each written here byte by byte from the
// formats' specifications (not by our writers); truncated and corrupted files; the MCAP writer's round trip
// with its embedded definitions; the angle unit marker. No DDS.
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <sqlite3.h>
#include <yaml-cpp/yaml.h>
#include <zstd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "../../../core/test/temp_dir.hpp"
#include "error_of.hpp"
#include "rehab/bag/bag.hpp"
#include "rehab/bag/mcap.hpp"
#include "rehab/bag/message_definitions.hpp"
#include "rehab/core/error.hpp"

namespace rehab::bag {
namespace {

namespace fs = std::filesystem;

fs::path fresh(const std::string& name) {
  const fs::path d = fs::path(test::process_temp_dir()) / ("formats_" + name);
  fs::remove_all(d);
  return d;
}

// A CDR little-endian payload: encapsulation header then `tag`.
std::vector<std::uint8_t> payload(std::uint8_t tag) { return {0x00, 0x01, 0x00, 0x00, tag, tag, tag, tag}; }

void sql(sqlite3* db, const std::string& statement) {
  char* err = nullptr;
  ASSERT_EQ(sqlite3_exec(db, statement.c_str(), nullptr, nullptr, &err), SQLITE_OK)
      << statement << ": " << err;
}

// ---- rosbag2 sqlite3: schema 1 (no QoS column), 2 (QoS), 3 (schema table), 4 (type hash, definitions) ----

constexpr const char* kQosString =
    "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 2147483647\n"
    "    nsec: 4294967295\n  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n  liveliness: 1\n"
    "  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n"
    "  avoid_ros_namespace_conventions: false";

// Topics /a (2 messages) and /b (1), inserted out of time order.
void write_db3(const fs::path& file, int schema) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  std::string topics =
      "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
      "serialization_format TEXT NOT NULL";
  if (schema >= 2) topics += ", offered_qos_profiles TEXT NOT NULL";
  if (schema >= 4) topics += ", type_description_hash TEXT NOT NULL";
  sql(db, topics + ");");
  sql(db,
      "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
      "data BLOB NOT NULL);");
  if (schema >= 3) {
    sql(db, "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);");
    sql(db, "INSERT INTO schema VALUES(" + std::to_string(schema) + ", '" +
                (schema == 3 ? "humble" : "jazzy") + "');");
    sql(db,
        "CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, "
        "metadata TEXT NOT NULL);");
  }
  if (schema >= 4) {
    sql(db,
        "CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL, "
        "encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL, type_description_hash TEXT NOT "
        "NULL);");
    sql(db,
        "INSERT INTO message_definitions VALUES(1, 'std_msgs/msg/String', 'ros2msg', 'string data', "
        "'RIHS01_abc');");
  }
  const std::string qos = schema >= 2 ? ", '" + std::string(kQosString) + "'" : "";
  const std::string hash = schema >= 4 ? ", 'RIHS01_abc'" : "";
  sql(db, "INSERT INTO topics VALUES(1, '/a', 'std_msgs/msg/String', 'cdr'" + qos + hash + ");");
  sql(db, "INSERT INTO topics VALUES(2, '/b', 'std_msgs/msg/String', 'cdr'" + qos + hash + ");");
  sql(db, "INSERT INTO messages VALUES(1, 1, 300, X'0001000003030303');");
  sql(db, "INSERT INTO messages VALUES(2, 2, 100, X'0001000001010101');");
  sql(db, "INSERT INTO messages VALUES(3, 1, 200, X'0001000002020202');");
  ASSERT_EQ(sqlite3_close(db), SQLITE_OK);
}

// The QoS string in double quotes, its newlines escaped, as rosbag2's YAML emitter writes it.
std::string yaml_escaped_qos() {
  std::string s;
  for (char c : std::string(kQosString)) s += c == '\n' ? std::string("\\n") : std::string(1, c);
  return s;
}

// metadata.yaml of `version` as rosbag2 of that era writes it: 4 Foxy (QoS string), 5 files, 6 custom_data,
// 7 type_description_hash, 8 ros_distro, 9 Jazzy (QoS as a YAML list).
std::string metadata_yaml(int version, const std::string& db_name, const std::string& angle_unit) {
  std::ostringstream y;
  y << "rosbag2_bagfile_information:\n  version: " << version << "\n  storage_identifier: sqlite3\n"
    << "  duration:\n    nanoseconds: 200\n  starting_time:\n    nanoseconds_since_epoch: 100\n"
    << "  message_count: 3\n  topics_with_message_count:\n";
  for (const auto& [name, count] : {std::pair<std::string, int>{"/a", 2}, {"/b", 1}}) {
    y << "    - topic_metadata:\n        name: " << name << "\n        type: std_msgs/msg/String\n"
      << "        serialization_format: cdr\n";
    if (version >= 9) {
      y << "        offered_qos_profiles:\n          - history: keep_last\n            depth: 10\n"
        << "            reliability: reliable\n            durability: volatile\n"
        << "            deadline:\n              sec: 9223372036\n              nsec: 854775807\n";
    } else {
      y << "        offered_qos_profiles: \"" << yaml_escaped_qos() << "\"\n";
    }
    if (version >= 7) y << "        type_description_hash: RIHS01_abc\n";
    y << "      message_count: " << count << "\n";
  }
  y << "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - " << db_name
    << "\n";
  if (version >= 5)
    y << "  files:\n    - path: " << db_name
      << "\n      starting_time:\n        nanoseconds_since_epoch: 100\n"
      << "      duration:\n        nanoseconds: 200\n      message_count: 3\n";
  if (version >= 6) {
    if (angle_unit.empty())
      y << "  custom_data: ~\n";
    else
      y << "  custom_data:\n    rehab.angle_unit: " << angle_unit << "\n";
  }
  if (version >= 8) y << "  ros_distro: jazzy\n";
  return y.str();
}

TEST(BagEras, EverySqliteSchemaWithEveryMetadataVersion) {
  for (int schema = 1; schema <= 4; ++schema) {
    for (int version = 4; version <= 9; ++version) {
      SCOPED_TRACE("schema " + std::to_string(schema) + ", metadata version " + std::to_string(version));
      const fs::path dir = fresh("era_" + std::to_string(schema) + "_" + std::to_string(version));
      fs::create_directories(dir);
      write_db3(dir / "era_0.db3", schema);
      const std::string yaml = metadata_yaml(version, "era_0.db3", version >= 6 ? "rad" : "");
      std::ofstream(dir / "metadata.yaml") << yaml;

      const BagReader r(dir.string());
      const BagInfo& i = r.info();
      EXPECT_EQ(i.storage, Storage::kSqlite3);
      EXPECT_EQ(i.schema_version, schema);
      EXPECT_EQ(i.metadata_version, version);
      EXPECT_EQ(i.message_count, 3u);
      EXPECT_EQ(i.starting_time_ns, 100);
      EXPECT_EQ(i.duration_ns, 200);
      ASSERT_EQ(i.topics.size(), 2u);
      EXPECT_EQ(i.topics[0].name, "/a");
      EXPECT_EQ(i.topics[0].message_count, 2u);
      // The QoS from the database, or (schema 1) from metadata.yaml: a string or, version 9, a list.
      if (schema >= 2) {
        EXPECT_EQ(i.topics[0].offered_qos_profiles, kQosString);
      } else if (version >= 9) {
        EXPECT_NE(i.topics[0].offered_qos_profiles.find("reliability: reliable"), std::string::npos);
      } else {
        EXPECT_EQ(i.topics[0].offered_qos_profiles, kQosString);
      }
      EXPECT_EQ(i.topics[0].message_definition, schema >= 4 ? "string data" : "");
      EXPECT_EQ(i.angle_unit, version >= 6 ? "rad" : "deg");
      EXPECT_EQ(i.angle_unit_recorded, version >= 6);
      const std::vector<Message> m = r.messages();
      ASSERT_EQ(m.size(), 3u);
      EXPECT_EQ(m[0].timestamp_ns, 100);
      EXPECT_EQ(m[0].topic_id, 2);
      EXPECT_EQ(m[1].data, payload(2));
      EXPECT_EQ(m[2].data, payload(3));
      // The same database as a bare file: no metadata.yaml needed, the marker unknown.
      const BagReader bare((dir / "era_0.db3").string());
      EXPECT_EQ(bare.info().metadata_version, 0);
      EXPECT_EQ(bare.info().message_count, 3u);
      EXPECT_FALSE(bare.info().angle_unit_recorded);
      EXPECT_EQ(bare.messages().size(), 3u);
    }
  }
}

// A third-party `ros2 bag record` of a 0.2 rig carries no marker: the unit given for unmarked bags is taken
// (and said), a marked bag that disagrees is refused naming both units, and a unit that is neither is
// refused.
TEST(BagAngleUnit, TheUnitGivenForUnmarkedBagsNeverOverridesAMarker) {
  const fs::path dir = fresh("unit_given");
  fs::create_directories(dir);
  write_db3(dir / "unit_given_0.db3", 3);
  std::ofstream(dir / "metadata.yaml") << metadata_yaml(5, "unit_given_0.db3", "");
  const BagReader unmarked(dir.string(), {false, "rad"});
  EXPECT_EQ(unmarked.info().angle_unit, "rad");
  EXPECT_FALSE(unmarked.info().angle_unit_recorded);
  EXPECT_EQ(angle_unit_source(unmarked.info()),
            "not recorded in the bag: given for unmarked bags (--angle-unit)");
  EXPECT_EQ(angle_unit_source(BagReader(dir.string()).info()), "not recorded in the bag: assumed");
  EXPECT_EQ(BagReader(dir.string()).info().angle_unit, "deg");

  std::ofstream(dir / "metadata.yaml") << metadata_yaml(9, "unit_given_0.db3", "deg");
  const std::string refused = error_of([&] { BagReader r(dir.string(), {false, "rad"}); });
  EXPECT_NE(
      refused.find("unit_given_0.db3: the bag's unit marker says its angles are in deg, but rad was given"),
      std::string::npos)
      << refused;
  EXPECT_EQ(BagReader(dir.string(), {false, "deg"}).info().angle_unit, "deg");
  EXPECT_TRUE(BagReader(dir.string(), {false, "deg"}).info().angle_unit_recorded);
  EXPECT_NE(error_of([&] {
              BagReader r(dir.string(), {false, "grad"});
            }).find("angle unit 'grad' is not rad or deg"),
            std::string::npos);
}

// `rehab play` refuses to guess the unit of a bag that does not say it (a ros2 bag record holds radians, a
// rehab-rig 0.1 bag degrees): the marker, or the unit given for unmarked bags, or an error naming both.
TEST(BagAngleUnit, PlayRefusesToGuessTheUnitOfAnUnmarkedBag) {
  const fs::path dir = fresh("unit_play");
  fs::create_directories(dir);
  write_db3(dir / "unit_play_0.db3", 3);
  std::ofstream(dir / "metadata.yaml") << metadata_yaml(5, "unit_play_0.db3", "");
  const std::string refused = error_of([&] { angle_unit_to_play(BagReader(dir.string()).info()); });
  EXPECT_NE(
      refused.find((dir / "unit_play_0.db3").string() +
                   ": the bag does not say the unit of its joint angles (no rehab.angle_unit marker); give "
                   "--angle-unit rad for a ros2 bag record"),
      std::string::npos)
      << refused;
  EXPECT_NE(refused.find("--angle-unit deg for a bag of rehab-rig 0.1's recorder"), std::string::npos);
  EXPECT_EQ(angle_unit_to_play(BagReader(dir.string(), {false, "rad"}).info()), "rad");
  EXPECT_EQ(angle_unit_to_play(BagReader(dir.string(), {false, "deg"}).info()), "deg");
  for (const std::string marker : {"rad", "deg"}) {
    std::ofstream(dir / "metadata.yaml") << metadata_yaml(9, "unit_play_0.db3", marker);
    EXPECT_EQ(angle_unit_to_play(BagReader(dir.string()).info()), marker);
    EXPECT_EQ(angle_unit_to_play(BagReader(dir.string(), {false, marker}).info()), marker);
  }
}

TEST(BagEras, NewerThanJazzyAndForeignStorageAreRefusedByName) {
  const fs::path dir = fresh("v10");
  fs::create_directories(dir);
  write_db3(dir / "v10_0.db3", 4);
  std::string yaml = metadata_yaml(9, "v10_0.db3", "");
  yaml.replace(yaml.find("version: 9"), 10, "version: 10");
  std::ofstream(dir / "metadata.yaml") << yaml;
  EXPECT_NE(error_of([&] { BagReader r(dir.string()); }).find("version 10 is not supported"),
            std::string::npos);
  yaml.replace(yaml.find("version: 10"), 11, "version: 9");
  yaml.replace(yaml.find("storage_identifier: sqlite3"), 27, "storage_identifier: rosbag_v2");
  std::ofstream(dir / "metadata.yaml") << yaml;
  EXPECT_NE(error_of([&] { BagReader r(dir.string()); }).find("'rosbag_v2' is not sqlite3 or mcap"),
            std::string::npos);
  yaml.replace(yaml.find("storage_identifier: rosbag_v2"), 29, "storage_identifier: sqlite3");
  yaml.replace(yaml.find("custom_data: ~"), 14, "custom_data:\n    rehab.angle_unit: grad");
  std::ofstream(dir / "metadata.yaml") << yaml;
  EXPECT_NE(error_of([&] { BagReader r(dir.string()); }).find("angle unit 'grad' is not rad or deg"),
            std::string::npos);
}

TEST(BagEras, TruncatedDatabaseNamesSqlitesError) {
  const fs::path dir = fresh("truncated_db3");
  {
    BagWriter w(dir.string());
    const auto id = w.add_topic({"/a", "std_msgs/msg/String", "cdr", "", 0, 0, ""});
    std::vector<std::uint8_t> big(4000, 7);
    big[0] = 0;
    big[1] = 1;
    for (int k = 0; k < 400; ++k) w.write(id, 1000 + k, big);
    w.close();
  }
  const fs::path db = dir / (dir.filename().string() + "_0.db3");
  fs::resize_file(db, fs::file_size(db) / 2);
  const std::string e = error_of([&] {
    const BagReader r(dir.string());
    (void)r.messages();
  });
  EXPECT_NE(e.find(db.string()), std::string::npos) << e;
  EXPECT_NE(e.find("malformed"), std::string::npos) << e;  // SQLite's own words
}

// ---- MCAP, from the specification (https://mcap.dev/spec) ---------------------------------------------

using Bytes = std::vector<std::uint8_t>;

void le(Bytes& b, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void text(Bytes& b, const std::string& s) {
  le(b, s.size(), 4);
  b.insert(b.end(), s.begin(), s.end());
}
void rec(Bytes& out, std::uint8_t op, const Bytes& content) {
  out.push_back(op);
  le(out, content.size(), 8);
  out.insert(out.end(), content.begin(), content.end());
}
std::uint32_t reference_crc(const Bytes& b, std::size_t from, std::size_t to) {
  std::uint32_t c = 0xFFFFFFFF;
  for (std::size_t i = from; i < to; ++i) {
    c ^= b[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

Bytes schema_record(std::uint16_t id, const std::string& name, const std::string& def) {
  Bytes s;
  le(s, id, 2);
  text(s, name);
  text(s, "ros2msg");
  text(s, def);
  return s;
}
Bytes channel_record(std::uint16_t id, std::uint16_t schema, const std::string& topic) {
  Bytes c;
  le(c, id, 2);
  le(c, schema, 2);
  text(c, topic);
  text(c, "cdr");
  Bytes map;
  text(map, "offered_qos_profiles");
  text(map, "- depth: 7");
  le(c, map.size(), 4);
  c.insert(c.end(), map.begin(), map.end());
  return c;
}
Bytes message_record(std::uint16_t channel, std::uint64_t t, std::uint8_t tag) {
  Bytes m;
  le(m, channel, 2);
  le(m, 0, 4);
  le(m, t, 8);
  le(m, t, 8);
  const Bytes p = payload(tag);
  m.insert(m.end(), p.begin(), p.end());
  return m;
}

struct Built {
  Bytes file;
  std::vector<std::size_t> chunk_offsets;
};

// Two channels (/a JointState-like, /b) over two chunks of 3 and 2 messages, schemas and channels in the
// first chunk as rosbag2's writer puts them; `summary`: schemas, channels, statistics and a footer that
// points at them (else a footer with summary_start 0).
Built build_mcap(const std::string& compression, bool summary) {
  Built b;
  Bytes& f = b.file;
  const Bytes magic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
  f = magic;
  Bytes header;
  text(header, "ros2");
  text(header, "formats_test");
  rec(f, 0x01, header);
  Bytes meta;
  text(meta, "rehab");
  Bytes kv;
  text(kv, "angle_unit");
  text(kv, "rad");
  le(meta, kv.size(), 4);
  meta.insert(meta.end(), kv.begin(), kv.end());
  rec(f, 0x0C, meta);
  const std::vector<std::vector<std::pair<std::uint16_t, std::uint64_t>>> chunks = {
      {{1, 30}, {2, 10}, {1, 20}}, {{2, 50}, {1, 40}}};
  std::uint8_t tag = 1;
  for (std::size_t k = 0; k < chunks.size(); ++k) {
    Bytes records;
    if (k == 0) {
      rec(records, 0x03, schema_record(1, "std_msgs/msg/String", "string data"));
      rec(records, 0x04, channel_record(1, 1, "/a"));
      rec(records, 0x04, channel_record(2, 1, "/b"));
    }
    std::uint64_t lo = ~0ull, hi = 0;
    for (const auto& [ch, t] : chunks[k]) {
      rec(records, 0x05, message_record(ch, t, tag++));
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
    Bytes packed;
    if (compression == "zstd") {
      packed.resize(ZSTD_compressBound(records.size()));
      packed.resize(ZSTD_compress(packed.data(), packed.size(), records.data(), records.size(), 3));
    } else if (compression == "lz4") {
      packed.resize(LZ4F_compressFrameBound(records.size(), nullptr));
      packed.resize(
          LZ4F_compressFrame(packed.data(), packed.size(), records.data(), records.size(), nullptr));
    } else {
      packed = records;
    }
    Bytes chunk;
    le(chunk, lo, 8);
    le(chunk, hi, 8);
    le(chunk, records.size(), 8);
    le(chunk, reference_crc(records, 0, records.size()), 4);
    text(chunk, compression);
    le(chunk, packed.size(), 8);
    chunk.insert(chunk.end(), packed.begin(), packed.end());
    b.chunk_offsets.push_back(f.size());
    rec(f, 0x06, chunk);
    Bytes index;  // one (empty-bodied) message index per channel: readers skip them
    le(index, 1, 2);
    le(index, 0, 4);
    rec(f, 0x07, index);
  }
  Bytes data_end;
  le(data_end, reference_crc(f, 0, f.size()), 4);
  rec(f, 0x0F, data_end);
  const std::size_t summary_start = f.size();
  if (summary) {
    rec(f, 0x03, schema_record(1, "std_msgs/msg/String", "string data"));
    rec(f, 0x04, channel_record(1, 1, "/a"));
    rec(f, 0x04, channel_record(2, 1, "/b"));
    Bytes stats;
    le(stats, 5, 8);
    le(stats, 1, 2);
    le(stats, 2, 4);
    le(stats, 0, 4);
    le(stats, 1, 4);
    le(stats, 2, 4);
    le(stats, 10, 8);
    le(stats, 50, 8);
    le(stats, 0, 4);
    rec(f, 0x0B, stats);
  }
  Bytes footer;
  le(footer, summary ? summary_start : 0, 8);
  le(footer, 0, 8);
  const std::size_t footer_at = f.size();
  rec(f, 0x02, footer);  // length fixed below: 20 with the CRC
  f[footer_at + 1] = 20;
  le(f, summary ? reference_crc(f, summary_start, f.size()) : 0, 4);
  f.insert(f.end(), magic.begin(), magic.end());
  return b;
}

void write_bytes(const fs::path& p, const Bytes& b) {
  std::ofstream o(p, std::ios::binary);
  o.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

TEST(BagMcap, ReadsEveryCompressionWithAndWithoutSummary) {
  for (const std::string compression : {"", "zstd", "lz4"}) {
    for (const bool summary : {true, false}) {
      SCOPED_TRACE("compression '" + compression + "', summary " + (summary ? "yes" : "no"));
      const fs::path dir = fresh("spec_" + compression + (summary ? "_s" : "_n"));
      fs::create_directories(dir);
      const fs::path file = dir / "spec.mcap";
      write_bytes(file, build_mcap(compression, summary).file);
      const BagReader r(file.string());
      const BagInfo& i = r.info();
      EXPECT_EQ(i.storage, Storage::kMcap);
      EXPECT_TRUE(i.problems.empty());
      EXPECT_EQ(i.compression, std::vector<std::string>{compression.empty() ? "none" : compression});
      EXPECT_EQ(i.message_count, 5u);
      EXPECT_EQ(i.starting_time_ns, 10);
      EXPECT_EQ(i.duration_ns, 40);
      EXPECT_EQ(i.angle_unit, "rad");
      EXPECT_TRUE(i.angle_unit_recorded);
      ASSERT_EQ(i.topics.size(), 2u);
      EXPECT_EQ(i.topics[0].name, "/a");
      EXPECT_EQ(i.topics[0].type, "std_msgs/msg/String");
      EXPECT_EQ(i.topics[0].message_count, 3u);
      EXPECT_EQ(i.topics[0].offered_qos_profiles, "- depth: 7");
      EXPECT_EQ(i.topics[0].message_definition, "string data");
      const std::vector<Message> m = r.messages();
      ASSERT_EQ(m.size(), 5u);
      const std::vector<std::int64_t> times = {10, 20, 30, 40, 50};
      for (std::size_t k = 0; k < m.size(); ++k) EXPECT_EQ(m[k].timestamp_ns, times[k]);
      EXPECT_EQ(m[0].data, payload(2));  // /b at 10 ns, the second message written
      EXPECT_EQ(m[0].topic_id, 2);
    }
  }
}

TEST(BagMcap, TruncatedFileRecoversEveryIntactChunk) {
  const Built b = build_mcap("zstd", true);
  const fs::path dir = fresh("mcap_truncated");
  fs::create_directories(dir);
  const fs::path file = dir / "cut.mcap";
  Bytes cut(b.file.begin(), b.file.begin() + static_cast<long>(b.chunk_offsets[1] + 20));  // inside chunk 2
  write_bytes(file, cut);
  const std::string e = error_of([&] { BagReader r(file.string()); });
  EXPECT_NE(e.find(file.string()), std::string::npos) << e;
  EXPECT_NE(e.find("byte " + std::to_string(b.chunk_offsets[1])), std::string::npos) << e;
  EXPECT_NE(e.find("extends past the end of the file"), std::string::npos) << e;
  EXPECT_NE(e.find("3 intact messages can be read with --recover"), std::string::npos) << e;
  const BagReader r(file.string(), {true, ""});
  EXPECT_EQ(r.info().message_count, 3u);
  EXPECT_EQ(r.messages().size(), 3u);
  ASSERT_FALSE(r.info().problems.empty());
  EXPECT_NE(r.info().problems.front().find("truncated"), std::string::npos) << r.info().problems.front();
}

TEST(BagMcap, CorruptChunkIsNamedAndTheOthersStillRead) {
  for (const std::string compression : {"", "zstd", "lz4"}) {
    SCOPED_TRACE("compression '" + compression + "'");
    Built b = build_mcap(compression, true);
    // A byte in the last part of chunk 2's records (its payload bytes when uncompressed).
    const std::size_t chunk2 = b.chunk_offsets[1];
    std::size_t len = 0;
    for (int k = 0; k < 8; ++k) len |= static_cast<std::size_t>(b.file[chunk2 + 1 + k]) << (8 * k);
    b.file[chunk2 + 9 + len - 6] ^= 0x5A;
    const fs::path dir = fresh("mcap_corrupt_" + compression);
    fs::create_directories(dir);
    const fs::path file = dir / "bad.mcap";
    write_bytes(file, b.file);
    const std::string e = error_of([&] { BagReader r(file.string()); });
    EXPECT_NE(e.find(file.string() + ": damaged MCAP file: byte " + std::to_string(chunk2) + ": Chunk"),
              std::string::npos)
        << e;
    const BagReader r(file.string(), {true, ""});
    EXPECT_EQ(r.messages().size(), 3u);  // chunk 1's
    ASSERT_GE(r.info().problems.size(), 1u);
    EXPECT_NE(r.info().problems.front().find("its messages are lost"), std::string::npos)
        << r.info().problems.front();
  }
}

TEST(BagMcap, NotMcapAndGarbageAreInputErrors) {
  const fs::path dir = fresh("mcap_garbage");
  fs::create_directories(dir);
  write_bytes(dir / "x.mcap", {'h', 'e', 'l', 'l', 'o'});
  EXPECT_NE(error_of([&] { BagReader r((dir / "x.mcap").string()); }).find("not an MCAP file"),
            std::string::npos);
  // Every prefix of a valid file: an InputError or (with recover) a subset of its messages, never a crash.
  const Bytes full = build_mcap("lz4", true).file;
  for (std::size_t n = 8; n < full.size(); n += 7) {
    write_bytes(dir / "p.mcap", Bytes(full.begin(), full.begin() + static_cast<long>(n)));
    EXPECT_FALSE(error_of([&] { BagReader r((dir / "p.mcap").string()); }).empty()) << n;
    EXPECT_LE(BagReader((dir / "p.mcap").string(), {true, ""}).messages().size(), 5u);
  }
}

// ---- our MCAP writer ------------------------------------------------------------------------------------

TEST(BagMcapWriter, RoundTripWithEmbeddedDefinitionsAndMarker) {
  for (const std::string compression : {"none", "zstd", "lz4"}) {
    SCOPED_TRACE(compression);
    const fs::path dir = fresh("writer_" + compression);
    {
      WriterOptions o;
      o.storage = Storage::kMcap;
      o.compression = compression;
      o.angle_unit = "rad";
      BagWriter w(dir.string(), o);
      const auto a = w.add_topic(
          {"/rehab/arm/joint_states", "sensor_msgs/msg/JointState", "cdr", "- depth: 1", 0, 0, ""});
      const auto d =
          w.add_topic({"/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "cdr", "", 0, 0, ""});
      for (int k = 0; k < 3000; ++k) {
        w.write(a, 1'000'000 + 10 * k, payload(static_cast<std::uint8_t>(k)));
        if (k % 1000 == 0) {
          w.write(d, 1'000'000 + 10 * k + 5, payload(0xD));
          w.flush();  // several chunks
        }
      }
      const BagInfo info = w.close();
      EXPECT_EQ(info.message_count, 3003u);
    }
    const fs::path file = dir / (dir.filename().string() + "_0.mcap");
    ASSERT_TRUE(fs::is_regular_file(file));
    const YAML::Node meta = YAML::LoadFile((dir / "metadata.yaml").string())["rosbag2_bagfile_information"];
    EXPECT_EQ(meta["storage_identifier"].as<std::string>(), "mcap");
    EXPECT_EQ(meta["custom_data"]["rehab.angle_unit"].as<std::string>(), "rad");
    for (const std::string& path : {dir.string(), file.string()}) {
      const BagReader r(path);
      const BagInfo& i = r.info();
      EXPECT_TRUE(i.problems.empty());
      EXPECT_EQ(i.message_count, 3003u);
      EXPECT_EQ(i.angle_unit, "rad");
      EXPECT_TRUE(i.angle_unit_recorded);
      EXPECT_EQ(i.compression, std::vector<std::string>{compression});
      ASSERT_EQ(i.topics.size(), 2u);
      EXPECT_EQ(i.topics[0].offered_qos_profiles, "- depth: 1");
      EXPECT_EQ(i.topics[0].message_definition, message_definition("sensor_msgs/msg/JointState"));
      EXPECT_EQ(i.topics[1].message_definition, message_definition("diagnostic_msgs/msg/DiagnosticArray"));
      const std::vector<Message> m = r.messages();
      ASSERT_EQ(m.size(), 3003u);
      EXPECT_EQ(m[1].topic_id, i.topics[1].id);  // the diagnostics message at +5 ns comes second
      EXPECT_EQ(m.back().data, payload(static_cast<std::uint8_t>(2999)));
    }
  }
}

std::uint64_t read_le(const Bytes& b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i)
    v |= static_cast<std::uint64_t>(b.at(at + static_cast<std::size_t>(i))) << (8 * i);
  return v;
}

// The summary of our writer's file, walked with the spec alone: the footer points at it, each Summary Offset
// at a group of its opcode, each Chunk Index at a Chunk record of the stated length and at a Message Index of
// each channel, the Statistics count every message.
TEST(BagMcapWriter, SummaryAndIndexesPointWhereTheSpecSays) {
  const fs::path dir = fresh("writer_index");
  {
    WriterOptions o;
    o.storage = Storage::kMcap;
    BagWriter w(dir.string(), o);
    const auto a = w.add_topic({"/a", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""});
    const auto b = w.add_topic({"/b", "rehab_msgs/msg/LifecycleCommand", "cdr", "", 0, 0, ""});
    for (int k = 0; k < 30; ++k) {
      w.write(k % 3 == 0 ? b : a, 1000 + k, payload(static_cast<std::uint8_t>(k)));
      if (k % 10 == 9) w.flush();
    }
  }
  std::ifstream in(dir / (dir.filename().string() + "_0.mcap"), std::ios::binary);
  const Bytes f((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(f.size(), 8u + 29u);
  const std::size_t footer = f.size() - 8 - 29;
  ASSERT_EQ(f[footer], 0x02);
  const std::size_t summary_start = read_le(f, footer + 9, 8), offsets_start = read_le(f, footer + 17, 8);
  EXPECT_EQ(read_le(f, footer + 25, 4), reference_crc(f, summary_start, footer + 25));
  std::map<int, int> chunk_indexes_checked;
  std::uint64_t statistics_count = 0;
  for (std::size_t at = summary_start; at < offsets_start;) {
    const std::uint8_t op = f[at];
    const std::size_t len = read_le(f, at + 1, 8), c = at + 9;
    if (op == 0x08) {  // Chunk Index: start, end, chunk offset, chunk length, map<u16,u64>, index length, ...
      const std::size_t chunk = read_le(f, c + 16, 8), chunk_length = read_le(f, c + 24, 8);
      EXPECT_EQ(f[chunk], 0x06);
      EXPECT_EQ(read_le(f, chunk + 1, 8) + 9, chunk_length);
      const std::size_t map_len = read_le(f, c + 32, 4);
      for (std::size_t e = 0; e < map_len; e += 10) {
        const std::size_t index_at = read_le(f, c + 36 + e + 2, 8);
        EXPECT_EQ(f[index_at], 0x07);
        EXPECT_EQ(read_le(f, index_at + 9, 2), read_le(f, c + 36 + e, 2));  // the index of that channel
      }
      ++chunk_indexes_checked[0];
    } else if (op == 0x0B) {
      statistics_count = read_le(f, c, 8);
    }
    at = c + len;
  }
  EXPECT_EQ(chunk_indexes_checked[0], 3);
  EXPECT_EQ(statistics_count, 30u);
  int groups = 0;
  for (std::size_t at = offsets_start; at < footer; at += 9 + read_le(f, at + 1, 8)) {
    ASSERT_EQ(f[at], 0x0E);
    EXPECT_EQ(f[read_le(f, at + 10, 8)], f[at + 9]);  // the group starts with a record of its opcode
    ++groups;
  }
  EXPECT_EQ(groups, 5);  // schemas, channels, statistics, chunk indexes, metadata index
}

TEST(BagMcapWriter, AKilledRecordersFileKeepsEveryFlushedMessage) {
  const fs::path dir = fresh("writer_killed");
  fs::path copy;
  {
    WriterOptions o;
    o.storage = Storage::kMcap;
    BagWriter w(dir.string(), o);
    const auto a = w.add_topic({"/a", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""});
    for (int k = 0; k < 50; ++k) w.write(a, 100 + k, payload(1));
    w.flush();
    for (int k = 0; k < 7; ++k) w.write(a, 200 + k, payload(2));  // unflushed: lost with the process
    copy = dir.parent_path() / "formats_writer_killed_copy.mcap";
    fs::remove(copy);
    fs::copy_file(dir / (dir.filename().string() + "_0.mcap"), copy);  // what a kill -9 leaves on disk
  }
  EXPECT_NE(
      error_of([&] { BagReader r(copy.string()); }).find("50 intact messages can be read with --recover"),
      std::string::npos);
  const BagReader r(copy.string(), {true, ""});
  EXPECT_EQ(r.messages().size(), 50u);
  EXPECT_EQ(r.info().angle_unit, "deg");  // no marker asked for
  EXPECT_FALSE(r.info().angle_unit_recorded);
}

// `rehab bag reindex` of an MCAP folder (as `ros2 bag reindex` of rosbag2's MCAP storage): metadata.yaml
// rebuilt from the file gives the bag back, the angle unit marker included; a killed recorder's file gives
// its intact messages, and the faults are said.
TEST(BagMcapReindex, RebuildsMetadataFromTheFile) {
  const fs::path dir = fresh("reindex_mcap");
  {
    WriterOptions o;
    o.storage = Storage::kMcap;
    o.angle_unit = "rad";
    BagWriter w(dir.string(), o);
    const auto a =
        w.add_topic({"/rehab/arm/joint_states", "sensor_msgs/msg/JointState", "cdr", "- depth: 1", 0, 0, ""});
    const auto d = w.add_topic({"/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "cdr", "", 0, 0, ""});
    for (int k = 0; k < 40; ++k)
      w.write(k % 4 == 0 ? d : a, 5'000 + 10 * k, payload(static_cast<std::uint8_t>(k)));
  }
  const BagInfo before = BagReader(dir.string()).info();
  fs::remove(dir / "metadata.yaml");
  const std::string unindexed = error_of([&] { BagReader r(dir.string()); });
  EXPECT_NE(unindexed.find("run `rehab bag reindex " + dir.string() + "`"), std::string::npos) << unindexed;
  const BagInfo info = reindex(dir.string());
  EXPECT_TRUE(info.problems.empty());
  EXPECT_EQ(info.message_count, 40u);
  const YAML::Node meta = YAML::LoadFile((dir / "metadata.yaml").string())["rosbag2_bagfile_information"];
  EXPECT_EQ(meta["storage_identifier"].as<std::string>(), "mcap");
  EXPECT_EQ(meta["relative_file_paths"][0].as<std::string>(), dir.filename().string() + "_0.mcap");
  EXPECT_EQ(meta["custom_data"]["rehab.angle_unit"].as<std::string>(), "rad");
  const BagReader r(dir.string());
  EXPECT_EQ(r.info().metadata_version, kMetadataVersion);
  EXPECT_EQ(r.info().message_count, before.message_count);
  EXPECT_EQ(r.info().starting_time_ns, 5'000);
  EXPECT_EQ(r.info().duration_ns, 390);
  EXPECT_EQ(r.info().angle_unit, "rad");
  EXPECT_TRUE(r.info().angle_unit_recorded);
  ASSERT_EQ(r.info().topics.size(), 2u);
  EXPECT_EQ(r.topic("/rehab/arm/joint_states")->message_count, 30u);
  EXPECT_EQ(r.topic("/rehab/arm/joint_states")->offered_qos_profiles, "- depth: 1");
  EXPECT_EQ(r.topic("/diagnostics")->message_count, 10u);
  EXPECT_EQ(r.messages().size(), 40u);
}

TEST(BagMcapReindex, AKilledRecordersFolderGivesItsIntactMessages) {
  const fs::path dir = fresh("reindex_killed");
  const fs::path killed = fresh("reindex_killed_copy");
  fs::create_directories(killed);
  {
    WriterOptions o;
    o.storage = Storage::kMcap;
    BagWriter w(dir.string(), o);
    const auto a = w.add_topic({"/a", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""});
    for (int k = 0; k < 50; ++k) w.write(a, 100 + k, payload(1));
    w.flush();
    for (int k = 0; k < 7; ++k) w.write(a, 200 + k, payload(2));  // unflushed: lost with the process
    const std::string name = dir.filename().string() + "_0.mcap";
    fs::copy_file(dir / name, killed / name);  // what a kill -9 leaves
  }
  const BagInfo info = reindex(killed.string());
  EXPECT_EQ(info.message_count, 50u);
  ASSERT_FALSE(info.problems.empty());
  EXPECT_NE(info.problems.front().find("no data end, summary or footer: truncated"), std::string::npos)
      << info.problems.front();
  // The file is still damaged: read strictly it is refused, with recover it matches metadata.yaml.
  EXPECT_NE(
      error_of([&] { BagReader r(killed.string()); }).find("50 intact messages can be read with --recover"),
      std::string::npos);
  const BagReader r(killed.string(), {true, ""});
  EXPECT_EQ(r.info().metadata_version, kMetadataVersion);
  EXPECT_EQ(r.info().message_count, 50u);
  EXPECT_EQ(r.info().duration_ns, 49);
  EXPECT_EQ(r.messages().size(), 50u);
}

TEST(BagMcapReindex, RefusesAFolderOfNoneOrTwoStorageFilesAndAFileThatIsNotMcap) {
  const fs::path dir = fresh("reindex_two");
  {
    WriterOptions o;
    o.storage = Storage::kMcap;
    BagWriter w(dir.string(), o);
    w.write(w.add_topic({"/a", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""}), 1, payload(1));
  }
  std::ofstream(dir / "other_0.db3") << "x";
  std::string e = error_of([&] { reindex(dir.string()); });
  EXPECT_NE(
      e.find(dir.string() + ": holds 1 .db3 files and 1 .mcap files; reindex needs exactly one storage file"),
      std::string::npos)
      << e;
  fs::remove(dir / "other_0.db3");
  fs::remove(dir / "metadata.yaml");
  {
    std::ofstream garbage(dir / (dir.filename().string() + "_0.mcap"), std::ios::trunc);
    garbage << "not an mcap file";
  }
  e = error_of([&] { reindex(dir.string()); });
  EXPECT_NE(e.find("formats_reindex_two_0.mcap: not an MCAP file"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir / "metadata.yaml"));
}

TEST(BagMcapWriter, RefusesATypeWithoutADefinitionAndABadOption) {
  WriterOptions o;
  o.storage = Storage::kMcap;
  const fs::path dir = fresh("writer_unknown");
  BagWriter w(dir.string(), o);
  EXPECT_NE(error_of([&] {
              w.add_topic({"/t", "geometry_msgs/msg/Twist", "cdr", "", 0, 0, ""});
            }).find("no message definition of geometry_msgs/msg/Twist"),
            std::string::npos);
  o.compression = "brotli";
  EXPECT_NE(error_of([&] {
              BagWriter x(fresh("writer_bad").string(), o);
            }).find("'brotli' is not none, zstd or lz4"),
            std::string::npos);
}

TEST(BagMarker, SqliteBagsCarryTheAngleUnitInCustomData) {
  const fs::path with = fresh("marker_rad"), without = fresh("marker_none");
  {
    WriterOptions o;
    o.angle_unit = "rad";
    BagWriter w(with.string(), o);
    w.write(w.add_topic({"/a", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""}), 5, payload(1));
  }
  {
    BagWriter w(without.string());
    w.write(w.add_topic({"/a", "sensor_msgs/msg/JointState", "cdr", "", 0, 0, ""}), 5, payload(1));
  }
  const YAML::Node meta = YAML::LoadFile((with / "metadata.yaml").string())["rosbag2_bagfile_information"];
  EXPECT_EQ(meta["version"].as<int>(), 5);  // what Humble reads; it ignores custom_data before version 6
  EXPECT_EQ(meta["custom_data"]["rehab.angle_unit"].as<std::string>(), "rad");
  EXPECT_EQ(BagReader(with.string()).info().angle_unit, "rad");
  EXPECT_TRUE(BagReader(with.string()).info().angle_unit_recorded);
  EXPECT_EQ(BagReader(without.string()).info().angle_unit, "deg");
  EXPECT_FALSE(BagReader(without.string()).info().angle_unit_recorded);
  EXPECT_FALSE(
      YAML::LoadFile((without / "metadata.yaml").string())["rosbag2_bagfile_information"]["custom_data"]);
}

// ---- message definitions from idl/ ----------------------------------------------------------------------

TEST(BagDefinitions, JointStateAsRosbag2JoinsItsDependencies) {
  const std::string bar(80, '=');
  EXPECT_EQ(
      message_definition("sensor_msgs/msg/JointState"),
      "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
      "\n" +
          bar +
          "\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
          "\n" +
          bar + "\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n");
  EXPECT_EQ(message_definition("geometry_msgs/msg/Twist"), "");
}

// sensor_msgs/Imu as `ros2 bag record` embeds it, comments left out: fixed-size arrays keep their size
// ("float64[9]", the .msg spelling of IDL's `double x[9]`), and the three dependencies follow in sorted
// order.
TEST(BagDefinitions, ImuKeepsItsFixedSizeCovarianceArrays) {
  const std::string bar(80, '=');
  EXPECT_EQ(
      message_definition("sensor_msgs/msg/Imu"),
      "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
      "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
      "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n"
      "\n" +
          bar +
          "\nMSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
          "\n" +
          bar +
          "\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
          "\n" +
          bar +
          "\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
          "\n" +
          bar + "\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n");
}

TEST(BagDefinitions, EveryRigTypeHasOneAndEachDependencyOnce) {
  for (const char* type : {"sensor_msgs/msg/JointState", "trajectory_msgs/msg/JointTrajectory",
                           "diagnostic_msgs/msg/DiagnosticArray", "rehab_msgs/msg/LifecycleCommand",
                           "rehab_msgs/msg/CalibrationModel", "rehab_msgs/msg/ActuatorSafety"}) {
    SCOPED_TRACE(type);
    const std::string d = message_definition(type);
    ASSERT_FALSE(d.empty());
    const std::size_t header = d.find("MSG: std_msgs/Header\n");
    ASSERT_NE(header, std::string::npos);
    EXPECT_EQ(d.find("MSG: std_msgs/Header\n", header + 1), std::string::npos);
    EXPECT_NE(d.find("MSG: builtin_interfaces/Time\n"), std::string::npos);
  }
  const std::string diag = message_definition("diagnostic_msgs/msg/DiagnosticArray");
  EXPECT_NE(diag.find("MSG: diagnostic_msgs/DiagnosticStatus\nuint8 OK=0\n"), std::string::npos);
  EXPECT_NE(diag.find("MSG: diagnostic_msgs/KeyValue\nstring key\nstring value\n"), std::string::npos);
  EXPECT_NE(message_definition("rehab_msgs/msg/ActuatorSafety").find("uint64 period\nuint8 state\n"),
            std::string::npos);
}

}  // namespace
}  // namespace rehab::bag
