// MCAP files (https://mcap.dev/spec, major version 0) as rosbag2's MCAP storage writes and reads them:
// profile "ros2", schemas of encoding "ros2msg" named like the type ("sensor_msgs/msg/JointState") holding
// the full message definition, channels of message encoding "cdr" whose metadata carries
// "offered_qos_profiles", messages in chunks (uncompressed, zstd, or lz4 frames), a message index after each
// chunk, and a summary (schemas, channels, statistics, chunk and metadata indexes, summary offsets). No DDS.
//
//   rehab::bag::mcap::FileWriter w("out/s/s_0.mcap", rehab::bag::mcap::Compression::kZstd, {{"angle_unit",
//   "rad"}}); w.add_channel(1, "/rehab/arm/joint_states", "sensor_msgs/msg/JointState", definition,
//   {{"offered_qos_profiles", qos}}); w.write(1, receive_time_ns, cdr_bytes); w.close(); // data end,
//   summary, footer
//
//   const rehab::bag::mcap::Contents c = rehab::bag::mcap::read_file("s_0.mcap", /*recover=*/false);
//
// The reader walks the data section record by record (it needs no summary, so the file of a killed recorder
// reads up to its last intact record) and checks every CRC. A damaged file is an InputError naming the
// file, the byte offset and the fault, and how many intact messages `recover` would read; with `recover`
// it returns those and lists the faults in Contents::problems.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace rehab::bag::mcap {

enum class Compression { kNone, kZstd, kLz4 };
// "none" | "zstd" | "lz4" (the spelling of the CLI); the MCAP field spells none as "".
std::string to_string(Compression c);
std::optional<Compression> parse_compression(const std::string& name);

// CRC-32 (ISO-HDLC, as zlib), continued from `crc` (0 to start).
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

struct Channel {
  std::uint16_t id = 0;
  std::string topic;
  std::string message_encoding;  // "cdr"
  std::string schema_name;       // the ROS 2 type, "sensor_msgs/msg/JointState"
  std::string schema_encoding;   // "ros2msg"
  std::string schema_data;       // the full message definition
  std::map<std::string, std::string> metadata;
  std::uint64_t message_count = 0;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint64_t log_time_ns = 0;
  std::vector<std::uint8_t> data;
};

struct Contents {
  std::string profile, library;
  std::vector<Channel> channels;                                       // by id
  std::vector<Message> messages;                                       // by log time, then file order
  std::map<std::string, std::map<std::string, std::string>> metadata;  // Metadata records by name
  std::vector<std::string> chunk_compressions;  // distinct, in file order ("none" for uncompressed)
  bool has_summary = false;                     // a footer pointing at a summary section
  std::vector<std::string> problems;            // with recover: "byte <offset>: <fault>; <what was lost>"
};

// Throws InputError naming `path` for a file that is not MCAP or (without `recover`) any damage.
Contents read_file(const std::string& path, bool recover);

class FileWriter final {
 public:
  // Creates `path` (it must not exist) and writes the magic, the header and a Metadata record "rehab" with
  // `rehab_metadata` (e.g. {"angle_unit": "rad"}), so that even a truncated file keeps them.
  FileWriter(const std::string& path, Compression compression,
             std::map<std::string, std::string> rehab_metadata);
  // Closes the file if close() was not called; never throws (a failure is printed on stderr).
  ~FileWriter();
  FileWriter(const FileWriter&) = delete;
  FileWriter& operator=(const FileWriter&) = delete;

  // A schema (one per type) and a channel record, written at once outside any chunk.
  void add_channel(std::uint16_t id, const std::string& topic, const std::string& type,
                   const std::string& definition, const std::map<std::string, std::string>& metadata);
  void write(std::uint16_t channel_id, std::int64_t log_time_ns, const std::vector<std::uint8_t>& data);
  // Ends the open chunk (with its message index) and hands the bytes to the OS: a crash from here on loses
  // nothing written so far; the file then lacks only its summary and footer.
  void flush();
  // Data end, summary, summary offsets, footer, magic. Idempotent.
  void close();

  const std::string& path() const { return path_; }

 private:
  struct ChunkIndex {
    std::uint64_t start_ns, end_ns, offset, length, message_index_length, compressed_size, uncompressed_size;
    std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  };
  void put(const std::vector<std::uint8_t>& bytes);  // to the file, counted and CRC'd
  void finish_chunk();

  std::string path_;
  Compression compression_;
  std::FILE* file_ = nullptr;
  bool closed_ = false;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  std::vector<std::vector<std::uint8_t>> schema_records_, channel_records_;  // for the summary
  std::map<std::string, std::uint16_t> schema_ids_;                          // type -> id
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::uint64_t metadata_offset_ = 0, metadata_length_ = 0;
  std::uint64_t message_count_ = 0, first_ns_ = 0, last_ns_ = 0;
  std::uint32_t sequence_ = 0;
  // The open chunk: its records uncompressed, and per channel (log time, offset in them).
  std::vector<std::uint8_t> chunk_;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_entries_;
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
};

}  // namespace rehab::bag::mcap
