#include "rehab/bag/bag.hpp"

#include <sqlite3.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "rehab/core/error.hpp"

namespace rehab::bag {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kCommitEvery = 200;  // messages per transaction between explicit flushes

// A prepared statement, finalized on every path.
class Statement final {
 public:
  Statement(const Database& db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db.handle(), sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK)
      db.fail("cannot prepare '" + sql + "'");
  }
  // The statement's error was reported by step(); finalize only releases it.
  ~Statement() { (void)sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  // True while there is a row; throws on an error.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    db_.fail("reading failed");
  }
  std::int64_t integer(int col) const { return sqlite3_column_int64(stmt_, col); }
  std::string text(int col) const {
    const unsigned char* t = sqlite3_column_text(stmt_, col);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  std::vector<std::uint8_t> blob(int col) const {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, col));
    const int n = sqlite3_column_bytes(stmt_, col);
    return p ? std::vector<std::uint8_t>(p, p + n) : std::vector<std::uint8_t>{};
  }
  void bind_text(int index, const std::string& value, const std::string& what) {
    if (sqlite3_bind_text(stmt_, index, value.c_str(), static_cast<int>(value.size()), SQLITE_TRANSIENT) !=
        SQLITE_OK)
      db_.fail("cannot bind " + what);
  }
  sqlite3_stmt* get() const { return stmt_; }

 private:
  const Database& db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// Back to a rollback journal so the finished file is self-contained. When that fails (another process
// reads the file, say) the bag stays in WAL mode, which SQLite and rosbag2 read too: a warning, not an error,
// so that metadata.yaml is still written.
void leave_wal_mode(const Database& db) {
  std::string mode;
  try {
    Statement st(db, "PRAGMA journal_mode=DELETE;");
    if (st.step()) mode = st.text(0);
  } catch (const InputError& e) {
    std::cerr << "rehab bag: warning: " << e.what() << " (the bag keeps its -wal file)\n";
    return;
  }
  if (mode != "delete")
    std::cerr << "rehab bag: warning: " << db.path() << ": the journal stays '" << mode
              << "' (the bag keeps its -wal file)\n";
}

std::string db_name_for(const std::string& dir) {
  std::string stem = fs::path(dir).lexically_normal().filename().string();
  if (stem.empty() || stem == "." || stem == "..") stem = "bag";
  return stem + "_0.db3";
}

}  // namespace

// ---- Database --------------------------------------------------------------------------------------------

Database::Database(const std::string& path, Mode mode) : path_(path) {
  const int flags = mode == Mode::kCreate      ? (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE)
                    : mode == Mode::kReadWrite ? SQLITE_OPEN_READWRITE
                                               : SQLITE_OPEN_READONLY;
  if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError(path + ": cannot open the SQLite3 database: " + why);
  }
  if (sqlite3_extended_result_codes(db_, 1) != SQLITE_OK) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError(path + ": cannot enable SQLite's extended result codes");
  }
}

Database::~Database() {
  // SQLITE_BUSY here means a statement was not finalized: a bug, reported, never thrown from a destructor.
  if (db_ != nullptr && sqlite3_close(db_) != SQLITE_OK)
    std::cerr << "rehab bag: " << path_ << ": closing the database failed: " << sqlite3_errmsg(db_) << "\n";
}

void Database::fail(const std::string& what) const {
  throw InputError(path_ + ": " + what + ": " + sqlite3_errmsg(db_));
}

void Database::exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string why = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    throw InputError(path_ + ": '" + sql + "' failed: " + why);
  }
}

// ---- BagWriter -------------------------------------------------------------------------------------------

BagWriter::BagWriter(const std::string& dir) : dir_(dir), db_name_(db_name_for(dir)) {
  std::error_code ec;
  require(!fs::exists(dir, ec), dir + ": already exists; a bag is never overwritten (choose another -o)");
  fs::create_directories(dir, ec);
  require(!ec, dir + ": cannot create the bag folder: " + ec.message());
  db_ = std::make_unique<Database>((fs::path(dir) / db_name_).string(), Database::Mode::kCreate);
  // WAL while recording: a committed batch survives the recorder being killed. close() goes back to a
  // plain rollback journal so the finished file is self-contained (no -wal/-shm beside it).
  db_->exec("PRAGMA journal_mode=WAL;");
  db_->exec("PRAGMA synchronous=NORMAL;");
  db_->exec("CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);");
  db_->exec("INSERT INTO schema VALUES(" + std::to_string(kSchemaVersion) + ", '" + kRosDistro + "');");
  db_->exec(
      "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
      "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);");
  db_->exec(
      "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
      "data BLOB NOT NULL);");
  db_->exec("CREATE INDEX timestamp_idx ON messages (timestamp ASC);");
  if (sqlite3_prepare_v2(db_->handle(), "INSERT INTO messages (timestamp, topic_id, data) VALUES (?, ?, ?);",
                         -1, &insert_, nullptr) != SQLITE_OK)
    db_->fail("cannot prepare the message insert");
}

