// C3D reader (c3d.org, "The C3D File Format User Guide"): the four Plug-in Gait model angles and the
// driven leg's gait events of one trial; and any named points (read_c3d_points: markers, PiG segments).
//
// Layout: 512-byte blocks. Block 1 is the header (byte 0: first parameter block, byte 1: 0x50). The
// parameter section starts with 4 bytes (byte 3: processor type 84 Intel, 85 DEC, 86 MIPS, which fixes
// the byte order and float format of everything else), then group and parameter records. Frames start at
// block POINT:DATA_START: per frame, POINT:USED points of 4 words (X, Y, Z, residual) followed by the
// analog samples; words are floats when POINT:SCALE < 0, else int16 scaled by POINT:SCALE.
//
// The whole file is read into memory and every access is bounds-checked: a truncated or corrupt file ends
// in an InputError naming the field or byte offset, never in a read past the end.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "rehab/core/error.hpp"
#include "rehab/io/formats.hpp"

namespace rehab::io {

namespace {

constexpr std::size_t kBlockSize = 512;
constexpr std::uint8_t kMagic = 0x50;

enum class Processor { kIntel, kDec, kMips };

std::string upper(std::string_view text) {
  std::string result(text);
  for (char& c : result) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return result;
}

// Trailing blanks and NULs pad every C3D string to its array width.
std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(std::string_view(" \t\0", 3));
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(std::string_view(" \t\0", 3));
  return text.substr(first, last - first + 1);
}

std::string join(const std::vector<std::string>& items, std::string_view separator) {
  std::string text;
  for (const std::string& item : items) text += (text.empty() ? "" : std::string(separator)) + item;
  return text;
}

// Numbers in messages: "-100", "0.01", not std::to_string's "-100.000000".
std::string number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string hex_byte(unsigned value) {
  static constexpr char kDigits[] = "0123456789abcdef";
  return std::string("0x") + kDigits[(value >> 4) & 0xf] + kDigits[value & 0xf];
}

// VAX F_floating, as DEC-era C3D files store it: two little-endian 16-bit words, the first holding sign,
// 8-bit exponent (bias 128) and the top 7 fraction bits; value = 0.1fff... x 2^(exponent - 128).
double dec_to_double(const std::array<std::uint8_t, 4>& b) {
  const std::uint32_t bits = static_cast<std::uint32_t>(b[1]) << 24 | static_cast<std::uint32_t>(b[0]) << 16 |
                             static_cast<std::uint32_t>(b[3]) << 8 | static_cast<std::uint32_t>(b[2]);
  const int exponent = static_cast<int>((bits >> 23) & 0xff);
  if (exponent == 0) return 0.0;  // zero (a set sign bit here is VAX's "reserved operand"; read as 0)
  const double mantissa = 1.0 + static_cast<double>(bits & 0x7fffff) / 8388608.0;
  const double magnitude = std::ldexp(mantissa, exponent - 129);
  return (bits >> 31) != 0 ? -magnitude : magnitude;
}

// The file's bytes with bounds-checked, processor-aware reads. Every failure names the file.
class C3dBytes {
 public:
  C3dBytes(std::string path, std::vector<std::uint8_t> bytes)
      : path_(std::move(path)), bytes_(std::move(bytes)) {}

  [[noreturn]] void fail(const std::string& message) const { throw InputError(path_ + ": " + message); }

  std::size_t size() const { return bytes_.size(); }
  void set_processor(Processor processor) { processor_ = processor; }
  Processor processor() const { return processor_; }

  void need(std::size_t offset, std::size_t count, const std::string& what) const {
    if (offset > bytes_.size() || count > bytes_.size() - offset) {
      fail("truncated file: " + what + " needs bytes " + std::to_string(offset) + ".." +
           std::to_string(offset + count) + " but the file has only " + std::to_string(bytes_.size()) +
           " bytes");
    }
  }

