// Line-oriented reading of text mocap files (BVH, ASF, AMC) with errors that name the file and line.
//
//   TextFile file = text_from_bytes(path, read_whole_file(path));   // lines without '\n' / "\r\n"
//   for (std::string_view field : split_fields(file.lines[0])) ...
//   if (!parse_finite_double(field, &value)) fail_at(file, 1, "'" + std::string(field) + "' is not a
//   number");
//
// Private to rehab_io: header-only so it needs no build change.
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "rehab/core/error.hpp"

namespace rehab::io::detail {

struct TextFile {
  std::string path;
  std::vector<std::string> lines;  // terminators stripped; index i is line i + 1
};

[[noreturn]] inline void fail(const std::string& path, const std::string& message) {
  throw InputError(path + ": " + message);
}

// `line_index` is 0-based; messages use the 1-based line number an editor shows.
[[noreturn]] inline void fail_at(const TextFile& file, std::size_t line_index, const std::string& message) {
  throw InputError(file.path + ":" + std::to_string(line_index + 1) + ": " + message);
}

// The lines of a text file already in memory; `path` names it in messages.
inline TextFile text_from_bytes(const std::string& path, std::string_view bytes) {
  // A UTF-8 byte order mark is not part of the first keyword.
  if (bytes.substr(0, 3) == "\xEF\xBB\xBF") bytes.remove_prefix(3);
  TextFile file{path, {}};
  std::size_t start = 0;
  while (start < bytes.size()) {
    std::size_t end = bytes.find('\n', start);
    if (end == std::string_view::npos) end = bytes.size();
    std::size_t stop = end;
    if (stop > start && bytes[stop - 1] == '\r') --stop;  // CRLF files (CMU AMC/ASF) read the same as LF
    file.lines.emplace_back(bytes.substr(start, stop - start));
    start = end + 1;
  }
  return file;
}

inline std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) fail(path, "read error");
  return buffer.str();
}

inline bool is_field_separator(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

// Whitespace-separated fields of one line, as views into it.
inline std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_field_separator(line[i])) ++i;
    const std::size_t begin = i;
    while (i < line.size() && !is_field_separator(line[i])) ++i;
    if (i > begin) fields.push_back(line.substr(begin, i - begin));
  }
  return fields;
}

inline bool is_blank(std::string_view line) { return split_fields(line).empty(); }

// Whole-field, locale-independent parse; rejects trailing junk, NaN and infinities.
inline bool parse_finite_double(std::string_view text, double* value) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);  // from_chars does not take a '+'
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

inline bool parse_count(std::string_view text, std::size_t* value) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, *value);
  return ec == std::errc() && ptr == end;
}

inline bool parse_integer(std::string_view text, long long* value) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, *value);
  return ec == std::errc() && ptr == end;
}

// A field quote_text for a message, cut short so a binary file cannot produce a megabyte-long error.
inline std::string quote_text(std::string_view text) {
  constexpr std::size_t kMaxShown = 40;
  if (text.size() > kMaxShown) return "'" + std::string(text.substr(0, kMaxShown)) + "...'";
  return "'" + std::string(text) + "'";
}

// Appended to a bad-line message when the line is the file's last: a cut-off file is the likely cause.
inline std::string truncation_hint(const TextFile& file, std::size_t line_index) {
  return line_index + 1 >= file.lines.size() ? " (last line of the file: truncated?)" : "";
}

inline std::string join(const std::vector<std::string>& items, const std::string& separator = ", ") {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += separator;
    out += items[i];
  }
  return out;
}

}  // namespace rehab::io::detail