BagWriter::~BagWriter() {
  try {
    close();
  } catch (const std::exception& e) {
    std::cerr << "rehab bag: " << e.what() << "\n";
  }
  if (sqlite3_finalize(insert_) != SQLITE_OK)
    std::cerr << "rehab bag: " << db_->path()
              << ": finalizing the message insert failed: " << sqlite3_errmsg(db_->handle()) << "\n";
}

std::int64_t BagWriter::add_topic(const TopicInfo& topic) {
  require(!closed_, dir_ + ": the bag is closed");
  for (const TopicInfo& t : topics_)
    require(t.name != topic.name, dir_ + ": topic " + topic.name + " added twice");
  Statement st(
      *db_,
      "INSERT INTO topics (name, type, serialization_format, offered_qos_profiles) VALUES (?, ?, ?, ?);");
  const std::string of = " of topic " + topic.name;
  st.bind_text(1, topic.name, "the name" + of);
  st.bind_text(2, topic.type, "the type" + of);
  st.bind_text(3, topic.serialization_format, "the serialization format" + of);
  st.bind_text(4, topic.offered_qos_profiles, "the offered QoS profiles" + of);
  st.step();
  TopicInfo t = topic;
  t.id = sqlite3_last_insert_rowid(db_->handle());
  t.message_count = 0;
  topics_.push_back(t);
  return t.id;
}

void BagWriter::begin_if_needed() {
  if (in_transaction_) return;
  db_->exec("BEGIN TRANSACTION;");
  in_transaction_ = true;
}

void BagWriter::write(std::int64_t topic_id, std::int64_t timestamp_ns,
                      const std::vector<std::uint8_t>& data) {
  require(!closed_, dir_ + ": the bag is closed");
  TopicInfo* topic = nullptr;
  for (TopicInfo& t : topics_)
    if (t.id == topic_id) topic = &t;
  require(topic != nullptr, dir_ + ": no topic with id " + std::to_string(topic_id));
  const std::int64_t first = message_count_ == 0 ? timestamp_ns : std::min(first_ns_, timestamp_ns);
  const std::int64_t last = message_count_ == 0 ? timestamp_ns : std::max(last_ns_, timestamp_ns);
  std::int64_t span = 0;
  require(!__builtin_sub_overflow(last, first, &span),
          db_->path() + ": topic " + topic->name + ": timestamp " + std::to_string(timestamp_ns) +
              " ns is too far from the others: the bag's duration would overflow 64-bit nanoseconds");
  begin_if_needed();
  const std::string of = " of a message of topic " + topic->name;
  // reset() returns the error of the previous step, which was thrown then: the statement is reusable.
  (void)sqlite3_reset(insert_);
  if (sqlite3_bind_int64(insert_, 1, timestamp_ns) != SQLITE_OK) db_->fail("cannot bind the timestamp" + of);
  if (sqlite3_bind_int64(insert_, 2, topic_id) != SQLITE_OK) db_->fail("cannot bind the topic id" + of);
  // data is NOT NULL: an empty message is a zero-length blob (binding an empty vector's null pointer would
  // bind NULL).
  const int bound = data.empty()
                        ? sqlite3_bind_zeroblob(insert_, 3, 0)
                        : sqlite3_bind_blob64(insert_, 3, data.data(),
                                              static_cast<sqlite3_uint64>(data.size()), SQLITE_TRANSIENT);
  if (bound != SQLITE_OK) db_->fail("cannot bind the data" + of);
  if (sqlite3_step(insert_) != SQLITE_DONE) db_->fail("cannot insert a message of topic " + topic->name);
  first_ns_ = first;
  last_ns_ = last;
  ++message_count_;
  ++topic->message_count;
  if (++uncommitted_ >= kCommitEvery) flush();
}