  std::uint8_t u8(std::size_t offset, const std::string& what) const {
    need(offset, 1, what);
    return bytes_[offset];
  }
  std::int8_t i8(std::size_t offset, const std::string& what) const {
    return static_cast<std::int8_t>(u8(offset, what));
  }

  std::uint16_t u16(std::size_t offset, const std::string& what) const {
    need(offset, 2, what);
    const std::uint16_t lo = bytes_[offset];
    const std::uint16_t hi = bytes_[offset + 1];
    return processor_ == Processor::kMips ? static_cast<std::uint16_t>(lo << 8 | hi)
                                          : static_cast<std::uint16_t>(hi << 8 | lo);
  }
  std::int16_t i16(std::size_t offset, const std::string& what) const {
    return static_cast<std::int16_t>(u16(offset, what));
  }

  double real(std::size_t offset, const std::string& what) const {
    need(offset, 4, what);
    std::array<std::uint8_t, 4> b{};
    std::copy_n(bytes_.begin() + static_cast<std::ptrdiff_t>(offset), 4, b.begin());
    if (processor_ == Processor::kDec) return dec_to_double(b);
    const std::uint32_t bits =
        processor_ == Processor::kMips
            ? static_cast<std::uint32_t>(b[0]) << 24 | static_cast<std::uint32_t>(b[1]) << 16 |
                  static_cast<std::uint32_t>(b[2]) << 8 | static_cast<std::uint32_t>(b[3])
            : static_cast<std::uint32_t>(b[3]) << 24 | static_cast<std::uint32_t>(b[2]) << 16 |
                  static_cast<std::uint32_t>(b[1]) << 8 | static_cast<std::uint32_t>(b[0]);
    float value = 0.0f;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }

  std::string chars(std::size_t offset, std::size_t count, const std::string& what) const {
    need(offset, count, what);
    return std::string(bytes_.begin() + static_cast<std::ptrdiff_t>(offset),
                       bytes_.begin() + static_cast<std::ptrdiff_t>(offset + count));
  }

 private:
  std::string path_;
  std::vector<std::uint8_t> bytes_;
  Processor processor_ = Processor::kIntel;
};

// One parameter record; its data stays in the file and is decoded on demand.
struct Parameter {
  std::string name;  // "GROUP:NAME", upper case
  int type = 0;      // -1 char, 1 byte, 2 int16, 4 float
  std::vector<std::size_t> dims;
  std::size_t count = 0;        // product of dims (1 for a scalar)
  std::size_t data_offset = 0;  // byte offset of the first element
};

class ParameterSection {
 public:
  explicit ParameterSection(const C3dBytes& file) : file_(file) {}

  // Parses the records from `offset` up to `end` (the end of the section's blocks). A record's "next"
  // offset is relative to its own position, so each step must move forward: a corrupt offset cannot make
  // the loop revisit a record. Stopping at `end` keeps a last record without a 0 terminator from reading
  // frame data as parameters.
  void parse(std::size_t offset, std::size_t end) {
    std::map<int, std::string> group_names;
    struct Pending {
      int group_id;
      std::string name;
      Parameter parameter;
    };
    std::vector<Pending> pending;
    std::size_t position = offset;
    while (position < end) {
      const std::string at = "parameter record at byte offset " + std::to_string(position);
      const int name_length = std::abs(static_cast<int>(file_.i8(position, at)));  // negative: locked
      const int id = file_.i8(position + 1, at);
      if (name_length == 0 || id == 0) break;  // end of the parameter section
      const std::string name =
          upper(trim(file_.chars(position + 2, static_cast<std::size_t>(name_length), at)));
      const std::size_t next_field = position + 2 + static_cast<std::size_t>(name_length);
      const int next = file_.i16(next_field, at + " ('" + name + "')");
      if (id < 0) {
        group_names.emplace(-id, name);
      } else {
        pending.push_back({id, name, parse_parameter(next_field + 2, name, at)});
      }
      if (next == 0) break;  // the last record
      if (next < 0) {
        file_.fail(at + " ('" + name + "'): offset to the next record is negative (" + std::to_string(next) +
                   ")");
      }
      position = next_field + static_cast<std::size_t>(next);
    }
    for (Pending& p : pending) {
      const auto group = group_names.find(p.group_id);
      const std::string group_name =
          group != group_names.end() ? group->second : "GROUP" + std::to_string(p.group_id);
      p.parameter.name = group_name + ":" + p.name;
      parameters_.emplace(p.parameter.name, std::move(p.parameter));  // a repeated name keeps the first
    }
  }

