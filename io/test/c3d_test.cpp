// C3D reader tests on the real Plug-in Gait files in data/, on synthetic files in the three processor
// formats, and on corrupt variants of a real file.
//
// Reference numbers marked "python" were read once by hand with an independent struct-based reader
// (python3, `struct.unpack('<4f', ...)` at DATA_START + frame * frame_bytes + point * 16), not with this
// code; ranges and event times are from the SOURCE.md tables beside the data.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "../../core/test/temp_dir.hpp"
#include "c3d_records.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/formats.hpp"
#include "rehab/io/load.hpp"

namespace rehab::io {
namespace {

using Bytes = std::vector<std::uint8_t>;
using test::data_offset;
using test::record_offset;

const std::string kDataDir = REHAB_DATA_DIR;
const std::string kFull = kDataDir + "/btkdata-pig/PiG_Motion-FlatFoot-Full.c3d";
const std::string kHole = kDataDir + "/btkdata-pig/PiG_Motion-FlatFoot-Hole.c3d";
const std::string kOne = kDataDir + "/btkdata-pig/PiG_Motion-FlatFoot-One.c3d";
const std::string kGap = kDataDir + "/biomechzoo-samplestudy/raw/Straight/HC031A06.c3d";
const std::string kFiveStrikes = kDataDir + "/biomechzoo-samplestudy/raw/Straight/HC040A14.c3d";

LoadOptions side_options(Side side) {
  LoadOptions options;
  options.side = side;
  return options;
}

Bytes read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string write_temp(const std::string& name, const Bytes& bytes) {
  const std::string path = (std::filesystem::path(rehab::test::process_temp_dir()) / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path;
}

// The InputError message of read_c3d, or "" if it read the file. Any other exception fails the test.
std::string read_error(const std::string& path, Side side = Side::kRightArmLeftLeg) {
  try {
    read_c3d(path, side_options(side));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::size_t nan_count(const std::vector<double>& values) {
  return static_cast<std::size_t>(
      std::count_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }));
}

std::pair<double, double> finite_range(const std::vector<double>& values) {
  double low = INFINITY;
  double high = -INFINITY;
  for (double v : values) {
    if (std::isnan(v)) continue;
    low = std::min(low, v);
    high = std::max(high, v);
  }
  return {low, high};
}

// ---------------------------------------------------------------------------------------------------
// Real files

TEST(C3dRealFiles, FullTrialShapeAndTiming) {
  const Trial t = read_c3d(kFull, {});
  EXPECT_EQ(t.name, kFull);
  EXPECT_EQ(t.source_format, "c3d");
  EXPECT_EQ(t.side, Side::kRightArmLeftLeg);
  EXPECT_EQ(t.size(), 315u);  // SOURCE.md: 315 frames, first frame 148
  EXPECT_EQ(t.rate_hz, 100.0);
  EXPECT_NEAR(t.start_time_s, 1.47, 1e-12);  // (148 - 1) / 100
  EXPECT_NEAR(t.duration_s(), 3.14, 1e-12);
  EXPECT_NO_THROW(validate(t));
}

TEST(C3dRealFiles, FullTrialLeftFootEventsAreTrialRelative) {
  const Trial t = read_c3d(kFull, {});
  // SOURCE.md left foot strikes 2.02, 3.05, 4.05 s of the capture, minus the start 1.47 s. The file stores
  // them unsorted (3.05, 2.02, 4.05) as float32 seconds, hence the tolerance.
  ASSERT_EQ(t.foot_strikes_s.size(), 3u);
  EXPECT_NEAR(t.foot_strikes_s[0], 2.02 - 1.47, 1e-6);
  EXPECT_NEAR(t.foot_strikes_s[1], 3.05 - 1.47, 1e-6);
  EXPECT_NEAR(t.foot_strikes_s[2], 4.05 - 1.47, 1e-6);
  // Left foot offs in EVENT:TIMES (python): 2.65, 3.66 s.
  ASSERT_EQ(t.foot_offs_s.size(), 2u);
  EXPECT_NEAR(t.foot_offs_s[0], 2.65 - 1.47, 1e-6);
  EXPECT_NEAR(t.foot_offs_s[1], 3.66 - 1.47, 1e-6);
}

TEST(C3dRealFiles, FullTrialAngleValues) {
  const Trial t = read_c3d(kFull, {});
  // python: X of each point at frames 0, 100, 314 (float32 in the file).
  EXPECT_NEAR(t.angle(Channel::kShoulder)[0], -23.8822842, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kShoulder)[100], -19.5789795, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kShoulder)[314], -18.1191311, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kElbow)[0], 47.300396, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kElbow)[314], 36.6286774, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kHip)[100], -15.2876329, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kKnee)[0], 7.34708929, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kKnee)[314], 17.202198, 1e-6);
}