void BagWriter::flush() {
  if (!in_transaction_) return;
  db_->exec("COMMIT;");
  in_transaction_ = false;
  uncommitted_ = 0;
}

BagInfo BagWriter::close() {
  BagInfo info;
  info.dir = dir_;
  info.db_file = db_->path();
  info.ros_distro = kRosDistro;
  info.schema_version = kSchemaVersion;
  info.starting_time_ns = first_ns_;
  info.duration_ns = last_ns_ - first_ns_;
  info.message_count = message_count_;
  info.topics = topics_;
  if (closed_) return info;
  // closed_ only once metadata.yaml is written: a failure throws and the destructor's close() tries again.
  flush();
  // Back to a rollback journal; when that fails (another process reads the file, say) the bag stays in WAL
  // mode, which rosbag2 reads too: warn, and still write metadata.yaml.
  leave_wal_mode(*db_);
  write_metadata_file(info, db_name_);
  closed_ = true;
  return info;
}

void write_metadata_file(const BagInfo& info, const std::string& db_name) {
  const std::string& dir_ = info.dir;
  const std::string& db_name_ = db_name;
  const std::int64_t first_ns_ = info.starting_time_ns, last_ns_ = info.starting_time_ns + info.duration_ns;
  const std::uint64_t message_count_ = info.message_count;
  const std::vector<TopicInfo>& topics_ = info.topics;
  auto ns = [](const char* key, std::int64_t v) {
    YAML::Node n;
    n[key] = v;
    return n;
  };
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "rosbag2_bagfile_information" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "version" << YAML::Value << kMetadataVersion;
  out << YAML::Key << "storage_identifier" << YAML::Value << "sqlite3";
  out << YAML::Key << "duration" << YAML::Value << ns("nanoseconds", last_ns_ - first_ns_);
  out << YAML::Key << "starting_time" << YAML::Value << ns("nanoseconds_since_epoch", first_ns_);
  out << YAML::Key << "message_count" << YAML::Value << message_count_;
  out << YAML::Key << "topics_with_message_count" << YAML::Value << YAML::BeginSeq;
  for (const TopicInfo& t : topics_) {
    out << YAML::BeginMap << YAML::Key << "topic_metadata" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << t.name;
    out << YAML::Key << "type" << YAML::Value << t.type;
    out << YAML::Key << "serialization_format" << YAML::Value << t.serialization_format;
    out << YAML::Key << "offered_qos_profiles" << YAML::Value << YAML::DoubleQuoted << t.offered_qos_profiles;
    out << YAML::EndMap << YAML::Key << "message_count" << YAML::Value << t.message_count << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "compression_format" << YAML::Value << YAML::DoubleQuoted << "";
  out << YAML::Key << "compression_mode" << YAML::Value << YAML::DoubleQuoted << "";
  out << YAML::Key << "relative_file_paths" << YAML::Value << YAML::BeginSeq << db_name_ << YAML::EndSeq;
  out << YAML::Key << "files" << YAML::Value << YAML::BeginSeq << YAML::BeginMap;
  out << YAML::Key << "path" << YAML::Value << db_name_;
  out << YAML::Key << "starting_time" << YAML::Value << ns("nanoseconds_since_epoch", first_ns_);
  out << YAML::Key << "duration" << YAML::Value << ns("nanoseconds", last_ns_ - first_ns_);
  out << YAML::Key << "message_count" << YAML::Value << message_count_;
  out << YAML::EndMap << YAML::EndSeq;
  out << YAML::EndMap << YAML::EndMap;
  const fs::path path = fs::path(dir_) / "metadata.yaml";
  const fs::path tmp = fs::path(dir_) / "metadata.yaml.tmp";
  {
    std::ofstream f(tmp);
    f << out.c_str() << "\n";
    require(static_cast<bool>(f), tmp.string() + ": cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);  // metadata.yaml appears whole or not at all
  require(!ec, path.string() + ": cannot write: " + ec.message());
}

// ---- BagReader -------------------------------------------------------------------------------------------

namespace {

YAML::Node field(const YAML::Node& map, const std::string& key, const std::string& where) {
  require(map.IsMap(), where + ": '" + key + "' is not in a map");
  const YAML::Node n = map[key];
  require(n.IsDefined() && !n.IsNull(), where + ": missing field '" + key + "'");
  return n;
}

template <class T>
T scalar(const YAML::Node& map, const std::string& key, const std::string& where) {
  const YAML::Node n = field(map, key, where);
  require(n.IsScalar(), where + ": field '" + key + "' is not a single value");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(where + ": field '" + key + "' has a wrong value");
  }
}

// What to do about a killed recorder's folder: the database holds what was committed, metadata.yaml is
// missing or lags behind it. The command is spelled out so that it can be pasted.
std::string reindex_hint(const std::string& dir) {
  return "; a recorder killed or stopped before it finished? Run `rehab bag reindex " + dir +
         "` to rebuild metadata.yaml from the database";
}

std::vector<fs::path> db3_files(const std::string& dir, std::error_code& ec) {
  std::vector<fs::path> dbs;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".db3") dbs.push_back(e.path());
  std::sort(dbs.begin(), dbs.end());
  return dbs;
}

// What a bag's database holds, for the reader's checks and for reindex.
struct DatabaseContents {
  int schema_version = 0;
  std::string ros_distro;
  std::vector<TopicInfo> topics;  // with their message counts
  std::uint64_t message_count = 0;
  std::int64_t first_ns = 0, last_ns = 0;  // 0, 0 when empty
};

bool has_table(Database& db, const std::string& table) {
  Statement st(db, "SELECT name FROM sqlite_master WHERE type='table' AND name=?;");
  st.bind_text(1, table, "the table name " + table);
  return st.step();
}

bool has_column(Database& db, const std::string& table, const std::string& column) {
  Statement st(db, "PRAGMA table_info(" + table + ");");
  while (st.step())
    if (st.text(1) == column) return true;
  return false;
}

DatabaseContents read_database(Database& db) {
  const std::string& dbw = db.path();
  DatabaseContents out;
  require(has_table(db, "topics") && has_table(db, "messages"),
          dbw + ": no 'topics' and 'messages' tables; not a rosbag2 sqlite3 file");
  // rosbag2's sqlite3 schemas: 3 (Humble from 0.15.4) has a schema table; before it, 2 has
  // topics.offered_qos_profiles and 1 not (Foxy, early Humble bags).
  const bool qos_column = has_column(db, "topics", "offered_qos_profiles");
  if (has_table(db, "schema")) {
    Statement st(db, "SELECT schema_version, ros_distro FROM schema;");
    require(st.step(), dbw + ": the schema table is empty");
    out.schema_version = static_cast<int>(st.integer(0));
    out.ros_distro = st.text(1);
    require(out.schema_version == kSchemaVersion,
            dbw + ": schema version " + std::to_string(out.schema_version) + " is not supported (want " +
                std::to_string(kSchemaVersion) + ", rosbag2 Humble, or a bag without a schema table)");
    require(qos_column, dbw + ": schema version 3 but the topics table has no offered_qos_profiles");
  } else {
    out.schema_version = qos_column ? 2 : 1;
  }
  Statement st(db, std::string("SELECT id, name, type, serialization_format, ") +
                       (qos_column ? "offered_qos_profiles" : "''") + " FROM topics ORDER BY id;");
  while (st.step()) {
    TopicInfo t{st.text(1), st.text(2), st.text(3), st.text(4), st.integer(0), 0};
    require(t.serialization_format == "cdr", dbw + ": topic " + t.name + " has serialization format '" +
                                                 t.serialization_format + "', not cdr");
    for (const TopicInfo& other : out.topics)
      require(other.name != t.name, dbw + ": topic " + t.name + " is in the topics table twice");
    Statement count(db, "SELECT COUNT(*) FROM messages WHERE topic_id = " + std::to_string(t.id) + ";");
    require(count.step(), dbw + ": cannot count the messages of topic " + t.name);
    t.message_count = static_cast<std::uint64_t>(count.integer(0));
    out.topics.push_back(t);
  }
  Statement total(db, "SELECT COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages;");
  require(total.step(), dbw + ": cannot count the messages");
  out.message_count = static_cast<std::uint64_t>(total.integer(0));
  out.first_ns = total.integer(1);
  out.last_ns = total.integer(2);
  std::int64_t span = 0;
  require(!__builtin_sub_overflow(out.last_ns, out.first_ns, &span),
          dbw + ": the message timestamps " + std::to_string(out.first_ns) + " .. " +
              std::to_string(out.last_ns) +
              " ns are too far apart: their difference overflows 64-bit nanoseconds");
  return out;
}

}  // namespace

BagInfo reindex(const std::string& dir) {
  std::error_code ec;
  require(fs::is_directory(dir, ec), dir + ": not a bag folder (no such folder)");
  const std::vector<fs::path> dbs = db3_files(dir, ec);
  require(!ec, dir + ": cannot list the folder: " + ec.message());
  require(dbs.size() == 1, dir + ": holds " + std::to_string(dbs.size()) +
                               " .db3 files; reindex needs exactly one (split bags are not supported)");
  // Read-write: opening checkpoints what a killed recorder left in the -wal file into the database.
  Database db(dbs[0].string(), Database::Mode::kReadWrite);
  const DatabaseContents c = read_database(db);
  leave_wal_mode(db);
  BagInfo info;
  info.dir = dir;
  info.db_file = dbs[0].string();
  info.ros_distro = c.ros_distro.empty() ? kRosDistro : c.ros_distro;
  info.schema_version = c.schema_version;
  info.starting_time_ns = c.first_ns;
  info.duration_ns = c.last_ns - c.first_ns;
  info.message_count = c.message_count;
  info.topics = c.topics;
  write_metadata_file(info, dbs[0].filename().string());
  return info;
}

bool is_bag_dir(const std::string& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) && fs::is_regular_file(fs::path(dir) / "metadata.yaml", ec);
}