  const Parameter* find(const std::string& name) const {
    const auto it = parameters_.find(name);
    return it == parameters_.end() ? nullptr : &it->second;
  }

  const Parameter& get(const std::string& name) const {
    const Parameter* parameter = find(name);
    if (parameter == nullptr) file_.fail("missing parameter " + name);
    return *parameter;
  }

  std::vector<double> numbers(const Parameter& p) const {
    if (p.type == -1) file_.fail(p.name + ": expected a number, the parameter holds characters");
    std::vector<double> values;
    values.reserve(p.count);
    for (std::size_t i = 0; i < p.count; ++i) {
      const std::size_t offset = p.data_offset + i * static_cast<std::size_t>(p.type);
      if (p.type == 1) values.push_back(file_.u8(offset, p.name));
      if (p.type == 2) values.push_back(file_.i16(offset, p.name));
      if (p.type == 4) values.push_back(file_.real(offset, p.name));
    }
    return values;
  }

  double scalar(const Parameter& p) const {
    const std::vector<double> values = numbers(p);
    if (values.empty()) file_.fail(p.name + ": parameter has no value (a dimension is 0)");
    return values.front();
  }

  // Counts and block numbers are stored as int16 but mean unsigned (C3D allows up to 65535); a float
  // is accepted too, as some writers use one for POINT:FRAMES beyond 65535.
  double count_value(const Parameter& p) const {
    double value = scalar(p);
    if (p.type == 2 && value < 0) value += 65536.0;
    if (!std::isfinite(value) || value < 0 || value != std::floor(value)) {
      file_.fail(p.name + ": " + number(value) + " is not a whole, non-negative number");
    }
    return value;
  }

  // A character array with dims [width, n, ...] as n trimmed strings (a 1-D array is one string).
  std::vector<std::string> strings(const Parameter& p) const {
    if (p.type != -1) file_.fail(p.name + ": expected characters, the parameter holds numbers");
    const std::size_t width = p.dims.empty() ? 1 : p.dims.front();
    std::vector<std::string> values;
    if (width == 0) return values;
    for (std::size_t i = 0; i < p.count / width; ++i) {
      values.emplace_back(trim(file_.chars(p.data_offset + i * width, width, p.name)));
    }
    return values;
  }

 private:
  Parameter parse_parameter(std::size_t offset, const std::string& name, const std::string& at) const {
    Parameter p;
    const std::string where = at + " ('" + name + "')";
    p.type = file_.i8(offset, where);
    if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
      file_.fail(where + ": data type " + std::to_string(p.type) + " is not -1, 1, 2 or 4");
    }
    const std::size_t dimension_count = file_.u8(offset + 1, where);
    p.count = 1;
    for (std::size_t d = 0; d < dimension_count; ++d) {
      p.dims.push_back(file_.u8(offset + 2 + d, where));
      p.count *= p.dims.back();  // at most 255^7: no overflow in 64 bits
    }
    p.data_offset = offset + 2 + dimension_count;
    file_.need(p.data_offset, p.count * static_cast<std::size_t>(std::abs(p.type)), where + " data");
    return p;
  }

  const C3dBytes& file_;
  std::map<std::string, Parameter> parameters_;
};

