// Writes the seed corpus of every fuzz target into a build folder, from the bundled data (data/) made small:
// real files cut to a few frames, so that the fuzzer mutates headers and records rather than megabytes of
// samples. Run by the fuzz build (tests/fuzz/CMakeLists.txt); nothing of it is committed.
//   rehab_fuzz_seeds OUT_DIR SOURCE_DIR     # OUT_DIR/<target>/<seed files>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "../../io/test/c3d_records.hpp"
#include "bag_fuzz.hpp"
#include "fuzz_bodies.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/canopen/cannelloni.hpp"
#include "rehab/components/udp_datagram.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/formats.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"

namespace fs = std::filesystem;

namespace {

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_file(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines, std::size_t count) {
  std::string out;
  for (std::size_t i = 0; i < count && i < lines.size(); ++i) out += lines[i] + "\n";
  return out;
}

// The BVH with its first `frames` frames: the hierarchy whole, "Frames:" rewritten.
std::string shrink_bvh(const std::string& text, std::size_t frames) {
  std::vector<std::string> lines = lines_of(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind("Frames:", 0) == 0) {
      lines[i] = "Frames: " + std::to_string(frames);
      return join_lines(lines, i + 2 + frames);  // "Frame Time:", then the frames
    }
  }
  throw std::runtime_error("no Frames: line");
}

// The AMC with its first `frames` frames (a frame starts at a line holding only its number).
std::string shrink_amc(const std::string& text, std::size_t frames) {
  const std::vector<std::string> lines = lines_of(text);
  std::size_t seen = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const bool number_line =
        !lines[i].empty() && lines[i].find_first_not_of("0123456789\r") == std::string::npos;
    if (number_line && seen++ == frames) return join_lines(lines, i);
  }
  return text;
}

std::uint16_t word(const std::vector<std::uint8_t>& b, std::size_t n) {  // 1-based 16-bit header word
  return static_cast<std::uint16_t>(b[(n - 1) * 2] | b[(n - 1) * 2 + 1] << 8);
}
void set_word(std::vector<std::uint8_t>& b, std::size_t offset, std::uint16_t v) {
  b[offset] = static_cast<std::uint8_t>(v & 0xff);
  b[offset + 1] = static_cast<std::uint8_t>(v >> 8);
}

// An Intel C3D with its first `frames` frames: header and POINT:FRAMES rewritten, the data section cut at the
// shortest length the reader accepts.
std::string shrink_c3d(const std::string& text, std::uint16_t frames) {
  std::vector<std::uint8_t> b(text.begin(), text.end());
  set_word(b, 8, static_cast<std::uint16_t>(word(b, 4) + frames - 1));  // header word 5: last frame
  const std::size_t record = rehab::io::test::record_offset(b, "POINT", "FRAMES");
  const std::size_t length =
      static_cast<std::size_t>(std::abs(static_cast<int>(static_cast<std::int8_t>(b[record]))));
  const int type = static_cast<std::int8_t>(b[record + 2 + length + 2]);
  if (type != 2) throw std::runtime_error("POINT:FRAMES is not an integer");
  set_word(b, rehab::io::test::data_offset(b, record), frames);
  const std::string whole(b.begin(), b.end());
  for (std::size_t cut = 512; cut <= whole.size(); cut += 64) {
    try {
      rehab::io::parse_c3d(std::string_view(whole).substr(0, cut), "seed.c3d", rehab::io::LoadOptions{});
      return whole.substr(0, cut);
    } catch (const rehab::InputError&) {
    }
  }
  throw std::runtime_error("no shrunk C3D parses");
}

