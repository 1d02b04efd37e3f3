// The canonical trial CSV: what `rehab import` writes and what every other tool reads back.
//
//   # format: rehab-rig canonical trial v1
//   # side: right-arm-left-leg
//   # rate_hz: 100
//   # foot_strikes_s: 0.55 1.58
//   time_s,shoulder_flexion_deg,elbow_flexion_deg,hip_flexion_deg,knee_flexion_deg
//   0,-12.5,40.1,18.2,3.4
//   0.01,,40.2,18.0,3.9          <- empty cell: missing sample (NaN)
//
// The reader is strict: a file that does not follow the format is rejected with its line and column,
// never guessed at, because a silently misread trial would corrupt a model without anyone noticing.
#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "rehab/core/error.hpp"
#include "rehab/io/formats.hpp"
#include "rehab/io/load.hpp"

namespace rehab::io {

namespace {

constexpr std::string_view kFormatValue = "rehab-rig canonical trial v1";
constexpr std::array<std::string_view, 1 + kChannelCount> kColumns = {
    "time_s", "shoulder_flexion_deg", "elbow_flexion_deg", "hip_flexion_deg", "knee_flexion_deg"};
// Keys the writer emits itself; provenance may not repeat them (the reader rejects duplicates).
constexpr std::array<std::string_view, 6> kReservedKeys = {"format",         "side",        "rate_hz",
                                                           "foot_strikes_s", "foot_offs_s", "start_time_s"};

bool is_reserved(std::string_view key) {
  return std::find(kReservedKeys.begin(), kReservedKeys.end(), key) != kReservedKeys.end();
}

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
    if (end == std::string_view::npos) return parts;
    start = end + 1;
  }
}

std::string quoted(std::string_view text) { return "'" + std::string(text) + "'"; }

// Shortest text that reads back as the same double (std::to_chars): round trips are exact.
std::string format_double(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

// A finite decimal number, the whole text; nullopt for anything else ("nan", "inf", "1.5x", "").
// from_chars is locale-independent, unlike strtod, so a German locale cannot turn "0.5" into an error.
std::optional<double> parse_finite(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size())
    return std::nullopt;
  if (!std::isfinite(value)) return std::nullopt;
  return value;
}

struct Line {
  std::size_t number = 0;  // 1-based, as an editor shows it
  std::string_view text;
};

std::vector<Line> split_lines(std::string_view content) {
  constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";  // spreadsheet exports often start with one
  if (content.substr(0, kUtf8Bom.size()) == kUtf8Bom) content.remove_prefix(kUtf8Bom.size());
  std::vector<Line> lines;
  std::size_t number = 1;
  for (std::string_view text : split(content, '\n')) {
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    lines.push_back({number++, text});
  }
  // A final newline (or several) is not an empty data row.
  while (!lines.empty() && trim(lines.back().text).empty()) lines.pop_back();
  return lines;
}

std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  require(in.is_open(), path + ": cannot open file (" + std::strerror(errno) + ")");
  std::ostringstream content;
  content << in.rdbuf();
  require(!in.bad(), path + ": read error");
  return content.str();
}

// One '# key: value' line, kept with its line number for messages.
struct MetadataEntry {
  std::string value;
  std::size_t line = 0;
};

class CsvReader {
 public:
  CsvReader(std::string_view content, const std::string& path, const LoadOptions& options)
      : content_(content), path_(path), options_(options) {}

  Trial read() {
    const std::vector<Line> lines = split_lines(content_);
    std::size_t next = read_metadata(lines);
    Trial trial;
    trial.name = path_;
    trial.source_format = "csv";
    // Metadata first: a file without the format line is not ours, whatever its header says.
    apply_metadata(trial);
    require(next < lines.size(), path_ + ": no header line '" + expected_header() + "' after the metadata");
    check_header(lines[next++]);
    for (; next < lines.size(); ++next) read_row(lines[next], trial);
    require(trial.size() >= 2,
            path_ + ": " + std::to_string(trial.size()) + " data rows, at least 2 are needed for a trial");
    validate(trial);
    return trial;
  }

 private:
  std::string at_line(std::size_t number) const { return path_ + ":" + std::to_string(number) + ": "; }

  static std::string expected_header() {
    std::string header;
    for (std::string_view column : kColumns) header += (header.empty() ? "" : ",") + std::string(column);
    return header;
  }

