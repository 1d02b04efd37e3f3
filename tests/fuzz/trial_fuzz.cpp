// Fuzz bodies of the trial readers (C3D, BVH, ASF/AMC, canonical CSV): what load_trial does, from bytes.
// Whatever parses must survive the canonical CSV writer and read back from it the same, bit for bit.
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "fuzz_bodies.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/formats.hpp"
#include "rehab/io/load.hpp"

namespace rehab::fuzz {
namespace {

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool both_nan = std::isnan(a[i]) && std::isnan(b[i]);
    if (!both_nan && a[i] != b[i]) return false;
  }
  return true;
}

// "" when `back` (read from the canonical CSV of `trial`) is the same trial.
std::string compare(const Trial& trial, const Trial& back) {
  if (back.side != trial.side) return "side differs";
  if (back.rate_hz != trial.rate_hz) return "rate_hz differs";
  if (back.start_time_s != trial.start_time_s) return "start_time_s differs";
  if (!same_bits(back.time_s, trial.time_s)) return "time_s differs";
  for (std::size_t c = 0; c < kChannelCount; ++c)
    if (!same_bits(back.angles_deg[c], trial.angles_deg[c]))
      return std::string(kChannelNames[c]) + " differs";
  if (!same_bits(back.foot_strikes_s, trial.foot_strikes_s)) return "foot_strikes_s differs";
  if (!same_bits(back.foot_offs_s, trial.foot_offs_s)) return "foot_offs_s differs";
  return "";
}

// Runs `parse` as load_trial would (checks, resampling to 100 Hz), then the CSV round trip.
template <class Parse>
std::string check_trial(Parse parse, const std::vector<std::string>& sources) {
  const io::LoadOptions options;
  Trial trial;
  try {
    trial = io::conform_trial(parse(options), options);
  } catch (const InputError& e) {
    std::string problem;
    for (const std::string& source : sources) {
      problem = message_names_source(e.what(), source);
      if (problem.empty()) break;
    }
    return problem;
  } catch (const std::exception& e) {
    return std::string("not an InputError: ") + e.what();
  }
  const std::string name = "round-trip.csv";
  try {
    const std::string csv = io::canonical_csv_text(trial, name, {});
    io::LoadOptions keep_rate;
    keep_rate.rate_hz = 0.0;
    const Trial back = io::parse_canonical_csv(csv, name, keep_rate);
    const std::string difference = compare(trial, back);
    if (!difference.empty()) return "the canonical CSV of what parsed reads back different: " + difference;
    if (io::canonical_csv_text(back, name, {}) != csv) return "the canonical CSV is not stable";
  } catch (const std::exception& e) {
    return std::string("what parsed does not round-trip through the canonical CSV: ") + e.what();
  }
  return "";
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

std::string fuzz_c3d(std::string_view bytes) {
  const std::string source = "fuzz-input.c3d";
  return check_trial([&](const io::LoadOptions& o) { return io::parse_c3d(bytes, source, o); }, {source});
}

std::string fuzz_bvh(std::string_view bytes) {
  const std::string source = "fuzz-input.bvh";
  return check_trial([&](const io::LoadOptions& o) { return io::parse_bvh(bytes, source, o); }, {source});
}

std::string fuzz_asf_amc(std::string_view bytes) {
  static const std::string bundled_asf = read_file(std::string(REHAB_DATA_DIR) + "/cmu-gpmat/35.asf");
  const std::string amc_name = "fuzz-input.amc", asf_name = "fuzz-input.asf";
  std::string_view asf = bundled_asf, amc = bytes;
  const std::size_t cut = bytes.find(kAsfAmcSeparator);
  if (cut != std::string_view::npos) {
    asf = bytes.substr(0, cut);
    amc = bytes.substr(cut + kAsfAmcSeparator.size());
  }
  return check_trial([&](const io::LoadOptions& o) { return io::parse_amc(amc, amc_name, asf, asf_name, o); },
                     {amc_name, asf_name});
}

std::string fuzz_csv(std::string_view bytes) {
  const std::string source = "fuzz-input.csv";
  return check_trial([&](const io::LoadOptions& o) { return io::parse_canonical_csv(bytes, source, o); },
                     {source});
}

}  // namespace rehab::fuzz