TEST(C3dRealFiles, FullTrialRangesMatchSourceTable) {
  const Trial t = read_c3d(kFull, {});
  // SOURCE.md (rounded to whole degrees): RShoulder -32..+20, RElbow 36..54, LHip -20..+21, LKnee -3..+56.
  const std::pair<double, double> table[] = {{-32, 20}, {36, 54}, {-20, 21}, {-3, 56}};
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const auto [low, high] = finite_range(t.angles_deg[c]);
    EXPECT_NEAR(low, table[c].first, 1.0) << kChannelNames[c];
    EXPECT_NEAR(high, table[c].second, 1.0) << kChannelNames[c];
    EXPECT_EQ(nan_count(t.angles_deg[c]), 0u) << kChannelNames[c];  // SOURCE.md: no gaps
  }
}

TEST(C3dRealFiles, LeftArmRightLegReadsMirrorLabels) {
  const Trial t = read_c3d(kFull, side_options(Side::kLeftArmRightLeg));
  EXPECT_EQ(t.side, Side::kLeftArmRightLeg);
  // python: LShoulderAngles and RKneeAngles X at frame 0 and 100.
  EXPECT_NEAR(t.angle(Channel::kShoulder)[0], 19.9080162, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kShoulder)[100], 10.9259367, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kKnee)[0], -3.18872881, 1e-6);
  EXPECT_NEAR(t.angle(Channel::kKnee)[100], -2.53476191, 1e-6);
  // SOURCE.md right foot strikes 1.53, 2.54, 3.57, 4.59 s.
  ASSERT_EQ(t.foot_strikes_s.size(), 4u);
  EXPECT_NEAR(t.foot_strikes_s[0], 1.53 - 1.47, 1e-6);
  EXPECT_NEAR(t.foot_strikes_s[3], 4.59 - 1.47, 1e-6);
}

TEST(C3dRealFiles, OtherPigTrials) {
  const Trial hole = read_c3d(kHole, {});
  EXPECT_EQ(hole.size(), 320u);  // SOURCE.md: 320 (143)
  EXPECT_NEAR(hole.start_time_s, 1.42, 1e-12);
  ASSERT_EQ(hole.foot_strikes_s.size(), 3u);  // 2.14, 3.37, 4.61 s; 4.61 is the last frame exactly
  EXPECT_NEAR(hole.foot_strikes_s[0], 2.14 - 1.42, 1e-6);
  EXPECT_NEAR(hole.foot_strikes_s[2], 4.61 - 1.42, 1e-6);

  const Trial one = read_c3d(kOne, {});
  EXPECT_EQ(one.size(), 255u);  // SOURCE.md: 255 (342)
  EXPECT_NEAR(one.start_time_s, 3.41, 1e-12);
  ASSERT_EQ(one.foot_strikes_s.size(), 3u);  // 3.43, 4.72, 5.95 s
  EXPECT_NEAR(one.foot_strikes_s[0], 3.43 - 3.41, 1e-6);
  EXPECT_NEAR(one.foot_strikes_s[2], 5.95 - 3.41, 1e-6);
}

TEST(C3dRealFiles, GapBecomesNaN) {
  const Trial t = read_c3d(kGap, {});
  EXPECT_EQ(t.size(), 297u);  // SOURCE.md: 297 (115)
  EXPECT_NEAR(t.start_time_s, 1.14, 1e-12);
  // SOURCE.md: RShoulderAngles/RElbowAngles missing for 22 frames. python: frames 275..296, the end.
  EXPECT_EQ(nan_count(t.angle(Channel::kShoulder)), 22u);
  EXPECT_EQ(nan_count(t.angle(Channel::kElbow)), 22u);
  EXPECT_EQ(nan_count(t.angle(Channel::kHip)), 0u);
  EXPECT_EQ(nan_count(t.angle(Channel::kKnee)), 0u);
  EXPECT_FALSE(std::isnan(t.angle(Channel::kShoulder)[274]));
  EXPECT_TRUE(std::isnan(t.angle(Channel::kShoulder)[275]));
  EXPECT_TRUE(std::isnan(t.angle(Channel::kElbow)[296]));
  EXPECT_NEAR(t.angle(Channel::kShoulder)[100], -16.9567356, 1e-6);  // python
  EXPECT_NEAR(t.angle(Channel::kKnee)[100], 8.88798237, 1e-6);       // python
  // SOURCE.md range -30..-16 / 40..53 / -5..49 / 1..69
  const std::pair<double, double> table[] = {{-30, -16}, {40, 53}, {-5, 49}, {1, 69}};
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const auto [low, high] = finite_range(t.angles_deg[c]);
    EXPECT_NEAR(low, table[c].first, 1.0) << kChannelNames[c];
    EXPECT_NEAR(high, table[c].second, 1.0) << kChannelNames[c];
  }
  // EVENT:USED is 0 in this file.
  EXPECT_TRUE(t.foot_strikes_s.empty());
  EXPECT_TRUE(t.foot_offs_s.empty());
  // Labels here continue in POINT:LABELS2 (290 points); the angles are in the first 255.
}