  // Returns the index of the first line after the metadata block (blank lines there are skipped).
  std::size_t read_metadata(const std::vector<Line>& lines) {
    std::size_t i = 0;
    for (; i < lines.size(); ++i) {
      const std::string_view text = trim(lines[i].text);
      if (text.empty()) continue;
      if (text.front() != '#') break;
      const std::string_view body = text.substr(1);
      const std::size_t colon = body.find(':');
      if (colon == std::string_view::npos) continue;  // a free comment, not metadata
      const std::string key(trim(body.substr(0, colon)));
      if (key.empty()) continue;
      const bool known = is_reserved(key);
      const auto [it, inserted] =
          metadata_.emplace(key, MetadataEntry{std::string(trim(body.substr(colon + 1))), lines[i].number});
      require(inserted || !known, at_line(lines[i].number) + "metadata key '" + key +
                                      "' given twice (first on line " + std::to_string(it->second.line) +
                                      ")");
    }
    return i;
  }

  void check_header(const Line& line) {
    const std::vector<std::string_view> cells = split(line.text, ',');
    for (std::size_t c = 0; c < kColumns.size(); ++c) {
      require(c < cells.size(), at_line(line.number) + "header is missing column '" +
                                    std::string(kColumns[c]) + "'; expected exactly '" + expected_header() +
                                    "'");
      require(trim(cells[c]) == kColumns[c], at_line(line.number) + "header column " + std::to_string(c + 1) +
                                                 " is " + quoted(trim(cells[c])) + ", expected '" +
                                                 std::string(kColumns[c]) + "' (header must be exactly '" +
                                                 expected_header() + "')");
    }
    require(cells.size() == kColumns.size(), at_line(line.number) + "header has " +
                                                 std::to_string(cells.size()) +
                                                 " columns, expected exactly '" + expected_header() + "'");
  }

  const MetadataEntry& required_key(const std::string& key) const {
    const auto it = metadata_.find(key);
    require(it != metadata_.end(), path_ + ": missing metadata line '# " + key + ": ...' before the header");
    return it->second;
  }

  double metadata_number(const std::string& key, const MetadataEntry& entry) const {
    const std::optional<double> value = parse_finite(entry.value);
    require(value.has_value(),
            at_line(entry.line) + key + ": " + quoted(entry.value) + " is not a finite number");
    return *value;
  }

  std::vector<double> metadata_times(const std::string& key) const {
    std::vector<double> times;
    const auto it = metadata_.find(key);
    if (it == metadata_.end()) return times;
    std::istringstream words(it->second.value);
    for (std::string word; words >> word;) {
      const std::optional<double> value = parse_finite(word);
      require(value.has_value(), at_line(it->second.line) + key + ": " + quoted(word) +
                                     " is not a finite number (times are space-separated seconds)");
      times.push_back(*value);
    }
    return times;
  }

  void apply_metadata(Trial& trial) const {
    const MetadataEntry& format = required_key("format");
    require(format.value == kFormatValue, at_line(format.line) + "format: " + quoted(format.value) +
                                              " is not '" + std::string(kFormatValue) + "'");

    const MetadataEntry& side = required_key("side");
    const std::optional<Side> parsed_side = parse_side(side.value);
    require(parsed_side.has_value(), at_line(side.line) + "side: " + quoted(side.value) +
                                         " is not 'right-arm-left-leg' or 'left-arm-right-leg'");
    require(*parsed_side == options_.side, at_line(side.line) + "side: the file holds " +
                                               std::string(to_string(*parsed_side)) + " data but " +
                                               std::string(to_string(options_.side)) +
                                               " was asked for; its columns are the other arm and leg");
    trial.side = *parsed_side;

    const MetadataEntry& rate = required_key("rate_hz");
    trial.rate_hz = metadata_number("rate_hz", rate);
    require(trial.rate_hz > 0.0, at_line(rate.line) + "rate_hz: " + rate.value + " must be > 0");

    const auto start = metadata_.find("start_time_s");
    if (start != metadata_.end()) trial.start_time_s = metadata_number("start_time_s", start->second);
    trial.foot_strikes_s = metadata_times("foot_strikes_s");
    trial.foot_offs_s = metadata_times("foot_offs_s");
  }

  void read_row(const Line& line, Trial& trial) const {
    const std::vector<std::string_view> cells = split(line.text, ',');
    require(cells.size() == kColumns.size(),
            at_line(line.number) + "row has " + std::to_string(cells.size()) + " cells, expected " +
                std::to_string(kColumns.size()) + " (one per header column)");
    trial.time_s.push_back(parse_time(line, trim(cells[0]), trial));
    for (std::size_t c = 0; c < kChannelCount; ++c) {
      trial.angles_deg[c].push_back(parse_angle(line, trim(cells[c + 1]), kColumns[c + 1]));
    }
  }