// The four model outputs a side needs, in Channel order.
std::array<std::string, kChannelCount> labels_for(Side side) {
  if (side == Side::kRightArmLeftLeg) return {"RShoulderAngles", "RElbowAngles", "LHipAngles", "LKneeAngles"};
  return {"LShoulderAngles", "LElbowAngles", "RHipAngles", "RKneeAngles"};
}

// "SUBJECT:RShoulderAngles  " -> "RSHOULDERANGLES": Nexus prefixes labels with the subject name.
std::string bare_label(std::string_view label) {
  label = trim(label);
  const std::size_t colon = label.rfind(':');
  if (colon != std::string_view::npos) label = trim(label.substr(colon + 1));
  return upper(label);
}

struct Layout {
  std::size_t points = 0;
  std::size_t analog_per_frame = 0;  // analog samples (all channels) stored after the points of a frame
  std::size_t frames = 0;
  std::size_t first_frame = 1;
  std::size_t data_offset = 0;
  double scale = 0.0;  // < 0: float words
  double rate_hz = 0.0;
  std::size_t word_size() const { return scale < 0 ? 4 : 2; }
  std::size_t frame_bytes() const { return (points * 4 + analog_per_frame) * word_size(); }
};

class C3dReader {
 public:
  C3dReader(std::vector<std::uint8_t> bytes, const std::string& path, const LoadOptions& options)
      : path_(path), options_(options), file_(path, std::move(bytes)), parameters_(file_) {}