TEST(C3dPoints, ReadsNamedPointsWithGapsAsNaN) {
  const C3dPoints p = read_c3d_points(kGap, {"RShoulderAngles", "LKneeAngles", "LKNE"});
  EXPECT_EQ(p.rate_hz, 100.0);
  ASSERT_EQ(p.frames, 297u);
  ASSERT_EQ(p.xyz.at("LKNE").size(), 297u);
  // The X component is what read_c3d gives as the angle, and a gap is NaN in all three.
  const Trial t = read_c3d(kGap, {});
  EXPECT_EQ(p.xyz.at("LKneeAngles")[100].x(), t.angle(Channel::kKnee)[100]);
  EXPECT_TRUE(p.xyz.at("RShoulderAngles")[274].allFinite());
  EXPECT_TRUE(p.xyz.at("RShoulderAngles")[275].array().isNaN().all());
  EXPECT_TRUE(p.xyz.at("LKNE")[150].allFinite());
  EXPECT_GT(p.xyz.at("LKNE")[150].norm(), 100.0);  // millimetres, somewhere in the lab
}

TEST(C3dPoints, MissingLabelNamesTheFileAndListsItsPoints) {
  try {
    read_c3d_points(kFull, {"PELO", "NOSUCH"});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(kFull), std::string::npos) << message;
    EXPECT_NE(message.find("POINT:LABELS has no 'NOSUCH'"), std::string::npos) << message;
    EXPECT_NE(message.find("LFEO"), std::string::npos) << message;
  }
}

TEST(C3dRealFiles, EventsOutsideTheCroppedFramesAreDropped) {
  const Trial t = read_c3d(kFiveStrikes, {});
  EXPECT_EQ(t.size(), 193u);  // SOURCE.md: 193 (207), 2.06 .. 3.98 s of the capture
  EXPECT_NEAR(t.start_time_s, 2.06, 1e-12);
  // SOURCE.md left foot strikes 1.47, 2.25, 3.01, 3.79, 4.63 s: only the middle three lie in the frames.
  ASSERT_EQ(t.foot_strikes_s.size(), 3u);
  EXPECT_NEAR(t.foot_strikes_s[0], 2.25 - 2.06, 1e-6);
  EXPECT_NEAR(t.foot_strikes_s[1], 3.01 - 2.06, 1e-6);
  EXPECT_NEAR(t.foot_strikes_s[2], 3.79 - 2.06, 1e-6);
  for (double t_s : t.foot_offs_s) {
    EXPECT_GE(t_s, 0.0);
    EXPECT_LE(t_s, t.duration_s());
  }
  EXPECT_NEAR(t.angle(Channel::kKnee)[0], 68.2148209, 1e-6);  // python
}

TEST(C3dRealFiles, LoadTrialDispatchesAndKeeps100Hz) {
  const Trial t = load_trial(kFull, {});
  EXPECT_EQ(t.size(), 315u);
  EXPECT_EQ(t.source_format, "c3d");
  LoadOptions options;
  options.rate_hz = 50.0;
  const Trial half = load_trial(kFull, options);
  EXPECT_EQ(half.size(), 158u);  // 0 .. 3.14 s at 50 Hz
  EXPECT_EQ(half.angle(Channel::kKnee)[1], t.angle(Channel::kKnee)[2]);
}

// ---------------------------------------------------------------------------------------------------
// Synthetic files: the processor formats, int16 data, subject prefixes and LABELS2 that the real files
// do not exercise.

enum class Cpu : std::uint8_t { kIntel = 84, kDec = 85, kMips = 86 };

class C3dWriter {
 public:
  Cpu cpu = Cpu::kIntel;
  bool float_data = true;
  double int_scale = 0.01;  // used when !float_data
  double rate_hz = 100.0;
  std::uint16_t first_frame = 11;
  std::size_t frames = 20;
  std::size_t analog_channels = 3;
  std::size_t analog_ratio = 2;
  std::vector<std::string> labels = {"Pat:RShoulderAngles", "Pat:RElbowAngles", "Pat:LHipAngles",
                                     "Pat:LKneeAngles", "Pat:LShoulderAngles"};
  struct Event {
    std::string label, context;
    double seconds;
  };
  std::vector<Event> events;
  std::set<std::pair<std::size_t, std::size_t>> gaps;  // (point, frame)

  // X of point p at frame f; chosen exactly representable in int16 * 0.01 and in float32.
  static double x_value(std::size_t p, std::size_t f) {
    return static_cast<double>(p) * 10.0 - 5.0 + static_cast<double>(f) * 0.25;
  }