  double parse_angle(const Line& line, std::string_view cell, std::string_view column) const {
    if (cell.empty()) return std::numeric_limits<double>::quiet_NaN();  // the documented gap marker
    const std::optional<double> value = parse_finite(cell);
    require(value.has_value(), at_line(line.number) + "column '" + std::string(column) +
                                   "': " + quoted(cell) +
                                   " is not a finite number (leave the cell empty for a missing sample)");
    return *value;
  }

  // Time is checked here rather than only in validate() so the message can give the line.
  double parse_time(const Line& line, std::string_view cell, const Trial& trial) const {
    const std::string where = at_line(line.number) + "column 'time_s': ";
    const std::optional<double> value = parse_finite(cell);
    require(value.has_value(), where + quoted(cell) + " is not a finite number");
    const double t = *value;
    const std::size_t index = trial.size();
    require(index == 0 || t > trial.time_s.back(), where + quoted(cell) + " does not increase strictly");
    const double period = 1.0 / trial.rate_hz;
    const double expected = static_cast<double>(index) * period;
    // Same tolerance as validate(): a millionth of a period plus float rounding.
    const double tolerance = 1e-6 * period + 8.0 * std::numeric_limits<double>::epsilon() * expected;
    require(std::abs(t - expected) <= tolerance,
            where + quoted(cell) +
                (index == 0 ? " must be 0 (time is trial-relative; start_time_s holds the offset)"
                            : " is off the uniform grid of rate_hz " + format_double(trial.rate_hz) +
                                  " (expected " + format_double(expected) + ")"));
    return t;
  }

  std::string_view content_;
  const std::string& path_;
  const LoadOptions& options_;
  std::map<std::string, MetadataEntry> metadata_;
};

std::string join_times(const std::vector<double>& times) {
  std::string text;
  for (double t : times) text += (text.empty() ? "" : " ") + format_double(t);
  return text;
}

void check_provenance(const std::string& path, const std::string& key, const std::string& value) {
  const std::string where = path + ": provenance key " + quoted(key) + ": ";
  require(!key.empty() && trim(key) == key, where + "must be non-empty without surrounding spaces");
  require(key.find_first_of(":#\r\n") == std::string::npos,
          where + "must not contain ':', '#' or a line break");
  require(!is_reserved(key), where + "is written from the trial itself and cannot be overridden");
  require(value.find_first_of("\r\n") == std::string::npos, where + "value must not contain a line break");
}

}  // namespace

Trial read_canonical_csv(const std::string& path, const LoadOptions& options) {
  return parse_canonical_csv(read_whole_file(path), path, options);
}

Trial parse_canonical_csv(std::string_view text, const std::string& source_name, const LoadOptions& options) {
  return CsvReader(text, source_name, options).read();
}

void write_canonical_csv(const Trial& trial, const std::string& path,
                         const std::vector<std::pair<std::string, std::string>>& provenance) {
  const std::string text = canonical_csv_text(trial, path, provenance);
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  require(file.is_open(), path + ": cannot open for writing (" + std::strerror(errno) + ")");
  file << text;
  file.close();
  require(!file.fail(), path + ": write error (disk full?)");
}

std::string canonical_csv_text(const Trial& trial, const std::string& path,
                               const std::vector<std::pair<std::string, std::string>>& provenance) {
  validate(trial);
  for (const auto& [key, value] : provenance) check_provenance(path, key, value);

  std::ostringstream out;
  out << "# format: " << kFormatValue << '\n'
      << "# side: " << to_string(trial.side) << '\n'
      << "# rate_hz: " << format_double(trial.rate_hz) << '\n'
      << "# start_time_s: " << format_double(trial.start_time_s) << '\n'
      << "# foot_strikes_s: " << join_times(trial.foot_strikes_s) << '\n'
      << "# foot_offs_s: " << join_times(trial.foot_offs_s) << '\n';
  for (const auto& [key, value] : provenance) out << "# " << key << ": " << value << '\n';
  for (std::size_t c = 0; c < kColumns.size(); ++c) out << (c == 0 ? "" : ",") << kColumns[c];
  out << '\n';
  for (std::size_t i = 0; i < trial.size(); ++i) {
    out << format_double(trial.time_s[i]);
    for (const auto& channel : trial.angles_deg) {
      out << ',';
      if (!std::isnan(channel[i])) out << format_double(channel[i]);  // NaN: empty cell
    }
    out << '\n';
  }
  return out.str();
}

}  // namespace rehab::io
