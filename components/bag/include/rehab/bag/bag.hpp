// rosbag2-compatible bags: a folder with one SQLite3 file (`<folder name>_0.db3`, the Humble sqlite3 storage
// layout, schema version 3) and `metadata.yaml` (rosbag2_bagfile_information version 5), so that
// `ros2 bag info` / `ros2 bag play` of ROS 2 Humble read it. Messages are stored as rosbag2 stores them: the
// CDR serialized payload with its 4-byte encapsulation header. No DDS here: bytes in, bytes out
// (docs/FORMATS.md "Bags").
//
//   rehab::bag::BagWriter w("out/session");                    // refuses an existing path
//   const int id = w.add_topic({"/rehab/arm/joint_states", "sensor_msgs/msg/JointState", "cdr", qos_yaml});
//   w.write(id, receive_time_ns, cdr_bytes);                   // committed in batches, see flush()
//   w.close();                                                 // last commit, then metadata.yaml
//
//   rehab::bag::BagReader r("out/session");                    // InputError naming the file and the fault
//   for (const rehab::bag::Message& m : r.messages()) ...      // by timestamp, then insertion order
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace rehab::bag {

struct TopicInfo {
  std::string name;                  // ROS 2 name: /rehab/arm/joint_states
  std::string type;                  // ROS 2 type: sensor_msgs/msg/JointState
  std::string serialization_format;  // "cdr"
  std::string offered_qos_profiles;  // YAML text, as rosbag2 (may be empty)
  std::int64_t id = 0;               // row id in the topics table (set by the writer and the reader)
  std::uint64_t message_count = 0;   // set by the reader (from the messages table)
};

struct Message {
  std::int64_t topic_id = 0;
  std::int64_t timestamp_ns = 0;  // receive time, nanoseconds since the Unix epoch
  std::vector<std::uint8_t> data;
};

// What metadata.yaml says, checked against the database by the reader.
struct BagInfo {
  std::string dir;
  std::string db_file;  // full path of the .db3 file
  std::string ros_distro;
  int schema_version = 0;
  std::int64_t starting_time_ns = 0;
  std::int64_t duration_ns = 0;
  std::uint64_t message_count = 0;
  std::vector<TopicInfo> topics;
};

inline constexpr int kSchemaVersion = 3;  // rosbag2 Humble's sqlite3 schema
inline constexpr int kMetadataVersion = 5;
inline constexpr const char* kRosDistro = "humble";

// One SQLite database handle with checked statements; shared by the writer and the reader.
class Database final {
 public:
  enum class Mode { kReadOnly, kReadWrite, kCreate };
  Database(const std::string& path, Mode mode);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  void exec(const std::string& sql);  // throws InputError naming the file, the statement and SQLite's error
  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& what) const;

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

class BagWriter final {
 public:
  // Creates `dir` (it must not exist: a bag is never overwritten) and its database.
  explicit BagWriter(const std::string& dir);
  // Closes the bag if close() was not called; never throws (a failure is printed on stderr).
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  // Registers a topic; returns its id for write(). A name given twice is an InputError.
  std::int64_t add_topic(const TopicInfo& topic);
  // Appends one message; committed at the latest `commit_every` messages later or at flush().
  void write(std::int64_t topic_id, std::int64_t timestamp_ns, const std::vector<std::uint8_t>& data);
  // Commits what was written, so that a crash from here on loses nothing written so far.
  void flush();
  // Commits and writes metadata.yaml; the bag is complete. Idempotent.
  BagInfo close();

  const std::string& dir() const { return dir_; }
  std::uint64_t message_count() const { return message_count_; }

 private:
  void begin_if_needed();

  std::string dir_;
  std::string db_name_;
  std::unique_ptr<Database> db_;
  sqlite3_stmt* insert_ = nullptr;
  bool in_transaction_ = false;
  bool closed_ = false;
  std::size_t uncommitted_ = 0;
  std::vector<TopicInfo> topics_;
  std::uint64_t message_count_ = 0;
  std::int64_t first_ns_ = 0, last_ns_ = 0;
};

class BagReader final {
 public:
  // Reads and checks metadata.yaml, opens the database and checks its schema and tables against it.
  explicit BagReader(const std::string& dir);
  const BagInfo& info() const { return info_; }
  // The topic of `name` (a ROS 2 name), or nullptr.
  const TopicInfo* topic(const std::string& name) const;
  // Every message, by timestamp then row id (the order rosbag2 plays them).
  std::vector<Message> messages() const;

 private:
  BagInfo info_;
  std::unique_ptr<Database> db_;
};

// Writes `info.dir`/metadata.yaml (atomically: whole or not at all) for the database `db_name` in it.
void write_metadata_file(const BagInfo& info, const std::string& db_name);

// `rehab bag reindex` (as `ros2 bag reindex`): rebuilds metadata.yaml of the bag folder `dir` from its one
// .db3 file (topics table, message counts, first and last timestamps), e.g. for the bag of a killed
// recorder, which keeps what it committed but has no metadata.yaml. An existing metadata.yaml is replaced.
// InputError naming the file when the folder holds no or several .db3 files or the database is not a bag.
BagInfo reindex(const std::string& dir);

// Whether `dir` looks like a bag (a folder with metadata.yaml): for inputs that may be trials or bags.
bool is_bag_dir(const std::string& dir);

// The encapsulation header of a CDR payload is plausible (CDR/PL_CDR, big or little endian); "" when it is,
// else what is wrong.
std::string cdr_header_problem(const std::vector<std::uint8_t>& data);

}  // namespace rehab::bag