std::string datagram(const std::vector<std::uint8_t>& bytes) {
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: rehab_fuzz_seeds OUT_DIR SOURCE_DIR\n";
    return 2;
  }
  const fs::path out = argv[1], source = argv[2], data = source / "data";
  try {
    for (const char* c3d :
         {"PiG_Motion-FlatFoot-Full", "PiG_Motion-FlatFoot-Hole", "PiG_Motion-FlatFoot-One"})
      write_file(out / "c3d" / (std::string(c3d) + "-10-frames.c3d"),
                 shrink_c3d(read_file(data / "btkdata-pig" / (std::string(c3d) + ".c3d")), 10));
    write_file(out / "c3d" / "header-and-parameters.c3d",
               read_file(data / "btkdata-pig" / "PiG_Motion-FlatFoot-Full.c3d").substr(0, 34 * 512));

    for (const char* bvh : {"dataset-2_walk_normal_001", "dataset-2_walk_elderly_001"})
      write_file(out / "bvh" / (std::string(bvh) + "-5-frames.bvh"),
                 shrink_bvh(read_file(data / "bandai-namco-2" / (std::string(bvh) + ".bvh")), 5));

    const std::string asf = read_file(data / "cmu-gpmat" / "35.asf");
    const std::string amc = shrink_amc(read_file(data / "cmu-gpmat" / "35_01.amc"), 3);
    write_file(out / "asf_amc" / "35_01-3-frames.amc", amc);
    write_file(out / "asf_amc" / "35-and-35_01-3-frames.asf-amc",
               asf + std::string(rehab::fuzz::kAsfAmcSeparator) + amc);

    const std::string csv = read_file(data / "biomechzoo-samplestudy" / "Straight" / "HC21A06.csv");
    write_file(out / "csv" / "HC21A06.csv", csv);
    write_file(out / "csv" / "HC21A06-20-rows.csv", join_lines(lines_of(csv), 31));

    std::vector<rehab::Trial> trials;
    for (const char* bvh : {"dataset-2_walk_normal_001", "dataset-2_walk_normal_002"})
      trials.push_back(
          rehab::io::load_trial((data / "bandai-namco-2" / (std::string(bvh) + ".bvh")).string(), {}));
    write_file(out / "model_yaml" / "normal-1-2.model.yaml",
               rehab::io::model_to_yaml(rehab::calibration::calibrate(trials, rehab::MethodParams{}).model));

    for (const auto& entry : fs::directory_iterator(source / "components" / "config"))
      if (entry.path().string().find(".params.yaml") != std::string::npos)
        write_file(out / "params_yaml" / entry.path().filename(), read_file(entry.path()));
    for (const auto& entry : fs::directory_iterator(source / "tools" / "launch"))
      write_file(out / "launch_yaml" / entry.path().filename(), read_file(entry.path()));

    const fs::path bag = fs::temp_directory_path() / ("rehab-fuzz-seed-bag-" + std::to_string(getpid()));
    fs::remove_all(bag);
    rehab::fuzz::write_sample_bag((bag / "session").string(), false);
    write_file(out / "bag_metadata" / "metadata.yaml", read_file(bag / "session" / "metadata.yaml"));
    write_file(out / "bag_database" / "session_0.db3", read_file(bag / "session" / "session_0.db3"));
    rehab::fuzz::write_sample_bag((bag / "mcap").string(), true);
    const std::string mcap = read_file(bag / "mcap" / "mcap_0.mcap");
    write_file(out / "bag_mcap" / "session.mcap", mcap);
    write_file(out / "bag_mcap" / "session-truncated.mcap", mcap.substr(0, mcap.size() * 2 / 3));
    rehab::fuzz::write_sample_imu_bag((bag / "imu").string());
    write_file(out / "imu_bag" / "six-imus-60-samples.db3", read_file(bag / "imu" / "imu_0.db3"));
    fs::remove_all(bag);

    namespace udp = rehab::components::udp;
    write_file(out / "udp_datagram" / "sensor-with-leg.bin",
               datagram(udp::encode(
                   udp::SensorDatagram{7, 42, 1'700'000'000'000'000'000, {10.5, 45.0}, true, {20.0, 5.0}})));
    write_file(out / "udp_datagram" / "drive-hold.bin",
               datagram(udp::encode(udp::DriveDatagram{
                   7, 43, 1'700'000'000'000'000'000, udp::kHoldFlag, {20.0, 5.0}, {1.0, -1.0}})));

    // MVN: the hand-made datagram sequences committed beside the findings (a two-part sample, a broken run).
    for (const auto& e : fs::directory_iterator(source / "tests" / "fuzz" / "regressions" / "mvn_datagram")) {
      write_file(out / "mvn_datagram" / e.path().filename(), read_file(e.path()));
    }
    // can_frames: a cannelloni datagram of an SDO request and a SYNC, and an NMT start + RPDO + SYNC as
    // 10-byte frame records (selector, length, 8 data bytes; can_fuzz.cpp).
    const rehab::can::CanFrame frames[2] = {
        rehab::can::make_frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}),
        rehab::can::make_frame(0x080, {})};
    std::uint8_t bytes[64];
    const std::size_t n = rehab::can::encode_cannelloni(1, frames, 2, bytes, sizeof bytes);
    write_file(out / "can_frames" / "cannelloni-sdo-sync.bin", std::string(bytes, bytes + n));
    const std::string records = std::string("\x00\x02\x01\x05\0\0\0\0\0\0", 10) +
                                std::string("\x04\x06\x0F\x00\x18\xFC\xFF\xFF\0\0", 10) +
                                std::string("\x01\x00\0\0\0\0\0\0\0\0", 10);
    write_file(out / "can_frames" / "nmt-rpdo-sync.bin", records);
  } catch (const std::exception& e) {
    std::cerr << "rehab_fuzz_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