  static std::vector<std::uint8_t> read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    require(in.is_open(), path + ": cannot open file (" + std::strerror(errno) + ")");
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    require(!in.bad(), path + ": read error");
    return bytes;
  }

  Trial read() {
    read_parameters_and_layout();
    Trial trial;
    trial.name = path_;
    trial.source_format = "c3d";
    trial.side = options_.side;
    trial.rate_hz = layout_.rate_hz;
    // C3D frame 1 is at t = 0 of the capture, so the first stored frame starts (first_frame - 1) periods in.
    trial.start_time_s = static_cast<double>(layout_.first_frame - 1) / layout_.rate_hz;
    for (std::size_t f = 0; f < layout_.frames; ++f)
      trial.time_s.push_back(static_cast<double>(f) / trial.rate_hz);
    read_angles(trial);
    read_events(trial);
    return trial;
  }

  C3dPoints read_points(const std::vector<std::string>& wanted) {
    read_parameters_and_layout();
    const std::vector<std::string> labels = point_labels();
    C3dPoints points;
    points.rate_hz = layout_.rate_hz;
    points.frames = layout_.frames;
    for (const std::string& label : wanted) {
      const bool present = std::any_of(labels.begin(), labels.end(),
                                       [&](const std::string& l) { return bare_label(l) == upper(label); });
      if (!present)
        file_.fail("POINT:LABELS has no '" + label + "'; the file's points are " + join(labels, ", "));
      const std::size_t point = find_point(labels, label);
      std::vector<Eigen::Vector3d>& series = points.xyz[label];
      series.reserve(layout_.frames);
      for (std::size_t f = 0; f < layout_.frames; ++f) series.push_back(read_xyz(point, f, label));
    }
    return points;
  }

 private:
  void read_parameters_and_layout() {
    const std::size_t parameter_offset = read_header_and_processor();
    // Byte 2 of the section counts its 512-byte blocks; 0 (some writers) means "up to the end of the file".
    const std::size_t blocks = file_.u8(parameter_offset + 2, "parameter section header");
    parameters_.parse(parameter_offset + 4,
                      blocks > 0 ? parameter_offset + blocks * kBlockSize : file_.size());
    read_layout();
  }

  // Returns the byte offset of the parameter section; sets the processor for all later reads.
  std::size_t read_header_and_processor() {
    file_.need(0, kBlockSize, "the 512-byte header");
    const std::uint8_t magic = file_.u8(1, "header");
    if (magic != kMagic) {
      file_.fail("header byte 1 is " + hex_byte(magic) + ", expected 0x50: not a C3D file");
    }
    const std::size_t parameter_block = file_.u8(0, "header");
    if (parameter_block < 2) {
      file_.fail("header byte 0: parameter block " + std::to_string(parameter_block) +
                 " is out of range (block 1 is the header itself)");
    }
    const std::size_t offset = (parameter_block - 1) * kBlockSize;
    const std::string section = "parameter section (block " + std::to_string(parameter_block) +
                                " from header byte 0, byte offset " + std::to_string(offset) + ")";
    file_.need(offset, 4, section + " header");
    const std::uint8_t processor = file_.u8(offset + 3, section);
    switch (processor) {
      case 84:
        file_.set_processor(Processor::kIntel);
        break;
      case 85:
        file_.set_processor(Processor::kDec);
        break;
      case 86:
        file_.set_processor(Processor::kMips);
        break;
      default:
        file_.fail(
            section + ": processor type " + std::to_string(processor) + " at byte offset " +
            std::to_string(offset + 3) +
            " is not 84 (Intel), 85 (DEC) or 86 (MIPS); is the parameter block in header byte 0 right?");
    }
    return offset;
  }

  // Header words are 16-bit, 1-based as in the C3D guide.
  std::uint16_t header_word(std::size_t word) const { return file_.u16(2 * (word - 1), "header"); }
  double header_float(std::size_t word) const { return file_.real(2 * (word - 1), "header"); }

  // A parameter if present, the header's copy otherwise (the header is always there).
  double count_or_header(const std::string& name, double header_value) const {
    const Parameter* p = parameters_.find(name);
    return p != nullptr ? parameters_.count_value(*p) : header_value;
  }

  void read_layout() {
    layout_.rate_hz = parameters_.scalar(parameters_.get("POINT:RATE"));
    if (!std::isfinite(layout_.rate_hz) || layout_.rate_hz <= 0) {
      file_.fail("POINT:RATE: " + number(layout_.rate_hz) + " is not a positive frame rate");
    }
    read_scale();
    layout_.points = static_cast<std::size_t>(count_or_header("POINT:USED", header_word(2)));
    if (layout_.points != header_word(2)) {
      file_.fail("POINT:USED = " + std::to_string(layout_.points) + " but header word 2 says " +
                 std::to_string(header_word(2)) + " points: the frame layout is ambiguous");
    }
    if (layout_.points == 0) file_.fail("POINT:USED is 0: the file holds no points");
    read_first_frame_and_count();
    read_analog_layout();
    const std::size_t data_block =
        static_cast<std::size_t>(count_or_header("POINT:DATA_START", header_word(9)));
    if (data_block < 2)
      file_.fail("POINT:DATA_START: block " + std::to_string(data_block) + " is out of range");
    layout_.data_offset = (data_block - 1) * kBlockSize;
    check_data_size();
  }

  void read_scale() {
    const Parameter* p = parameters_.find("POINT:SCALE");
    if (p != nullptr && p->type != 4) {
      file_.fail("POINT:SCALE: must be a float (type 4), the parameter has type " + std::to_string(p->type));
    }
    layout_.scale = p != nullptr ? parameters_.scalar(*p) : header_float(7);
    if (!std::isfinite(layout_.scale) || layout_.scale == 0.0) {
      file_.fail(std::string(p != nullptr ? "POINT:SCALE" : "header words 7-8 (scale)") + ": " +
                 number(layout_.scale) + " is not a valid scale (non-zero, negative for float data)");
    }
  }

  void read_first_frame_and_count() {
    layout_.first_frame = header_word(4);
    // The header word saturates at 65535 in long captures; Vicon then keeps the 32-bit first frame in
    // TRIAL:ACTUAL_START_FIELD (low word, high word). Otherwise the header is the authority.
    const Parameter* start = parameters_.find("TRIAL:ACTUAL_START_FIELD");
    if (layout_.first_frame == 65535 && start != nullptr && start->type == 2) {
      const std::vector<double> words = parameters_.numbers(*start);
      if (words.size() >= 2) {
        const auto low = static_cast<std::uint16_t>(static_cast<std::int16_t>(words[0]));
        const auto high = static_cast<std::uint16_t>(static_cast<std::int16_t>(words[1]));
        layout_.first_frame = static_cast<std::size_t>(high) << 16 | low;
      }
    }
    if (layout_.first_frame == 0) file_.fail("first frame is 0; C3D frames are numbered from 1");
    const double header_frames =
        header_word(5) >= header_word(4) ? static_cast<double>(header_word(5) - header_word(4) + 1) : 0.0;
    const double frames = count_or_header("POINT:FRAMES", header_frames);
    if (frames == 0) file_.fail("POINT:FRAMES: the file holds 0 frames");
    // Bounded by the file size before conversion, so a corrupt float cannot overflow size_t.
    if (frames > static_cast<double>(file_.size())) {
      file_.fail("POINT:FRAMES: " + number(frames) + " frames cannot fit in a file of " +
                 std::to_string(file_.size()) + " bytes");
    }
    layout_.frames = static_cast<std::size_t>(frames);
  }

  void read_analog_layout() {
    const Parameter* used = parameters_.find("ANALOG:USED");
    const std::size_t channels =
        used != nullptr ? static_cast<std::size_t>(parameters_.count_value(*used)) : 0;
    if (used == nullptr || channels == 0) {
      layout_.analog_per_frame = header_word(3);  // 0 for a file without analog data
      return;
    }
    const double analog_rate = parameters_.scalar(parameters_.get("ANALOG:RATE"));
    const double ratio = analog_rate / layout_.rate_hz;
    if (!std::isfinite(ratio) || ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6) {
      file_.fail("ANALOG:RATE: " + number(analog_rate) + " Hz is not a whole multiple of POINT:RATE " +
                 number(layout_.rate_hz) + " Hz");
    }
    layout_.analog_per_frame = channels * static_cast<std::size_t>(std::round(ratio));
    if (layout_.analog_per_frame != header_word(3)) {
      file_.fail("ANALOG:USED x ANALOG:RATE / POINT:RATE = " + std::to_string(layout_.analog_per_frame) +
                 " analog samples per frame, but header word 3 says " + std::to_string(header_word(3)));
    }
  }

  void check_data_size() const {
    const std::size_t frame_bytes = layout_.frame_bytes();
    // frames <= file size and frame_bytes < 2^21, so the product fits in 64 bits.
    const std::size_t needed = layout_.frames * frame_bytes;
    if (layout_.data_offset > file_.size() || needed > file_.size() - layout_.data_offset) {
      file_.fail("truncated file: the data section at byte offset " + std::to_string(layout_.data_offset) +
                 " needs " + std::to_string(layout_.frames) + " frames x " + std::to_string(frame_bytes) +
                 " bytes = " + std::to_string(needed) + " bytes, but the file has only " +
                 std::to_string(file_.size() > layout_.data_offset ? file_.size() - layout_.data_offset : 0) +
                 " bytes there");
    }
  }

  std::vector<std::string> point_labels() const {
    std::vector<std::string> labels = parameters_.strings(parameters_.get("POINT:LABELS"));
    // More than 255 labels continue in POINT:LABELS2, LABELS3, ... (one array dimension is a byte).
    for (int n = 2;; ++n) {
      const Parameter* more = parameters_.find("POINT:LABELS" + std::to_string(n));
      if (more == nullptr) break;
      const std::vector<std::string> extra = parameters_.strings(*more);
      labels.insert(labels.end(), extra.begin(), extra.end());
    }
    if (labels.size() > layout_.points) labels.resize(layout_.points);
    return labels;
  }

  std::size_t find_point(const std::vector<std::string>& labels, const std::string& wanted) const {
    std::vector<std::size_t> matches;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (bare_label(labels[i]) == upper(wanted)) matches.push_back(i);
    }
    if (matches.size() > 1) {
      file_.fail("POINT:LABELS: '" + wanted + "' appears " + std::to_string(matches.size()) + " times ('" +
                 labels[matches[0]] + "', '" + labels[matches[1]] + "'): more than one subject?");
    }
    if (matches.empty()) file_.fail(missing_label_message(labels, wanted));
    return matches.front();
  }

  std::string missing_label_message(const std::vector<std::string>& labels, const std::string& wanted) const {
    // "Similar": any model angle, or anything naming the same joint ("RShoulderAnglz", "R_Shoulder").
    std::string joint = upper(wanted).substr(1);
    joint = joint.substr(0, joint.find("ANGLES"));
    std::vector<std::string> similar;
    for (const std::string& label : labels) {
      const std::string bare = bare_label(label);
      if (bare.find("ANGLES") != std::string::npos || bare.find(joint) != std::string::npos) {
        similar.push_back(label);
      }
    }
    const auto wanted_labels = labels_for(options_.side);
    std::string message = "POINT:LABELS has no '" + wanted + "' (side " +
                          std::string(to_string(options_.side)) + " needs the Plug-in Gait outputs " +
                          join(std::vector<std::string>(wanted_labels.begin(), wanted_labels.end()), ", ") +
                          "); ";
    if (similar.empty()) {
      std::vector<std::string> first(
          labels.begin(),
          labels.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(labels.size(), 12)));
      return message + "no label contains 'Angles' or '" + wanted.substr(1, joint.size()) +
             "', so the model outputs were not exported. Labels: " + join(first, ", ") +
             (labels.size() > first.size() ? ", ..." : "");
    }
    return message + "labels containing 'Angles' or '" + wanted.substr(1, joint.size()) +
           "': " + join(similar, ", ");
  }

  // X (flexion) of each needed point; a negative residual word marks a gap.
  void read_angles(Trial& trial) const {
    const std::vector<std::string> labels = point_labels();
    const auto wanted = labels_for(options_.side);
    const double unit_factor = angle_unit_factor();
    for (std::size_t c = 0; c < kChannelCount; ++c) {
      const std::size_t point = find_point(labels, wanted[c]);
      std::vector<double>& values = trial.angles_deg[c];
      values.reserve(layout_.frames);
      for (std::size_t f = 0; f < layout_.frames; ++f)
        values.push_back(unit_factor * read_x(point, f, wanted[c]));
    }
  }

  double read_x(std::size_t point, std::size_t frame, const std::string& label) const {
    return read_axis(point, frame, label, 0);
  }

  // X, Y, Z of one point in one frame; all NaN where the residual word marks a gap.
  Eigen::Vector3d read_xyz(std::size_t point, std::size_t frame, const std::string& label) const {
    return {read_axis(point, frame, label, 0), read_axis(point, frame, label, 1),
            read_axis(point, frame, label, 2)};
  }

  // One coordinate (0 X, 1 Y, 2 Z) of a point in a frame; NaN where the residual word marks a gap.
  double read_axis(std::size_t point, std::size_t frame, const std::string& label, std::size_t axis) const {
    const std::size_t word = layout_.word_size();
    const std::size_t offset = layout_.data_offset + frame * layout_.frame_bytes() + point * 4 * word;
    const std::string what = label + " frame " + std::to_string(layout_.first_frame + frame);
    if (word == 4) {
      if (file_.real(offset + 12, what) < 0) return std::numeric_limits<double>::quiet_NaN();
      const std::size_t at = offset + 4 * axis;
      const double value = file_.real(at, what);
      if (!std::isfinite(value)) {
        file_.fail(what + ": " + "XYZ"[axis] + " at byte offset " + std::to_string(at) + " is not finite");
      }
      return value;
    }
    if (file_.i16(offset + 6, what) < 0) return std::numeric_limits<double>::quiet_NaN();
    return file_.i16(offset + 2 * axis, what) * layout_.scale;
  }

  double angle_unit_factor() const {
    const Parameter* units = parameters_.find("POINT:ANGLE_UNITS");
    if (units == nullptr || units->type != -1) return 1.0;
    const std::vector<std::string> values = parameters_.strings(*units);
    const std::string unit = values.empty() ? "" : upper(values.front());
    if (unit.empty() || unit == "DEG" || unit == "DEGREES") return 1.0;
    if (unit == "RAD" || unit == "RADIANS") return 180.0 / 3.14159265358979323846;
    file_.fail("POINT:ANGLE_UNITS: '" + values.front() + "' is neither 'deg' nor 'rad'");
  }

  void read_events(Trial& trial) const {
    const Parameter* used = parameters_.find("EVENT:USED");
    if (used == nullptr) return;  // no EVENT group: a trial without gait events
    const std::size_t count = static_cast<std::size_t>(parameters_.count_value(*used));
    if (count == 0) return;
    const std::vector<std::string> labels = parameters_.strings(parameters_.get("EVENT:LABELS"));
    const std::vector<std::string> contexts = parameters_.strings(parameters_.get("EVENT:CONTEXTS"));
    // TIMES is (minutes, seconds) pairs; some writers store it as [2, n], others flat as [2n].
    const std::vector<double> times = parameters_.numbers(parameters_.get("EVENT:TIMES"));
    if (labels.size() < count || contexts.size() < count || times.size() < 2 * count) {
      file_.fail("EVENT:USED = " + std::to_string(count) + " but EVENT:LABELS has " +
                 std::to_string(labels.size()) + ", EVENT:CONTEXTS " + std::to_string(contexts.size()) +
                 " and EVENT:TIMES " + std::to_string(times.size()) + " values (2 per event)");
    }
    const std::string leg = options_.side == Side::kRightArmLeftLeg ? "LEFT" : "RIGHT";
    const double duration = static_cast<double>(layout_.frames - 1) / layout_.rate_hz;
    constexpr double kSlack = 1e-6;  // event times are floats: 2.02 is stored as 2.0199999809
    for (std::size_t e = 0; e < count; ++e) {
      const std::string label = upper(labels[e]);
      if (upper(contexts[e]) != leg || (label != "FOOT STRIKE" && label != "FOOT OFF")) continue;
      const double t = 60.0 * times[2 * e] + times[2 * e + 1] - trial.start_time_s;
      if (!std::isfinite(t))
        file_.fail("EVENT:TIMES: event " + std::to_string(e + 1) + " time is not finite");
      // Events outside the stored frames belong to the uncropped capture; they are not in this trial.
      if (t < -kSlack || t > duration + kSlack) continue;
      (label == "FOOT STRIKE" ? trial.foot_strikes_s : trial.foot_offs_s)
          .push_back(std::clamp(t, 0.0, duration));
    }
    std::sort(trial.foot_strikes_s.begin(), trial.foot_strikes_s.end());
    std::sort(trial.foot_offs_s.begin(), trial.foot_offs_s.end());
  }

  const std::string& path_;
  const LoadOptions& options_;
  C3dBytes file_;
  ParameterSection parameters_;
  Layout layout_;
};

}  // namespace

Trial read_c3d(const std::string& path, const LoadOptions& options) {
  return C3dReader(C3dReader::read_bytes(path), path, options).read();
}

Trial parse_c3d(std::string_view bytes, const std::string& source_name, const LoadOptions& options) {
  return C3dReader(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), source_name, options).read();
}

C3dPoints read_c3d_points(const std::string& path, const std::vector<std::string>& labels) {
  const LoadOptions options;
  return C3dReader(C3dReader::read_bytes(path), path, options).read_points(labels);
}

}  // namespace rehab::io