  Bytes build() const {
    Bytes params = {0x01, 0x50, 0, static_cast<std::uint8_t>(cpu)};
    group(params, 1, "POINT");
    parameter_numbers(params, 1, "USED", 2, {}, {static_cast<double>(labels.size())});
    parameter_numbers(params, 1, "FRAMES", 2, {}, {static_cast<double>(frames)});
    parameter_numbers(params, 1, "SCALE", 4, {}, {scale()});
    parameter_numbers(params, 1, "RATE", 4, {}, {rate_hz});
    const std::size_t data_start_field = params.size();
    parameter_numbers(params, 1, "DATA_START", 2, {}, {0});  // patched below
    for (std::size_t first = 0, n = 1; first < labels.size(); first += 255, ++n) {
      const std::vector<std::string> chunk(
          labels.begin() + static_cast<std::ptrdiff_t>(first),
          labels.begin() + static_cast<std::ptrdiff_t>(std::min(first + 255, labels.size())));
      parameter_strings(params, 1, n == 1 ? "LABELS" : "LABELS" + std::to_string(n), chunk);
    }
    group(params, 2, "ANALOG");
    parameter_numbers(params, 2, "USED", 2, {}, {static_cast<double>(analog_channels)});
    parameter_numbers(params, 2, "RATE", 4, {}, {rate_hz * static_cast<double>(analog_ratio)});
    group(params, 3, "EVENT");
    parameter_numbers(params, 3, "USED", 2, {}, {static_cast<double>(events.size())});
    std::vector<std::string> event_labels, contexts;
    std::vector<double> times;
    for (const Event& e : events) {
      event_labels.push_back(e.label);
      contexts.push_back(e.context);
      times.push_back(std::floor(e.seconds / 60.0));
      times.push_back(e.seconds - 60.0 * std::floor(e.seconds / 60.0));
    }
    parameter_strings(params, 3, "LABELS", event_labels);
    parameter_strings(params, 3, "CONTEXTS", contexts);
    parameter_numbers(params, 3, "TIMES", 4, {2, static_cast<std::uint8_t>(events.size())}, times);

    const std::size_t parameter_blocks = (params.size() + 511) / 512;
    params[2] = static_cast<std::uint8_t>(parameter_blocks);
    const std::uint16_t data_block = static_cast<std::uint16_t>(2 + parameter_blocks);
    put_u16_at(params, data_start_field + 2 + 10 + 2 + 2, data_block);
    params.resize(parameter_blocks * 512, 0);

    // Sized up front: GCC 12 warns falsely (-Warray-bounds) on inserting into a freshly built vector.
    Bytes file(512 + params.size(), 0);
    std::copy(params.begin(), params.end(), file.begin() + 512);
    file[0] = 2;
    file[1] = 0x50;
    put_u16_at(file, 2, static_cast<std::uint16_t>(labels.size()));
    put_u16_at(file, 4, static_cast<std::uint16_t>(analog_channels * analog_ratio));
    put_u16_at(file, 6, first_frame);
    put_u16_at(file, 8, static_cast<std::uint16_t>(first_frame + frames - 1));
    put_real_at(file, 12, scale());
    put_u16_at(file, 16, data_block);
    put_u16_at(file, 18, static_cast<std::uint16_t>(analog_ratio));
    put_real_at(file, 20, rate_hz);
    for (std::size_t f = 0; f < frames; ++f) {
      for (std::size_t p = 0; p < labels.size(); ++p) {
        const bool gap = gaps.count({p, f}) != 0;
        const double x = x_value(p, f);
        put_word(file, x);
        put_word(file, x + 1.0);
        put_word(file, x + 2.0);
        put_residual(file, gap);
      }
      for (std::size_t a = 0; a < analog_channels * analog_ratio; ++a) put_word(file, 123.0);
    }
    file.resize((file.size() + 511) / 512 * 512, 0);
    return file;
  }

 private:
  double scale() const { return float_data ? -0.01 : int_scale; }