std::string cdr_header_problem(const std::vector<std::uint8_t>& data) {
  if (data.size() < 4)
    return std::to_string(data.size()) + " bytes, shorter than the CDR encapsulation header";
  // RTPS encapsulation ids: CDR_BE 0x0000, CDR_LE 0x0001, PL_CDR_BE 0x0002, PL_CDR_LE 0x0003.
  if (data[0] != 0 || data[1] > 3) return "not a CDR encapsulation header";
  return "";
}

BagReader::BagReader(const std::string& dir) {
  info_.dir = dir;
  const fs::path meta_path = fs::path(dir) / "metadata.yaml";
  const std::string where = meta_path.string();
  std::error_code ec;
  require(fs::is_directory(dir, ec), dir + ": not a bag folder (no such folder)");
  if (!fs::is_regular_file(meta_path, ec)) {
    const std::vector<fs::path> dbs = db3_files(dir, ec);
    require(dbs.empty(),
            where + ": missing, but the folder holds " + dbs.front().filename().string() + reindex_hint(dir));
    throw InputError(where + ": missing; not a rosbag2 bag folder");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(where);
  } catch (const YAML::Exception& e) {
    throw InputError(where + ": not valid YAML: " + e.what());
  }
  require(root.IsMap(), where + ": not a map with 'rosbag2_bagfile_information'");
  const YAML::Node bag = root["rosbag2_bagfile_information"];
  require(bag.IsMap(), where + ": no 'rosbag2_bagfile_information' map");
  const int version = scalar<int>(bag, "version", where);
  require(version >= 1 && version <= kMetadataVersion, where + ": version " + std::to_string(version) +
                                                           " is not supported (1-" +
                                                           std::to_string(kMetadataVersion) + ")");
  const std::string storage = scalar<std::string>(bag, "storage_identifier", where);
  require(storage == "sqlite3", where + ": storage_identifier '" + storage + "' is not sqlite3");
  const YAML::Node compression = bag["compression_format"];
  require(!compression.IsDefined() || compression.IsNull() ||
              (compression.IsScalar() && compression.Scalar().empty()),
          where + ": compression_format must be empty: compressed bags are not supported");
  const YAML::Node files = field(bag, "relative_file_paths", where);
  require(files.IsSequence() && files.size() == 1,
          where + ": relative_file_paths must name exactly one .db3 file (split bags are not supported)");
  require(files[0].IsScalar(), where + ": relative_file_paths[0] is not a file name");
  const std::string db_name = files[0].Scalar();
  // A plain name of a file in the bag folder: metadata.yaml must not point anywhere else.
  require(!db_name.empty() && db_name != "." && db_name != ".." && db_name.find('/') == std::string::npos &&
              db_name.find('\\') == std::string::npos,
          where + ": relative_file_paths[0] '" + db_name + "' is not a file name in the bag folder");
  const fs::path db_path = fs::path(dir) / db_name;
  require(fs::is_regular_file(db_path, ec), db_path.string() + ": missing (named by " + where + ")");
  info_.db_file = db_path.string();
  info_.message_count = scalar<std::uint64_t>(bag, "message_count", where);
  info_.starting_time_ns =
      scalar<std::int64_t>(field(bag, "starting_time", where), "nanoseconds_since_epoch", where);
  info_.duration_ns = scalar<std::int64_t>(field(bag, "duration", where), "nanoseconds", where);
  std::map<std::string, std::pair<std::string, std::uint64_t>> meta_topics;  // name -> type, count
  const YAML::Node topics = field(bag, "topics_with_message_count", where);
  require(topics.IsSequence(), where + ": topics_with_message_count is not a list");
  for (const YAML::Node& t : topics) {
    const YAML::Node tm = field(t, "topic_metadata", where);
    require(tm.IsMap(), where + ": a topic_metadata is not a map");
    const std::string name = scalar<std::string>(tm, "name", where);
    require(meta_topics.count(name) == 0, where + ": topic " + name + " is listed twice");
    meta_topics[name] = {scalar<std::string>(tm, "type", where),
                         scalar<std::uint64_t>(t, "message_count", where)};
  }

  db_ = std::make_unique<Database>(info_.db_file, Database::Mode::kReadOnly);
  const std::string& dbw = info_.db_file;
  const DatabaseContents db = read_database(*db_);
  info_.schema_version = db.schema_version;
  info_.ros_distro = db.ros_distro;
  for (const TopicInfo& t : db.topics) {
    const auto it = meta_topics.find(t.name);
    require(it != meta_topics.end(), dbw + ": topic " + t.name + " is not in " + where + reindex_hint(dir));
    require(it->second.first == t.type,
            dbw + ": topic " + t.name + " is " + t.type + " but " + where + " says " + it->second.first);
    require(it->second.second == t.message_count,
            dbw + ": topic " + t.name + " holds " + std::to_string(t.message_count) + " messages but " +
                where + " says " + std::to_string(it->second.second) + reindex_hint(dir));
  }
  info_.topics = db.topics;
  require(info_.topics.size() == meta_topics.size(), where + ": lists " + std::to_string(meta_topics.size()) +
                                                         " topics, " + dbw + " holds " +
                                                         std::to_string(info_.topics.size()));
  require(db.message_count == info_.message_count,
          dbw + ": holds " + std::to_string(db.message_count) + " messages but " + where + " says " +
              std::to_string(info_.message_count) + reindex_hint(dir));
  // rosbag2 writes starting_time = the first message's timestamp and duration = last - first; an empty bag
  // has no timestamps to check.
  if (db.message_count > 0) {
    require(info_.starting_time_ns == db.first_ns,
            where + ": starting_time " + std::to_string(info_.starting_time_ns) +
                " ns but the first message of " + dbw + " is at " + std::to_string(db.first_ns) + " ns" +
                reindex_hint(dir));
    require(info_.duration_ns == db.last_ns - db.first_ns,
            where + ": duration " + std::to_string(info_.duration_ns) + " ns but the messages of " + dbw +
                " span " + std::to_string(db.last_ns - db.first_ns) + " ns" + reindex_hint(dir));
  }
}

const TopicInfo* BagReader::topic(const std::string& name) const {
  for (const TopicInfo& t : info_.topics)
    if (t.name == name) return &t;
  return nullptr;
}

std::vector<Message> BagReader::messages() const {
  std::vector<Message> out;
  out.reserve(info_.message_count);
  Statement st(*db_, "SELECT id, topic_id, timestamp, data FROM messages ORDER BY timestamp, id;");
  while (st.step()) {
    Message m{st.integer(1), st.integer(2), st.blob(3)};
    bool known = false;
    for (const TopicInfo& t : info_.topics) known = known || t.id == m.topic_id;
    require(known, info_.db_file + ": message " + std::to_string(st.integer(0)) + " has topic id " +
                       std::to_string(m.topic_id) + ", which is not in the topics table");
    const std::string problem = cdr_header_problem(m.data);
    require(problem.empty(), info_.db_file + ": message " + std::to_string(st.integer(0)) + ": " + problem);
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace rehab::bag