  void put_u16_at(Bytes& bytes, std::size_t offset, std::uint16_t value) const {
    const std::uint8_t lo = value & 0xff;
    const std::uint8_t hi = value >> 8;
    bytes[offset] = cpu == Cpu::kMips ? hi : lo;
    bytes[offset + 1] = cpu == Cpu::kMips ? lo : hi;
  }
  void put_u16(Bytes& bytes, std::uint16_t value) const {
    bytes.resize(bytes.size() + 2);
    put_u16_at(bytes, bytes.size() - 2, value);
  }
  // DEC (VAX F) is the IEEE bit pattern of 4x the value with its two 16-bit halves swapped.
  void put_real_at(Bytes& bytes, std::size_t offset, double value) const {
    const float f = static_cast<float>(cpu == Cpu::kDec ? value * 4.0 : value);
    std::uint32_t bits = 0;
    std::memcpy(&bits, &f, 4);
    std::uint8_t out[4];
    if (cpu == Cpu::kIntel) {
      for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(bits >> (8 * i));
    } else if (cpu == Cpu::kMips) {
      for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(bits >> (24 - 8 * i));
    } else {
      out[0] = static_cast<std::uint8_t>(bits >> 16);
      out[1] = static_cast<std::uint8_t>(bits >> 24);
      out[2] = static_cast<std::uint8_t>(bits);
      out[3] = static_cast<std::uint8_t>(bits >> 8);
    }
    std::copy(out, out + 4, bytes.begin() + static_cast<std::ptrdiff_t>(offset));
  }
  void put_real(Bytes& bytes, double value) const {
    bytes.resize(bytes.size() + 4);
    put_real_at(bytes, bytes.size() - 4, value);
  }
  void put_word(Bytes& bytes, double value) const {
    if (float_data) return put_real(bytes, value);
    put_u16(bytes, static_cast<std::uint16_t>(static_cast<std::int16_t>(std::lround(value / int_scale))));
  }
  // The residual word is not scaled: -1 marks a gap in both formats.
  void put_residual(Bytes& bytes, bool gap) const {
    if (float_data) return put_real(bytes, gap ? -1.0 : 0.5);
    put_u16(bytes, gap ? 0xffff : 1);
  }

  void group(Bytes& bytes, int id, const std::string& name) const {
    bytes.push_back(static_cast<std::uint8_t>(name.size()));
    bytes.push_back(static_cast<std::uint8_t>(-id));
    bytes.insert(bytes.end(), name.begin(), name.end());
    put_u16(bytes, 3);  // offset field, description length byte, empty description
    bytes.push_back(0);
  }
  void parameter_header(Bytes& bytes, int id, const std::string& name, int type,
                        const std::vector<std::uint8_t>& dims, std::size_t data_bytes) const {
    bytes.push_back(static_cast<std::uint8_t>(-static_cast<int>(name.size())));  // locked, as Nexus writes
    bytes.push_back(static_cast<std::uint8_t>(id));
    bytes.insert(bytes.end(), name.begin(), name.end());
    put_u16(bytes, static_cast<std::uint16_t>(2 + 2 + dims.size() + data_bytes + 1));
    bytes.push_back(static_cast<std::uint8_t>(type));
    bytes.push_back(static_cast<std::uint8_t>(dims.size()));
    bytes.insert(bytes.end(), dims.begin(), dims.end());
  }
  void parameter_numbers(Bytes& bytes, int id, const std::string& name, int type,
                         const std::vector<std::uint8_t>& dims, const std::vector<double>& values) const {
    parameter_header(bytes, id, name, type, dims, values.size() * static_cast<std::size_t>(type));
    for (double v : values) {
      if (type == 2) put_u16(bytes, static_cast<std::uint16_t>(static_cast<std::int16_t>(v)));
      if (type == 4) put_real(bytes, v);
    }
    bytes.push_back(0);
  }
  void parameter_strings(Bytes& bytes, int id, const std::string& name,
                         const std::vector<std::string>& values) const {
    std::size_t width = 1;
    for (const std::string& v : values) width = std::max(width, v.size() + 2);  // padded, like Nexus
    parameter_header(bytes, id, name, -1,
                     {static_cast<std::uint8_t>(width), static_cast<std::uint8_t>(values.size())},
                     width * values.size());
    for (const std::string& v : values) {
      std::string padded = v;
      padded.resize(width, ' ');
      bytes.insert(bytes.end(), padded.begin(), padded.end());
    }
    bytes.push_back(0);
  }
};

void expect_synthetic_trial(const Trial& t, const C3dWriter& w, const std::vector<std::size_t>& points) {
  ASSERT_EQ(t.size(), w.frames);
  EXPECT_EQ(t.rate_hz, w.rate_hz);
  EXPECT_NEAR(t.start_time_s, (w.first_frame - 1) / w.rate_hz, 1e-12);
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    for (std::size_t f = 0; f < w.frames; ++f) {
      if (w.gaps.count({points[c], f}) != 0) {
        EXPECT_TRUE(std::isnan(t.angles_deg[c][f])) << "channel " << c << " frame " << f;
      } else {
        // Float words hold these quarter-degree values exactly; int16 words carry the float32 scale 0.01f.
        const double tolerance = w.float_data ? 0.0 : 1e-5;
        EXPECT_NEAR(t.angles_deg[c][f], C3dWriter::x_value(points[c], f), tolerance)
            << "channel " << c << " frame " << f;
      }
    }
  }
}

TEST(C3dSynthetic, AllProcessorsAndWordFormats) {
  for (Cpu cpu : {Cpu::kIntel, Cpu::kDec, Cpu::kMips}) {
    for (bool float_data : {true, false}) {
      C3dWriter w;
      w.cpu = cpu;
      w.float_data = float_data;
      w.gaps = {{1, 3}, {3, 0}};
      w.events = {{"Foot Strike", "Left", 0.15}, {"Foot Off", "Left", 0.22}, {"Foot Strike", "Right", 0.2}};
      SCOPED_TRACE("processor " + std::to_string(static_cast<int>(cpu)) + (float_data ? " float" : " int16"));
      const std::string path = write_temp("synthetic.c3d", w.build());
      const Trial t = read_c3d(path, {});
      expect_synthetic_trial(t, w, {0, 1, 2, 3});
      // first frame 11 -> start 0.1 s
      ASSERT_EQ(t.foot_strikes_s.size(), 1u);
      EXPECT_NEAR(t.foot_strikes_s[0], 0.05, 1e-6);
      ASSERT_EQ(t.foot_offs_s.size(), 1u);
      EXPECT_NEAR(t.foot_offs_s[0], 0.12, 1e-6);
    }
  }
}

TEST(C3dSynthetic, DecFloatsConvertExactly) {
  C3dWriter w;
  w.cpu = Cpu::kDec;
  w.rate_hz = 120.0;
  const Trial t = read_c3d(write_temp("dec.c3d", w.build()), {});
  EXPECT_EQ(t.rate_hz, 120.0);
  EXPECT_EQ(t.angle(Channel::kShoulder)[0], -5.0);
  EXPECT_EQ(t.angle(Channel::kKnee)[19], 29.75);
}

TEST(C3dSynthetic, LabelsInLabels2AndSideSelection) {
  C3dWriter w;
  w.labels.clear();
  for (int i = 0; i < 258; ++i) w.labels.push_back("M" + std::to_string(i));
  for (const char* name : {"RHipAngles", "RKneeAngles", "LShoulderAngles", "LElbowAngles"})
    w.labels.push_back(name);
  w.events = {{"Foot Strike", "Right", 0.15}, {"Foot Strike", "Left", 0.16}, {"Foot Strike", "Right", 3.0}};
  const Trial t = read_c3d(write_temp("labels2.c3d", w.build()), side_options(Side::kLeftArmRightLeg));
  expect_synthetic_trial(t, w, {260, 261, 258, 259});
  ASSERT_EQ(t.foot_strikes_s.size(), 1u);  // the one at 3.0 s is after the last frame
  EXPECT_NEAR(t.foot_strikes_s[0], 0.05, 1e-6);
  EXPECT_NE(read_error(write_temp("labels2.c3d", w.build())).find("no 'RShoulderAngles'"), std::string::npos);
}

TEST(C3dSynthetic, EventAtMinutes) {
  C3dWriter w;
  w.first_frame = 6001;  // 60 s into the capture
  w.events = {{"Foot Strike", "Left", 60.1}};
  const Trial t = read_c3d(write_temp("minutes.c3d", w.build()), {});
  ASSERT_EQ(t.foot_strikes_s.size(), 1u);
  EXPECT_NEAR(t.foot_strikes_s[0], 0.1, 1e-5);
}

TEST(C3dSynthetic, AmbiguousSubjectsAreAnError) {
  C3dWriter w;
  w.labels.push_back("Other:LKneeAngles");
  const std::string message = read_error(write_temp("two_subjects.c3d", w.build()));
  EXPECT_NE(message.find("'LKneeAngles' appears 2 times"), std::string::npos) << message;
}

// Random byte corruption of a small file: every outcome must be a trial or an InputError (run under
// ASan/valgrind to also prove no read goes out of bounds).
TEST(C3dSynthetic, RandomCorruptionNeverCrashes) {
  C3dWriter w;
  w.events = {{"Foot Strike", "Left", 0.15}};
  const Bytes good = w.build();
  std::mt19937 random(12345);
  std::uniform_int_distribution<std::size_t> position(0, good.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  const std::string path = (std::filesystem::path(rehab::test::process_temp_dir()) / "fuzz.c3d").string();
  int rejected = 0;
  for (int round = 0; round < 400; ++round) {
    Bytes bad = good;
    const int flips = 1 + round % 4;
    for (int k = 0; k < flips; ++k) bad[position(random)] = static_cast<std::uint8_t>(byte(random));
    if (round % 5 == 0) bad.resize(position(random));
    write_temp("fuzz.c3d", bad);
    try {
      read_c3d(path, {});
    } catch (const InputError& e) {
      ++rejected;
      EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
    }
  }
  EXPECT_GT(rejected, 0);
}

// ---------------------------------------------------------------------------------------------------
// Corrupt variants of a real file

void put_float(Bytes& b, std::size_t offset, float value) { std::memcpy(&b[offset], &value, 4); }

class C3dCorrupt : public ::testing::Test {
 protected:
  void SetUp() override { good_ = read_bytes(kFull); }

  // Writes the variant and returns the reader's message, checking it starts with the path.
  std::string error_of(const std::string& name, const Bytes& bytes) {
    const std::string path = write_temp(name, bytes);
    const std::string message = read_error(path);
    std::filesystem::remove(path);  // copies of a 1.4 MB file: do not leave them in the temp dir
    EXPECT_FALSE(message.empty()) << name << " was read without error";
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
    return message;
  }

  Bytes good_;
};

TEST_F(C3dCorrupt, TruncatedAtManyLengths) {
  struct Case {
    std::size_t length;
    const char* expected;
  };
  const std::size_t data = 34 * 512;  // POINT:DATA_START is block 35
  const Case cases[] = {
      {0, "the 512-byte header"},
      {1, "the 512-byte header"},
      {300, "the 512-byte header"},  // mid-header
      {512, "parameter section (block 2"},
      {514, "parameter section (block 2"},
      {600, "truncated file: parameter record at byte offset"},  // mid-parameters
      {5000, "truncated file: parameter record at byte offset"},
      {data, "truncated file: the data section at byte offset 17408"},
      {data + 10000, "truncated file: the data section"},  // mid-data
      {good_.size() / 2, "truncated file: the data section"},
      {good_.size() - 1, "truncated file: the data section"},
  };
  for (const Case& c : cases) {
    const Bytes bad(good_.begin(), good_.begin() + static_cast<std::ptrdiff_t>(c.length));
    const std::string message = error_of("truncated_" + std::to_string(c.length) + ".c3d", bad);
    EXPECT_NE(message.find(c.expected), std::string::npos) << "length " << c.length << ": " << message;
  }
}

TEST_F(C3dCorrupt, EveryTruncationIsAnInputError) {
  // Coarse sweep of the header and parameter section; the data section is covered by the size check.
  for (std::size_t length = 0; length < 34 * 512; length += 97) {
    const Bytes bad(good_.begin(), good_.begin() + static_cast<std::ptrdiff_t>(length));
    EXPECT_FALSE(read_error(write_temp("sweep.c3d", bad)).empty()) << "length " << length;
  }
}

TEST_F(C3dCorrupt, WrongMagic) {
  Bytes bad = good_;
  bad[1] = 0x51;
  EXPECT_NE(error_of("magic.c3d", bad).find("header byte 1 is 0x51, expected 0x50"), std::string::npos);
}

TEST_F(C3dCorrupt, ParameterBlockPointerOutOfRange) {
  Bytes bad = good_;
  bad[0] = 1;
  EXPECT_NE(error_of("pointer1.c3d", bad).find("header byte 0: parameter block 1 is out of range"),
            std::string::npos);
  bad[0] = 0;
  EXPECT_NE(error_of("pointer0.c3d", bad).find("parameter block 0 is out of range"), std::string::npos);
  // Block 200 lies inside the data: the processor byte there is not a processor type.
  bad[0] = 200;
  const std::string message = error_of("pointer200.c3d", bad);
  EXPECT_NE(message.find("parameter section (block 200"), std::string::npos) << message;
  // Pointing past the end of a short file.
  Bytes short_file(good_.begin(), good_.begin() + 34 * 512);
  short_file[0] = 250;
  EXPECT_NE(error_of("pointer_past_end.c3d", short_file).find("truncated file: parameter section (block 250"),
            std::string::npos);
}

TEST_F(C3dCorrupt, UnknownProcessorType) {
  Bytes bad = good_;
  bad[512 + 3] = 99;
  EXPECT_NE(error_of("processor.c3d", bad).find("processor type 99"), std::string::npos);
}

TEST_F(C3dCorrupt, MissingLabelNamesItAndSimilarOnes) {
  Bytes bad = good_;
  const std::size_t labels = data_offset(bad, record_offset(bad, "POINT", "LABELS"));
  const std::string needle = "RShoulderAngles";
  const auto it =
      std::search(bad.begin() + static_cast<std::ptrdiff_t>(labels), bad.end(), needle.begin(), needle.end());
  ASSERT_NE(it, bad.end());
  *(it + 14) = 'z';  // "RShoulderAnglez"
  const std::string message = error_of("label.c3d", bad);
  EXPECT_NE(message.find("POINT:LABELS has no 'RShoulderAngles'"), std::string::npos) << message;
  EXPECT_NE(message.find("RShoulderAnglez"), std::string::npos) << message;
  EXPECT_NE(message.find("LShoulderAngles"), std::string::npos) << message;
  // The other side does not need that label.
  EXPECT_EQ(read_error(write_temp("label.c3d", bad), Side::kLeftArmRightLeg), "");
  std::filesystem::remove(write_temp("label.c3d", {}));
}

TEST_F(C3dCorrupt, MissingPointRate) {
  Bytes bad = good_;
  const std::size_t record = record_offset(bad, "POINT", "RATE");
  bad[record + 2 + 3] = 'X';  // "RATX"
  EXPECT_NE(error_of("rate.c3d", bad).find("missing parameter POINT:RATE"), std::string::npos);
}

TEST_F(C3dCorrupt, BadPointRate) {
  Bytes bad = good_;
  put_float(bad, data_offset(bad, record_offset(bad, "POINT", "RATE")), -100.0f);
  EXPECT_NE(error_of("rate_negative.c3d", bad).find("POINT:RATE: -100"), std::string::npos);
}

TEST_F(C3dCorrupt, ScaleNotAFloat) {
  Bytes bad = good_;
  const std::size_t record = record_offset(bad, "POINT", "SCALE");
  bad[record + 2 + 5 + 2] = 2;  // type byte: int16
  EXPECT_NE(error_of("scale_type.c3d", bad).find("POINT:SCALE: must be a float"), std::string::npos);
}

TEST_F(C3dCorrupt, ZeroScale) {
  Bytes bad = good_;
  put_float(bad, data_offset(bad, record_offset(bad, "POINT", "SCALE")), 0.0f);
  EXPECT_NE(error_of("scale_zero.c3d", bad).find("POINT:SCALE: 0"), std::string::npos);
}

TEST_F(C3dCorrupt, ZeroFrames) {
  Bytes bad = good_;
  const std::size_t frames = data_offset(bad, record_offset(bad, "POINT", "FRAMES"));
  bad[frames] = 0;
  bad[frames + 1] = 0;
  EXPECT_NE(error_of("frames.c3d", bad).find("POINT:FRAMES: the file holds 0 frames"), std::string::npos);
}

TEST_F(C3dCorrupt, TooManyFrames) {
  Bytes bad = good_;
  const std::size_t frames = data_offset(bad, record_offset(bad, "POINT", "FRAMES"));
  bad[frames] = 0xff;
  bad[frames + 1] = 0x7f;  // 32767 frames
  EXPECT_NE(error_of("frames_many.c3d", bad).find("truncated file: the data section"), std::string::npos);
}

TEST_F(C3dCorrupt, DataStartPastTheEnd) {
  Bytes bad = good_;
  const std::size_t start = data_offset(bad, record_offset(bad, "POINT", "DATA_START"));
  bad[start] = 0x30;
  bad[start + 1] = 0x75;  // block 30000
  EXPECT_NE(error_of("data_start.c3d", bad).find("data section at byte offset 15359488"), std::string::npos);
}

TEST_F(C3dCorrupt, PointCountDisagreesWithHeader) {
  Bytes bad = good_;
  bad[2] = static_cast<std::uint8_t>(bad[2] + 1);  // header word 2
  EXPECT_NE(error_of("points.c3d", bad).find("POINT:USED = 193 but header word 2 says 194"),
            std::string::npos);
}

TEST_F(C3dCorrupt, NegativeRecordOffset) {
  Bytes bad = good_;
  const std::size_t record = record_offset(bad, "POINT", "RATE");
  bad[record + 2 + 4] = 0xfe;
  bad[record + 2 + 4 + 1] = 0xff;  // -2
  EXPECT_NE(error_of("offset.c3d", bad).find("offset to the next record is negative"), std::string::npos);
}

TEST_F(C3dCorrupt, BadParameterType) {
  Bytes bad = good_;
  const std::size_t record = record_offset(bad, "POINT", "RATE");
  bad[record + 2 + 4 + 2] = 3;
  EXPECT_NE(error_of("type.c3d", bad).find("('RATE'): data type 3 is not -1, 1, 2 or 4"), std::string::npos);
}

TEST_F(C3dCorrupt, EventCountBeyondArrays) {
  Bytes bad = good_;
  const std::size_t used = data_offset(bad, record_offset(bad, "EVENT", "USED"));
  bad[used] = 40;
  EXPECT_NE(error_of("events.c3d", bad).find("EVENT:USED = 40 but EVENT:LABELS has 12"), std::string::npos);
}

TEST_F(C3dCorrupt, NonFiniteValueInData) {
  Bytes bad = good_;
  // RShoulderAngles is point 124 (python); frame 0 starts at block 35.
  put_float(bad, 34 * 512 + 124 * 16, INFINITY);
  EXPECT_NE(error_of("inf.c3d", bad).find("RShoulderAngles frame 148: X at byte offset"), std::string::npos);
}

TEST(C3dLoad, UnknownExtensionAndMissingFile) {
  try {
    load_trial("/tmp/walk.trc", {});
    FAIL();
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("/tmp/walk.trc: unknown file extension '.trc'", 0), 0u) << message;
    EXPECT_NE(message.find(".c3d .bvh .amc .csv"), std::string::npos) << message;
  }
  try {
    load_trial("/nonexistent/walk.C3D", {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/walk.C3D: cannot open file", 0), 0u) << e.what();
  }
  try {
    load_trial(rehab::test::process_temp_dir() + "/", {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown file extension"), std::string::npos) << e.what();
  }
}

TEST(C3dLoad, UpperCaseExtension) {
  const std::string path = write_temp("UPPER.C3D", read_bytes(kOne));
  EXPECT_EQ(load_trial(path, {}).size(), 255u);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace rehab::io
