// End-to-end tests of the real `rehab` binary on the bundled recordings in data/.
//
// Every test runs the built executable (REHAB_BIN_DIR "/rehab") as a child process in its own fresh
// temporary folder, captures stdout, stderr and the exit status, and checks the files it writes.
// Malformed inputs are made here by copying and editing the real files.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../core/test/synthetic.hpp"
#include "rehab/core/trial.hpp"
#include "rehab/io/load.hpp"
#include "rehab/io/model_yaml.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kBin = std::string(REHAB_BIN_DIR) + "/rehab";
const std::string kData = REHAB_DATA_DIR;
const std::string kBandaiDir = kData + "/bandai-namco-2";
const std::string kC3d = kData + "/btkdata-pig/PiG_Motion-FlatFoot-Full.c3d";
const std::string kAmc = kData + "/cmu-gpmat/35_01.amc";

std::string bandai(const std::string& style, int take) {
  char name[64];
  std::snprintf(name, sizeof name, "/dataset-2_walk_%s_%03d.bvh", style.c_str(), take);
  return kBandaiDir + name;
}

std::vector<std::string> bandai_normal() {
  std::vector<std::string> files;
  for (int i = 1; i <= 8; ++i) files.push_back(bandai("normal", i));
  return files;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  ASSERT_TRUE(static_cast<bool>(out)) << path;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct CliRun {
  int exit_code = -1;  // WEXITSTATUS, or -1 if the shell did not exit normally
  std::string out;     // stdout
  std::string err;     // stderr
  std::string all() const { return out + err; }
};

std::ostream& operator<<(std::ostream& os, const CliRun& r) {
  return os << "exit " << r.exit_code << "\n--- stdout:\n" << r.out << "--- stderr:\n" << r.err;
}

// A fresh mkdtemp folder, removed with everything in it when the test ends.
class TempDir {
 public:
  TempDir() {
    const char* base = std::getenv("TMPDIR");
    std::string templ = std::string(base && *base ? base : "/tmp") + "/rehab_cli_XXXXXX";
    std::vector<char> buf(templ.begin(), templ.end());
    buf.push_back('\0');
    const char* made = ::mkdtemp(buf.data());
    if (made == nullptr) throw std::runtime_error("mkdtemp failed for " + templ);
    path_ = made;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (fs::path(path_) / name).string(); }

  // Runs `rehab args...` with this folder as the working directory. A hung child is killed after
  // `timeout_s` (20 s unless a call says why it needs longer).
  CliRun rehab(const std::vector<std::string>& args, int timeout_s = 20) const {
    const std::string err_file = *this / ".stderr";
    std::string cmd =
        "cd " + shell_quote(path_) + " && timeout " + std::to_string(timeout_s) + " " + shell_quote(kBin);
    for (const std::string& a : args) cmd += " " + shell_quote(a);
    cmd += " 2>" + shell_quote(err_file);
    CliRun r;
    FILE* pipe = ::popen(cmd.c_str(), "r");
    if (pipe == nullptr) {
      r.err = "popen failed";
      return r;
    }
    char buf[4096];
    std::size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, n);
    const int status = ::pclose(pipe);
    r.exit_code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
    r.err = read_bytes(err_file);
    fs::remove(err_file);
    return r;
  }

 private:
  std::string path_;
};

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// The documented failure: exit code 2, one "rehab: error:" line naming what was wrong.
void expect_input_error(const CliRun& r, std::initializer_list<std::string> must_name) {
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_TRUE(contains(r.err, "rehab: error:")) << r;
  for (const std::string& s : must_name)
    EXPECT_TRUE(contains(r.err, s)) << "message should name '" << s << "'\n" << r;
}

std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return names;
  for (const auto& e : fs::directory_iterator(dir, ec)) names.push_back(e.path().filename().string());
  return names;
}

// A model calibrated on the eight "normal" bandai takes (fast), written to dir/name.
std::string make_model(const TempDir& dir, const std::string& name,
                       const std::vector<std::string>& extra = {}) {
  const std::string path = dir / name;
  const CliRun r = dir.rehab(concat(concat({"calibrate"}, bandai_normal()), concat({"-o", path}, extra)));
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(fs::exists(path)) << r;
  return path;
}

// A canonical CSV written by `rehab import` from a bandai take: the base for the malformed CSV cases.
std::string make_csv(const TempDir& dir) {
  const std::string out_dir = dir / "imported";
  const CliRun r = dir.rehab({"import", bandai("normal", 1), "-o", out_dir});
  EXPECT_EQ(r.exit_code, 0) << r;
  const std::string csv = out_dir + "/dataset-2_walk_normal_001.csv";
  EXPECT_TRUE(fs::exists(csv)) << r;
  return csv;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

std::size_t header_index(const std::vector<std::string>& lines) {
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (lines[i].rfind("time_s,", 0) == 0) return i;
  ADD_FAILURE() << "no CSV header line";
  return 0;
}

std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::istringstream in(line);
  for (std::string c; std::getline(in, c, ',');) cells.push_back(c);
  return cells;
}

std::string join_cells(const std::vector<std::string>& cells) {
  std::string out;
  for (std::size_t i = 0; i < cells.size(); ++i) out += (i ? "," : "") + cells[i];
  return out;
}

// Checks that a file given to import and to calibrate is rejected with its path, that import writes no
// CSV and that calibrate leaves an existing model exactly as it was.
void expect_file_rejected(const TempDir& dir, const std::string& bad,
                          std::initializer_list<std::string> also_name) {
  SCOPED_TRACE(bad);
  const std::string out_dir = dir / "import_out";
  const CliRun imp = dir.rehab({"import", bad, "-o", out_dir});
  expect_input_error(imp, {bad});
  for (const std::string& s : also_name)
    EXPECT_TRUE(contains(imp.err, s)) << "should name '" << s << "'\n" << imp;
  EXPECT_TRUE(files_in(out_dir).empty()) << "import wrote output for a bad input\n" << imp;

  const std::string model = dir / "M.yaml";
  const std::string before = "# an existing model that a failed calibrate must not touch\nformat: x\n";
  write_bytes(model, before);
  const CliRun cal = dir.rehab({"calibrate", bandai("normal", 2), bad, "-o", model});
  expect_input_error(cal, {bad});
  EXPECT_EQ(read_bytes(model), before) << "calibrate changed the existing model\n" << cal;
}

void expect_same_trial(const rehab::Trial& a, const rehab::Trial& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_DOUBLE_EQ(a.rate_hz, b.rate_hz);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a.time_s[i], b.time_s[i], 1e-9) << "sample " << i;
  for (std::size_t c = 0; c < rehab::kChannelCount; ++c) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double x = a.angles_deg[c][i], y = b.angles_deg[c][i];
      ASSERT_EQ(std::isnan(x), std::isnan(y)) << rehab::kChannelNames[c] << " sample " << i;
      if (!std::isnan(x)) {
        ASSERT_NEAR(x, y, 1e-9) << rehab::kChannelNames[c] << " sample " << i;
      }
    }
  }
  ASSERT_EQ(a.foot_strikes_s.size(), b.foot_strikes_s.size());
  for (std::size_t i = 0; i < a.foot_strikes_s.size(); ++i)
    EXPECT_NEAR(a.foot_strikes_s[i], b.foot_strikes_s[i], 1e-9);
  ASSERT_EQ(a.foot_offs_s.size(), b.foot_offs_s.size());
  for (std::size_t i = 0; i < a.foot_offs_s.size(); ++i)
    EXPECT_NEAR(a.foot_offs_s[i], b.foot_offs_s[i], 1e-9);
}

// The number at a JSON pointer such as "/table2/hip/rmse_deg"; fails the test when missing or not a number.
double json_number(const nlohmann::json& j, const std::string& pointer) {
  const nlohmann::json::json_pointer p(pointer);
  if (!j.contains(p)) {
    ADD_FAILURE() << "JSON has no " << pointer;
    return std::nan("");
  }
  const nlohmann::json& v = j.at(p);
  if (!v.is_number()) {
    ADD_FAILURE() << "JSON " << pointer << " is not a number: " << v.dump();
    return std::nan("");
  }
  return v.get<double>();
}

void expect_table2(const nlohmann::json& j, const std::string& prefix) {
  for (const char* stat : {"phase_error_s", "phase_error_pct"}) {
    json_number(j, prefix + "/table2/" + stat + "/mean");
    json_number(j, prefix + "/table2/" + stat + "/std");
  }
  for (const char* jointname : {"hip", "knee"}) {
    for (const char* field : {"mean_deg", "std_deg", "rmse_deg"})
      json_number(j, prefix + "/table2/" + jointname + "/" + field);
  }
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.is_open()) << path;
  return nlohmann::json::parse(in);  // throws (failing the test) on malformed JSON
}

// ---------------------------------------------------------------------------------------------------------

TEST(RehabCli, ImportWritesCsvsThatReadBackAsTheOriginals) {
  TempDir dir;
  const std::string out_dir = dir / "csv";
  const std::string bvh = bandai("normal", 3);
  const CliRun r = dir.rehab({"import", kC3d, bvh, kAmc, "-o", out_dir});
  ASSERT_EQ(r.exit_code, 0) << r;

  const rehab::io::LoadOptions opt;  // 100 Hz, right arm drives left leg
  for (const std::string& original : {kC3d, bvh, kAmc}) {
    SCOPED_TRACE(original);
    const std::string csv = out_dir + "/" + fs::path(original).stem().string() + ".csv";
    ASSERT_TRUE(fs::exists(csv)) << r;
    EXPECT_TRUE(contains(read_bytes(csv), "# source_sha256: " + rehab::io::sha256_file(original)));
    const rehab::Trial direct = rehab::io::load_trial(original, opt);
    const rehab::Trial back = rehab::io::load_trial(csv, opt);
    EXPECT_DOUBLE_EQ(back.rate_hz, 100.0);
    EXPECT_GT(back.size(), 100u);
    expect_same_trial(back, direct);
  }
}

TEST(RehabCli, CalibrateWritesAModelWithTheInputsHashes) {
  TempDir dir;
  const CliRun r = dir.rehab({"calibrate", kBandaiDir, "-o", "M.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "Table I")) << r;
  EXPECT_TRUE(contains(r.out, "T[0]")) << r;
  ASSERT_TRUE(fs::exists(dir / "M.yaml")) << r;
  const std::string model = read_bytes(dir / "M.yaml");
  EXPECT_TRUE(contains(model, "format: \"rehab-rig model\"")) << model.substr(0, 300);
  EXPECT_TRUE(contains(model, "version: 2\n"));

  int inputs = 0;
  for (const auto& e : fs::directory_iterator(kBandaiDir)) {
    if (e.path().extension() != ".bvh") continue;
    ++inputs;
    const std::string hash = rehab::io::sha256_file(e.path().string());
    ASSERT_EQ(hash.size(), 64u);
    EXPECT_TRUE(contains(model, hash)) << e.path() << " sha256 " << hash << " is not in the model";
  }
  EXPECT_EQ(inputs, 32);
  std::size_t listed = 0;
  for (const std::string& line : split_lines(model)) listed += contains(line, "- {path: ") ? 1 : 0;
  EXPECT_EQ(listed, static_cast<std::size_t>(inputs));
}

TEST(RehabCli, EvaluateWritesEveryFigureTheSpecRequires) {
  TempDir dir;
  const std::string model = make_model(dir, "M.yaml");
  const CliRun r =
      dir.rehab({"evaluate", "--model", model, bandai("normal", 1), bandai("active", 1), "--json", "E.json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  ASSERT_TRUE(fs::exists(dir / "E.json")) << r;
  const nlohmann::json j = read_json(dir / "E.json");

  EXPECT_GT(json_number(j, "/cycles/used"), 0.0);
  ASSERT_TRUE(j.contains(nlohmann::json::json_pointer("/cycles/rejected")));
  EXPECT_TRUE(j["cycles"]["rejected"].is_object());
  for (const char* table1 : {"/table1/mean_deg", "/table1/std_deg"}) {
    const nlohmann::json::json_pointer p(table1);
    ASSERT_TRUE(j.contains(p)) << table1;
    ASSERT_TRUE(j.at(p).is_array()) << table1;
    ASSERT_EQ(j.at(p).size(), 4u) << table1;
    for (std::size_t i = 0; i < 4; ++i) EXPECT_TRUE(j.at(p)[i].is_number()) << table1 << "[" << i << "]";
  }
  expect_table2(j, "");
  json_number(j, "/table3/original/mean_s");
  json_number(j, "/table3/original/std_s");
  json_number(j, "/table3/output/mean_s");
  json_number(j, "/table3/output/std_s");
  expect_table2(j, "/modes/baseline");

  const double hip_rmse = json_number(j, "/table2/hip/rmse_deg");
  EXPECT_GT(hip_rmse, 0.0);
  EXPECT_LT(hip_rmse, 30.0);
  EXPECT_EQ(j.value("protocol", ""), "fixed-model");
  ASSERT_TRUE(j.contains("per_trial"));
  EXPECT_EQ(j["per_trial"].size(), 2u);
}

TEST(RehabCli, LeaveOneOutScoresEveryTrial) {
  TempDir dir;
  const CliRun r =
      dir.rehab(concat(concat({"evaluate", "--leave-one-out"}, bandai_normal()), {"--json", "L.json"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  ASSERT_TRUE(fs::exists(dir / "L.json")) << r;
  const nlohmann::json j = read_json(dir / "L.json");
  ASSERT_TRUE(j.contains("per_trial"));
  ASSERT_TRUE(j["per_trial"].is_array());
  EXPECT_EQ(j["per_trial"].size(), 8u);
  EXPECT_EQ(j.value("protocol", ""), "leave-one-trial-out");
  EXPECT_GT(json_number(j, "/cycles/used"), 0.0);
}

TEST(RehabCli, LeftArmRightLegCalibratesAndEvaluates) {
  TempDir dir;
  const CliRun cal = dir.rehab({"calibrate", kBandaiDir, "--side", "left-arm-right-leg", "-o", "ML.yaml"});
  ASSERT_EQ(cal.exit_code, 0) << cal;
  const std::string model = read_bytes(dir / "ML.yaml");
  EXPECT_TRUE(contains(model, "\nside: left-arm-right-leg\n")) << model.substr(0, 300);

  const CliRun ev = dir.rehab({"evaluate", "--side", "left-arm-right-leg", "--model", "ML.yaml",
                               bandai("normal", 1), bandai("normal", 2), "--json", "EL.json"});
  ASSERT_EQ(ev.exit_code, 0) << ev;
  EXPECT_GT(json_number(read_json(dir / "EL.json"), "/cycles/used"), 0.0);

  // The same inputs read the other way round do not match the model.
  const CliRun wrong = dir.rehab({"evaluate", "--model", "ML.yaml", bandai("normal", 1), "--json", "W.json"});
  expect_input_error(wrong, {"ML.yaml", "--side"});
  EXPECT_FALSE(fs::exists(dir / "W.json"));
}

// --- bad recordings --------------------------------------------------------------------------------------

TEST(RehabCliBadInput, TruncatedC3d) {
  TempDir dir;
  const std::string bad = dir / "truncated.c3d";
  write_bytes(bad, read_bytes(kC3d).substr(0, 3000));
  expect_file_rejected(dir, bad, {"truncated"});
}

TEST(RehabCliBadInput, C3dWithWrongMagicByte) {
  TempDir dir;
  std::string bytes = read_bytes(kC3d);
  ASSERT_EQ(static_cast<unsigned char>(bytes[1]), 0x50u);
  bytes[1] = '\x51';
  const std::string bad = dir / "magic.c3d";
  write_bytes(bad, bytes);
  expect_file_rejected(dir, bad, {"byte 1"});
}

TEST(RehabCliBadInput, BvhTruncatedInTheMotionSection) {
  TempDir dir;
  const std::string bytes = read_bytes(bandai("normal", 4));
  const std::size_t motion = bytes.find("\nMOTION");
  ASSERT_NE(motion, std::string::npos);
  const std::string bad = dir / "truncated.bvh";
  write_bytes(bad, bytes.substr(0, motion + (bytes.size() - motion) / 2));
  expect_file_rejected(dir, bad, {});
}

TEST(RehabCliBadInput, BvhTruncatedAtALineEndInTheMotionSection) {
  TempDir dir;
  const std::string bytes = read_bytes(bandai("normal", 4));
  const std::size_t motion = bytes.find("\nMOTION");
  ASSERT_NE(motion, std::string::npos);
  const std::size_t cut = bytes.find('\n', motion + (bytes.size() - motion) / 2);
  ASSERT_NE(cut, std::string::npos);
  const std::string bad = dir / "short_motion.bvh";
  write_bytes(bad, bytes.substr(0, cut + 1));
  expect_file_rejected(dir, bad, {"Frames"});
}

TEST(RehabCliBadInput, CsvWithNanCell) {
  TempDir dir;
  const std::string csv = make_csv(dir);
  ASSERT_NO_THROW(rehab::io::load_trial(csv, {}));  // the unedited file is valid
  std::vector<std::string> lines = split_lines(read_bytes(csv));
  const std::size_t row = header_index(lines) + 5;
  ASSERT_LT(row, lines.size());
  std::vector<std::string> cells = split_cells(lines[row]);
  ASSERT_EQ(cells.size(), 5u);
  cells[1] = "nan";
  lines[row] = join_cells(cells);
  const std::string bad = dir / "nan.csv";
  write_bytes(bad, join_lines(lines));
  expect_file_rejected(dir, bad, {"shoulder_flexion_deg", "nan"});
}

TEST(RehabCliBadInput, CsvWithNonMonotonicTime) {
  TempDir dir;
  const std::string csv = make_csv(dir);
  std::vector<std::string> lines = split_lines(read_bytes(csv));
  const std::size_t h = header_index(lines);
  ASSERT_LT(h + 7, lines.size());
  std::vector<std::string> cells = split_cells(lines[h + 7]);
  cells[0] = split_cells(lines[h + 3])[0];  // time goes back two periods
  lines[h + 7] = join_cells(cells);
  const std::string bad = dir / "backwards.csv";
  write_bytes(bad, join_lines(lines));
  expect_file_rejected(dir, bad, {"time_s"});
}

TEST(RehabCliBadInput, CsvTooShort) {
  TempDir dir;
  const std::string csv = make_csv(dir);
  std::vector<std::string> lines = split_lines(read_bytes(csv));
  lines.resize(header_index(lines) + 2);  // the header and one data row
  const std::string bad = dir / "short.csv";
  write_bytes(bad, join_lines(lines));
  expect_file_rejected(dir, bad, {"rows"});
}

TEST(RehabCliBadInput, NonexistentPath) {
  TempDir dir;
  const std::string bad = dir / "no_such_trial.c3d";
  expect_file_rejected(dir, bad, {});
  const std::string model = make_model(dir, "good.yaml");
  const CliRun ev = dir.rehab({"evaluate", "--model", model, bad, "--json", "E.json"});
  expect_input_error(ev, {bad});
  EXPECT_FALSE(fs::exists(dir / "E.json"));
}

TEST(RehabCliBadInput, UnsupportedExtension) {
  TempDir dir;
  const std::string csv = make_csv(dir);
  const std::string bad = dir / "trial.txt";
  fs::copy_file(csv, bad);
  expect_file_rejected(dir, bad, {".txt"});
}

// --- bad model files -------------------------------------------------------------------------------------

void expect_model_rejected(const TempDir& dir, const std::string& bad_model,
                           std::initializer_list<std::string> also_name) {
  SCOPED_TRACE(bad_model);
  const CliRun r = dir.rehab(
      {"evaluate", "--model", bad_model, bandai("normal", 1), bandai("normal", 2), "--json", "E.json"});
  expect_input_error(r, {bad_model});
  for (const std::string& s : also_name)
    EXPECT_TRUE(contains(r.err, s)) << "should name '" << s << "'\n" << r;
  EXPECT_FALSE(fs::exists(dir / "E.json")) << r;
}

TEST(RehabCliBadModel, TruncatedToHalf) {
  TempDir dir;
  const std::string text = read_bytes(make_model(dir, "M.yaml"));
  ASSERT_GT(text.size(), 1000u);
  const std::string bad = dir / "half.yaml";
  write_bytes(bad, text.substr(0, text.size() / 2));
  expect_model_rejected(dir, bad, {});
}

TEST(RehabCliBadModel, WrongVersion) {
  TempDir dir;
  std::string text = read_bytes(make_model(dir, "M.yaml"));
  const std::size_t at = text.find("\nversion: 2\n");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "\nversion: 99\n");
  const std::string bad = dir / "v99.yaml";
  write_bytes(bad, text);
  expect_model_rejected(dir, bad, {"version", "99"});
}

TEST(RehabCliBadModel, BinaryGarbage) {
  TempDir dir;
  std::string garbage;
  unsigned state = 12345u;
  for (int i = 0; i < 4096; ++i) {
    state = state * 1103515245u + 12345u;
    garbage += static_cast<char>((state >> 16) & 0xFF);
  }
  garbage[0] = '\x89';  // not text from the first byte on
  garbage[1] = '\0';
  const std::string bad = dir / "garbage.yaml";
  write_bytes(bad, garbage);
  expect_model_rejected(dir, bad, {});
}

// --- bad options -----------------------------------------------------------------------------------------

TEST(RehabCliBadOptions, NonNumericParameter) {
  TempDir dir;
  const std::string model = make_model(dir, "M.yaml");
  const std::string before = read_bytes(model);
  const CliRun r = dir.rehab({"calibrate", kBandaiDir, "-o", model, "--set", "kmeans.clusters=abc"});
  expect_input_error(r, {"kmeans.clusters", "abc"});
  EXPECT_EQ(read_bytes(model), before);
}

TEST(RehabCliBadOptions, UnknownParameter) {
  TempDir dir;
  const std::string model = make_model(dir, "M.yaml");
  const std::string before = read_bytes(model);
  const CliRun r = dir.rehab({"calibrate", kBandaiDir, "-o", model, "--set", "nosuch.param=1"});
  expect_input_error(r, {"nosuch.param"});
  EXPECT_EQ(read_bytes(model), before);
}

TEST(RehabCliBadOptions, TooFewCyclesToCalibrate) {
  TempDir dir;
  const std::string model = make_model(dir, "M.yaml");
  const std::string before = read_bytes(model);
  const CliRun r = dir.rehab({"calibrate", kC3d, "-o", model});
  expect_input_error(r, {"cycles", "at least"});
  EXPECT_EQ(read_bytes(model), before);
  const CliRun fresh = dir.rehab({"calibrate", kC3d, "-o", "new.yaml"});
  expect_input_error(fresh, {"cycles"});
  EXPECT_FALSE(fs::exists(dir / "new.yaml"));
}

TEST(RehabCliBadOptions, UnknownSide) {
  TempDir dir;
  const std::string model = make_model(dir, "M.yaml");
  const std::string before = read_bytes(model);
  const CliRun cal = dir.rehab({"calibrate", kBandaiDir, "--side", "sideways", "-o", model});
  expect_input_error(cal, {"--side", "sideways"});
  EXPECT_EQ(read_bytes(model), before);
  const CliRun ev = dir.rehab(
      {"evaluate", "--model", model, "--side", "sideways", bandai("normal", 1), "--json", "E.json"});
  expect_input_error(ev, {"--side", "sideways"});
  EXPECT_FALSE(fs::exists(dir / "E.json"));
  const CliRun imp = dir.rehab({"import", bandai("normal", 1), "--side", "sideways", "-o", "csv"});
  expect_input_error(imp, {"--side", "sideways"});
  EXPECT_TRUE(files_in(dir / "csv").empty());
}

// --- command-line habits (docs/CLI.md): usage errors, --version, outputs checked first ------------------

// The subcommand names a `--help` page lists under "Subcommands:".
std::vector<std::string> subcommands_in_help(const std::string& help) {
  std::vector<std::string> names;
  std::istringstream in(help);
  std::string line;
  bool in_list = false;
  while (std::getline(in, line)) {
    if (line.rfind("Subcommands:", 0) == 0) {
      in_list = true;
      continue;
    }
    if (!in_list) continue;
    if (line.size() < 3 || line[0] != ' ' || line[2] == ' ') continue;  // a wrapped description
    names.push_back(line.substr(2, line.find(' ', 2) - 2));
  }
  return names;
}

TEST(RehabCliUsage, AnUnknownCommandOrOptionExitsTwoNamingIt) {
  TempDir dir;
  const CliRun cmd = dir.rehab({"frobnicate"});
  expect_input_error(cmd, {"unknown command 'frobnicate'", "evaluate"});
  EXPECT_FALSE(contains(cmd.err, "A subcommand is required")) << cmd;
  expect_input_error(dir.rehab({}), {"needs a command"});
  expect_input_error(dir.rehab({"evaluate", "--bogus"}), {"unknown option '--bogus'", "rehab evaluate"});
  expect_input_error(dir.rehab({"calibrate", kBandaiDir}), {"-o"});  // a missing option, CLI11's words
#ifdef REHAB_HAVE_DDS
  expect_input_error(dir.rehab({"topic", "ech"}), {"unknown command 'ech' for 'rehab topic'", "echo"});
  expect_input_error(dir.rehab({"topic", "echo", "/rehab/arm//joint_states", "--duration", "1"}),
                     {"is not a ROS 2 topic name", "empty token"});
#endif
}

TEST(RehabCliUsage, VersionWorksOnEverySubcommandTheHelpLists) {
  TempDir dir;
  const CliRun top = dir.rehab({"--help"});
  ASSERT_EQ(top.exit_code, 0) << top;
  const std::vector<std::string> commands = subcommands_in_help(top.out);
  ASSERT_GE(commands.size(), 4u) << top;
  for (const char* expected : {"import", "calibrate", "evaluate", "report"})
    EXPECT_NE(std::find(commands.begin(), commands.end(), expected), commands.end()) << expected << "\n"
                                                                                     << top;
#ifdef REHAB_HAVE_DDS
  for (const char* expected : {"topic", "lifecycle", "record", "play", "bag", "estop", "rearm", "keys",
                               "discovery-server", "launch"})
    EXPECT_NE(std::find(commands.begin(), commands.end(), expected), commands.end()) << expected << "\n"
                                                                                     << top;
#endif
  const CliRun version = dir.rehab({"--version"});
  ASSERT_EQ(version.exit_code, 0) << version;
  const std::string v = version.out;
  ASSERT_FALSE(v.empty());
  std::size_t checked = 0;
  for (const std::string& c : commands) {
    std::vector<std::vector<std::string>> paths{{c}};
    const CliRun help = dir.rehab({c, "--help"});
    ASSERT_EQ(help.exit_code, 0) << c << "\n" << help;
    for (const std::string& sub : subcommands_in_help(help.out)) paths.push_back({c, sub});
    for (std::vector<std::string> args : paths) {
      args.push_back("--version");
      const CliRun r = dir.rehab(args);
      EXPECT_EQ(r.exit_code, 0) << args.front() << " " << args[1] << "\n" << r;
      EXPECT_EQ(r.out, v) << args.front() << " " << args[1];
      ++checked;
    }
  }
  EXPECT_GT(checked, commands.size());
}

// One cycle of the Plug-in Gait walk: no knee peak is found in it and one sample has no spread, so those
// figures are n/a in the text and null in the JSON, never 0 or nan.
TEST(RehabCliUsage, StatisticsOfNoDataAreNaNotZero) {
  TempDir dir;
  const std::string model = make_model(dir, "M.yaml");
  const CliRun r = dir.rehab({"evaluate", "--model", model, kC3d, "--json", "E.json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "Cycles scored: 1;")) << r;
  EXPECT_TRUE(contains(r.out, "n/a")) << r;
  EXPECT_FALSE(contains(r.out, "nan")) << r;
  EXPECT_FALSE(contains(r.out, "0.000 ± 0.000")) << r;
  EXPECT_FALSE(contains(r.out, "0.00 ± 0.00")) << r;
  const nlohmann::json j = nlohmann::json::parse(read_bytes(dir / "E.json"));
  EXPECT_EQ(j.at("concurrent").at("knee_peak_error_deg").at("count"), 0) << j.at("concurrent");
  EXPECT_TRUE(j.at("concurrent").at("knee_peak_error_deg").at("mean").is_null());
  EXPECT_TRUE(j.at("cycle_duration").at("original").at("std_s").is_null()) << "one cycle has no spread";
  EXPECT_TRUE(j.at("cycle_duration").at("original").at("mean_s").is_number());
}

TEST(RehabCliUsage, OutputsAreCheckedBeforeAnyWork) {
  TempDir dir;
  fs::create_directories(dir / "a_folder");
  write_bytes(dir / "a_file", "not a folder");
  const CliRun cal = dir.rehab({"calibrate", kBandaiDir, "-o", "a_folder"});
  expect_input_error(cal, {"-o a_folder", "is a folder"});
  EXPECT_FALSE(contains(cal.out, "Calibrated")) << cal;
  expect_input_error(dir.rehab({"calibrate", kBandaiDir, "-o", "a_file/model.yaml"}), {"is not a folder"});
  const std::string model = make_model(dir, "M.yaml");
  const CliRun ev = dir.rehab({"evaluate", "--model", model, bandai("normal", 1), "--json", "a_file/e.json"});
  expect_input_error(ev, {"--json a_file/e.json", "is not a folder"});
  EXPECT_TRUE(ev.out.empty()) << ev;
  expect_input_error(dir.rehab({"report", "--model", model, bandai("normal", 1), "-o", "a_file"}),
                     {"-o a_file", "is not a folder"});
  expect_input_error(dir.rehab({"import", bandai("normal", 1), "-o", "a_file/csv"}), {"is not a folder"});
  EXPECT_EQ(read_bytes(dir / "a_file"), "not a folder");
}

}  // namespace

#ifdef REHAB_HAVE_DDS
// ---- Safety (docs/SAFETY.md): continuous setpoints, and the model plausibility check on load ----
#include "rehab/safety/joint_limits.hpp"

namespace {

const std::string kMapperBin = std::string(REHAB_BIN_DIR) + "/rehab-mapper";

// The largest setpoint step of every mode, overall and per trial, below what the envelope's velocity limit
// allows in one sample period.
void expect_steps_within_envelope(const nlohmann::json& j, const std::string& what) {
  const auto limits =
      rehab::safety::load_joint_limits(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/joint_limits.yaml");
  const double hip = rehab::safety::max_step_deg(limits[rehab::safety::kHip], 100.0);
  const double knee = rehab::safety::max_step_deg(limits[rehab::safety::kKnee], 100.0);
  const std::string mode = j.value("mode", "");
  ASSERT_FALSE(mode.empty());
  EXPECT_LT(json_number(j, "/setpoint_step/max_hip_deg"), hip) << what << " " << mode;
  EXPECT_LT(json_number(j, "/setpoint_step/max_knee_deg"), knee) << what << " " << mode;
  EXPECT_GT(json_number(j, "/setpoint_step/max_knee_deg"), 0.0) << what;
  for (const auto& row : j.at("per_trial")) {
    EXPECT_LT(row.at(mode).at("max_step_hip_deg").get<double>(), hip) << what << " " << row.value("path", "");
    EXPECT_LT(row.at(mode).at("max_step_knee_deg").get<double>(), knee)
        << what << " " << row.value("path", "");
  }
  for (const auto& [name, m] : j.at("modes").items())  // reported for every mode
    EXPECT_TRUE(m.contains("setpoint_step")) << name;
}

TEST(RehabCliSafety, LargestSetpointStepStaysWithinTheEnvelopeOnTheBundledData) {
  TempDir dir;
  // 32 calibrations, each with its 5-fold choice of play (docs/METHOD.md §10): about a minute on a loaded
  // 2-core machine, so more than the usual 20 s.
  CliRun r = dir.rehab({"evaluate", "--leave-one-out", kBandaiDir, "--json", "L.json"}, 300);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "largest step")) << r;
  expect_steps_within_envelope(read_json(dir / "L.json"), "bandai leave-one-out");
  r = dir.rehab({"calibrate", kBandaiDir, "-o", "bandai.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  r = dir.rehab({"evaluate", "--model", "bandai.yaml", kBandaiDir, "--json", "B.json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  expect_steps_within_envelope(read_json(dir / "B.json"), "bandai in-sample");
  // data/ as a whole: its model fits the rig's limits (the steps there: docs/SAFETY.md, one biomechzoo turn's
  // own curve is faster than the knee's velocity limit, and the envelope limits it).
  r = dir.rehab({"calibrate", kData, "-o", "all.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_FALSE(contains(r.err, "would refuse")) << r;
}

// `key: [a, b, ...]` on the first line starting with `key` after `anchor`: item `index` plus `delta`.
std::string add_to_item(const std::string& text, const std::string& anchor, const std::string& key,
                        std::size_t index, double delta) {
  const std::size_t at = text.find(key + ": [", text.find(anchor));
  EXPECT_NE(at, std::string::npos) << key;
  std::size_t begin = text.find('[', at) + 1;
  for (std::size_t i = 0; i < index; ++i) begin = text.find(',', begin) + 1;
  const std::size_t end = text.find_first_of(",]", begin);
  const double value = std::stod(text.substr(begin, end - begin));
  return text.substr(0, begin) + " " + std::to_string(value + delta) + text.substr(end);
}

// Runs rehab-mapper with `args` in `dir` for at most `seconds` (timeout's exit 124: it was still running).
CliRun mapper(const TempDir& dir, const std::vector<std::string>& args, int seconds) {
  const std::string err_file = dir / ".mapper_stderr";
  std::string cmd = "cd " + shell_quote(dir.path()) + " && timeout " + std::to_string(seconds) + " " +
                    shell_quote(kMapperBin) + " --domain 96 --param model.topic=false";
  for (const std::string& a : args) cmd += " " + shell_quote(a);
  cmd += " 2>" + shell_quote(err_file) + " >/dev/null";
  CliRun r;
  const int status = std::system(cmd.c_str());
  r.exit_code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  r.err = read_bytes(err_file);
  return r;
}

TEST(RehabCliSafety, TheMapperRefusesAModelThatDrivesTheHipBeyondItsLimit) {
  TempDir dir;
  CliRun r = dir.rehab({"calibrate", kBandaiDir, "-o", "good.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_FALSE(contains(r.err, "would refuse")) << r;
  const std::string good = read_bytes(dir / "good.yaml");
  // The paper mode plays y' = T x + b: the hip peak's offset raised by 100 deg.
  write_bytes(dir / "b.yaml", add_to_item(good, "\nlinear_map:", "  b", 1, 100.0));
  // The default mode (whole-cycle) never reads linear_map.b: its own offset is the ridge's output mean, whose
  // first item is the hip curve's mean (a0).
  write_bytes(dir / "a0.yaml", add_to_item(good, "\nwhole_cycle:", "  output_mean", 0, 100.0));

  // The good model configures in its own mode (the mapper keeps running until the timeout stops it).
  EXPECT_EQ(mapper(dir, {"--model", "good.yaml"}, 4).exit_code, 124);
  // The paper mode's weights extrapolate: this model's paper curves already dip just below the hip minimum
  // over the calibration range (docs/SAFETY.md), never above its maximum; the edited b drives it far above.
  r = mapper(dir, {"--model", "good.yaml", "--mode", "paper"}, 10);
  EXPECT_FALSE(contains(r.err, "deg above its maximum")) << r;
  // The edited b matters in paper mode and not in whole-cycle mode (which the model plays by default).
  r = mapper(dir, {"--model", "b.yaml", "--mode", "paper"}, 10);
  EXPECT_EQ(r.exit_code, 2) << r;
  for (const char* part :
       {"b.yaml", "refused", "in mode paper", "hip reaches", "deg above its maximum", "joint_limits.yaml"})
    EXPECT_TRUE(contains(r.err, part)) << part << "\n" << r;
  EXPECT_EQ(mapper(dir, {"--model", "b.yaml"}, 4).exit_code, 124);
  r = mapper(dir, {"--model", "a0.yaml"}, 10);
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_TRUE(contains(r.err, "in mode whole-cycle, over its calibration range the hip reaches")) << r;
}

}  // namespace

// rehab-rig (docs/COMPONENTS.md "Composition") as a process: bad input exits 2 naming the component and
// what is wrong; a component that cannot start shuts the others down; SIGINT ends every node cleanly (0).
const std::string kRigBin = std::string(REHAB_BIN_DIR) + "/rehab-rig";

// rehab-rig with `args` in `dir`, SIGINT after `seconds` (--preserve-status: its own exit status then).
// --foreground: the one SIGINT, to rehab-rig alone. Without it timeout sends the signal to the process and
// then to its own process group, rehab-rig included: on a busy machine rehab-rig took the first before the
// second came, and a second signal while shutting down is its immediate exit (130), as it should be.
CliRun rig(const TempDir& dir, const std::vector<std::string>& args, int seconds) {
  const std::string err_file = dir / ".rig_stderr";
  std::string cmd = "cd " + shell_quote(dir.path()) + " && timeout --foreground --preserve-status -s INT " +
                    std::to_string(seconds) + " " + shell_quote(kRigBin) + " --domain 96";
  for (const std::string& a : args) cmd += " " + shell_quote(a);
  cmd += " 2>" + shell_quote(err_file) + " >/dev/null";
  CliRun r;
  const int status = std::system(cmd.c_str());
  r.exit_code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  r.err = read_bytes(err_file);
  return r;
}

TEST(RehabRig, BadInputExitsTwoNamingTheComponent) {
  TempDir dir;
  CliRun r = rig(dir, {"--component", "sensor_bridge", "--component", "mapper"}, 20);
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_TRUE(contains(r.err, "sensor_bridge: no trial to replay")) << r;
  EXPECT_TRUE(contains(r.err, "replay.file")) << r;
  r = rig(dir, {"--component", "mapper", "--param", "mapper:bogus=1"}, 20);
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_TRUE(contains(r.err, "mapper: unknown parameter(s): bogus")) << r;
  r = rig(dir, {"--component", "mapper", "--param", "model.file=x.yaml"}, 20);
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_TRUE(contains(r.err, "--param 'model.file=x.yaml': must be COMPONENT:NAME=VALUE")) << r;
  r = rig(dir, {"--component", "mapper", "--component", "mapper"}, 20);
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_TRUE(contains(r.err, "given twice")) << r;
}

TEST(RehabRig, AComponentThatCannotStartStopsTheOthers) {
  TempDir dir;
  // The mapper's model file is missing: its autostart fails (2), the actuator bridge is shut down with it.
  const CliRun r = rig(dir,
                       {"--component", "actuator_bridge", "--component", "mapper", "--param",
                        "mapper:model.file=missing.yaml"},
                       60);
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_TRUE(contains(r.err, "missing.yaml")) << r;
  EXPECT_TRUE(contains(r.err, "mapper ended with exit code 2; shutting the others down")) << r;
  EXPECT_TRUE(contains(r.err, "rehab-actuator-bridge: active -> finalized")) << r;
}

TEST(RehabRig, SigintShutsEveryNodeDownCleanly) {
  TempDir dir;
  const CliRun r = rig(dir,
                       {"--component", "actuator_bridge", "--component", "calibration", "--param",
                        "calibration:model.file=model.yaml"},
                       4);
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.err, "rehab-actuator-bridge: active -> finalized (SIGINT)")) << r;
  EXPECT_TRUE(contains(r.err, "rehab-calibration: active -> finalized (SIGINT)")) << r;
}
#endif  // REHAB_HAVE_DDS

// --- self calibration (issue 15): --mirror and --compare ---------------------------------------------------
namespace {

// A planted walker: sinusoidal arm and leg (core/test/synthetic.hpp) whose hip amplitude follows the
// shoulder's cycle by cycle (the planted coupling), `knee_offset_deg` added to the knee (another walker's).
rehab::Trial planted_walk(unsigned seed, rehab::Side side, double knee_offset_deg) {
  rehab::test::SyntheticGait g;
  // A steady pace and a swing that changes slowly, as in walking: the rig plays each cycle from the last,
  // so the played error is then the coupling's, not the change from one cycle to the next.
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> period(1.0, 1.04), start(0.0, 6.28);
  const double phase = start(rng);
  for (int c = 0; c < 30; ++c) {
    g.periods_s.push_back(period(rng));
    g.shoulder_amp_per_cycle.push_back(20.0 + 6.0 * std::sin(phase + 6.283185307179586 * c / 12.0));
  }
  g.noise_deg = 0.2;
  g.seed = seed;
  rehab::Trial t = rehab::test::make_trial(g);
  for (double& k : t.angle(rehab::Channel::kKnee)) k += knee_offset_deg;
  t.side = side;
  t.name = "planted";
  return t;
}

// The other pair of a symmetric walker: its own side's angles half a stride later (the known transform).
rehab::Trial half_a_stride_later(rehab::Trial t) {
  const auto shift = static_cast<std::ptrdiff_t>(std::lround(0.55 * t.rate_hz));
  for (auto& channel : t.angles_deg) channel.erase(channel.begin(), channel.begin() + shift);
  t.time_s.resize(t.time_s.size() - static_cast<std::size_t>(shift));
  t.side = rehab::opposite(t.side);
  return t;
}

std::string write_planted(const TempDir& dir, const std::string& name, const rehab::Trial& t) {
  const std::string path = dir / name;
  rehab::io::write_canonical_csv(t, path, {});
  return path;
}

// Three walks of one planted walker's other pair (left arm, right leg), files w1..w3 in dir.
std::vector<std::string> planted_other_pair(const TempDir& dir, double knee_offset_deg,
                                            const std::string& tag) {
  std::vector<std::string> files;
  for (unsigned s = 1; s <= 3; ++s)
    files.push_back(
        write_planted(dir, tag + std::to_string(s) + ".csv",
                      half_a_stride_later(planted_walk(s, rehab::Side::kRightArmLeftLeg, knee_offset_deg))));
  return files;
}

TEST(RehabCliMirror, TheMirroredModelPlaysTheDrivenSideAsThePlantedCouplingSays) {
  TempDir dir;
  const std::vector<std::string> healthy = planted_other_pair(dir, 0.0, "own");
  // Another walker (knee 12 deg more bent), calibrated on its own driving side: the population's model.
  std::vector<std::string> others;
  for (unsigned s = 4; s <= 6; ++s)
    others.push_back(write_planted(dir, "other" + std::to_string(s) + ".csv",
                                   planted_walk(s, rehab::Side::kRightArmLeftLeg, 12.0)));
  // The patient's driven side on a new walk: the planted walker's coupling.
  const std::string walk =
      write_planted(dir, "walk.csv", planted_walk(9, rehab::Side::kRightArmLeftLeg, 0.0));

  CliRun r = dir.rehab(concat(concat({"calibrate", "--mirror"}, healthy), {"-o", "self.yaml"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "mirrored: learned from the left arm and the right leg")) << r;
  const std::string model = read_bytes(dir / "self.yaml");
  EXPECT_TRUE(contains(model, "\nside: right-arm-left-leg\n")) << model.substr(0, 600);
  EXPECT_TRUE(contains(model, "\n  mirrored: true\n")) << model.substr(0, 600);
  EXPECT_TRUE(contains(model, "\n  mirrored_from: left-arm-right-leg")) << model.substr(0, 600);
  for (const std::string& f : healthy) EXPECT_TRUE(contains(model, rehab::io::sha256_file(f))) << f;
  r = dir.rehab(concat(concat({"calibrate"}, others), {"-o", "population.yaml"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(read_bytes(dir / "population.yaml"), "\n  mirrored: false\n"));

  // Its report, with no session named, replays its own calibration inputs: the other pair, in-sample.
  r = dir.rehab({"report", "--model", "self.yaml", "-o", "report"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(read_bytes(dir / "report/index.html"), "in-sample")) << r;

  r = dir.rehab({"evaluate", "--model", "self.yaml", walk, "--json", "self.json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const nlohmann::json self = read_json(dir / "self.json");
  const double hip = json_number(self, "/played/hip_rmse_deg");
  const double knee = json_number(self, "/played/knee_rmse_deg");
  EXPECT_LT(hip, 1.5);
  EXPECT_LT(knee, 2.5);
  // The coupling, not only the mean curve: the hip's amplitude changes cycle by cycle with the arm's.
  EXPECT_LT(hip, 0.7 * json_number(self, "/played/baseline_hip_rmse_deg"));

  // --compare says the walker's own model plays lower than the other walker's, on the same cycles.
  r = dir.rehab({"evaluate", "--compare", "self.yaml", "population.yaml", walk, "--json", "cmp.json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "knee ")) << r;
  const nlohmann::json cmp = read_json(dir / "cmp.json");
  EXPECT_EQ(cmp.value("protocol", ""), "compare");
  EXPECT_TRUE(cmp["model_a"].value("mirrored", false));
  EXPECT_FALSE(cmp["model_b"].value("mirrored", true));
  EXPECT_GE(json_number(cmp, "/cycles"), 20.0);
  EXPECT_EQ(cmp["a_minus_b"]["knee"].value("verdict", ""), "lower");
  // The other walker's knee is 12 deg off: the per-cycle difference says so.
  EXPECT_LT(json_number(cmp, "/a_minus_b/knee/ci95_high_deg"), -8.0);
  EXPECT_NEAR(json_number(cmp, "/a/played_knee_rmse_deg"), knee, 0.5);
}

TEST(RehabCliMirror, CompareNamesTheLowerModelAndSaysWhenTheTrialsCannotTell) {
  TempDir dir;
  const std::vector<std::string> good = planted_other_pair(dir, 0.0, "good");
  const std::vector<std::string> bad = planted_other_pair(dir, 10.0, "bad");
  ASSERT_EQ(dir.rehab(concat(concat({"calibrate", "--mirror"}, good), {"-o", "good.yaml"})).exit_code, 0);
  ASSERT_EQ(dir.rehab(concat(concat({"calibrate", "--mirror"}, bad), {"-o", "bad.yaml"})).exit_code, 0);
  const std::string walk =
      write_planted(dir, "walk.csv", planted_walk(9, rehab::Side::kRightArmLeftLeg, 0.0));

  CliRun r = dir.rehab({"evaluate", "--compare", "bad.yaml", "good.yaml", walk});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "B is lower")) << r;
  EXPECT_FALSE(contains(r.out, "A is lower")) << r;
  r = dir.rehab({"evaluate", "--compare", "good.yaml", "good.yaml", walk, "--json", "same.json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "hip +0.00 [+0.00, +0.00]: the trials cannot tell")) << r;
  const nlohmann::json same = read_json(dir / "same.json");
  EXPECT_EQ(same["a_minus_b"]["hip"].value("verdict", ""), "unresolved");

  // Bad input: one model, a model of the other side, and --mirror where a model file decides.
  EXPECT_NE(dir.rehab({"evaluate", walk, "--compare", "good.yaml"}).exit_code, 0);
  // The driving pair's files are the other pair of a left-arm-right-leg rig.
  ASSERT_EQ(dir.rehab({"calibrate", "--mirror", "--side", "left", walk, "-o", "left.yaml"}).exit_code, 0);
  expect_input_error(dir.rehab({"evaluate", "--compare", "good.yaml", "left.yaml", walk}),
                     {"left.yaml", "--side"});
  expect_input_error(dir.rehab({"evaluate", "--model", "good.yaml", "--mirror", walk}), {"--mirror"});
}

TEST(RehabCliMirror, AFileWithoutTheOtherPairIsAnErrorNamingIt) {
  TempDir dir;
  // A canonical CSV holds one pair; this one the driving pair only.
  const std::string driving =
      write_planted(dir, "driving.csv", planted_walk(1, rehab::Side::kRightArmLeftLeg, 0));
  const std::vector<std::string> healthy = planted_other_pair(dir, 0.0, "own");
  const CliRun r = dir.rehab(concat(concat({"calibrate", "--mirror"}, healthy), {driving, "-o", "M.yaml"}));
  expect_input_error(r, {"driving.csv", "--mirror reads the left arm and the right leg"});
  EXPECT_FALSE(fs::exists(dir / "M.yaml"));
  // A BVH skeleton without a left arm.
  std::string bvh = read_bytes(bandai("normal", 1));
  for (std::size_t at = bvh.find("UpperArm_L"); at != std::string::npos; at = bvh.find("UpperArm_L", at))
    bvh.replace(at, 10, "UpperArm_X");
  write_bytes(dir / "one_arm.bvh", bvh);
  const CliRun b =
      dir.rehab({"calibrate", "--mirror", bandai("normal", 2), dir / "one_arm.bvh", "-o", "M.yaml"});
  expect_input_error(b, {"one_arm.bvh", "--mirror"});
  EXPECT_FALSE(fs::exists(dir / "M.yaml"));
}

// The blend (calibrate --mirror --prior): the weight cross-validated over the self trials, recorded with
// the prior's hash; bad priors are named.
TEST(RehabCliMirror, ThePriorBlendRecordsItsWeightAndRefusesABadPrior) {
  TempDir dir;
  const std::vector<std::string> healthy = planted_other_pair(dir, 0.0, "own");
  std::vector<std::string> others;  // another walker, knee 12 deg more bent: a wrong prior
  for (unsigned s = 4; s <= 6; ++s)
    others.push_back(write_planted(dir, "other" + std::to_string(s) + ".csv",
                                   planted_walk(s, rehab::Side::kRightArmLeftLeg, 12.0)));
  ASSERT_EQ(dir.rehab(concat(concat({"calibrate"}, others), {"-o", "population.yaml"})).exit_code, 0);
  CliRun r = dir.rehab(
      concat(concat({"calibrate", "--mirror"}, healthy), {"--prior", "population.yaml", "-o", "blend.yaml"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "Blend with the prior population.yaml: self weight ")) << r;
  EXPECT_TRUE(contains(r.out, "cross-validated over 3 folds by trials, 0 too small to calibrate")) << r;
  const std::string model = read_bytes(dir / "blend.yaml");
  EXPECT_TRUE(contains(model, "\n  prior_sha256: \"" + rehab::io::sha256_file(dir / "population.yaml")))
      << model.substr(model.find("blend:"), 600);
  const rehab::Model m = rehab::io::load_model(dir / "blend.yaml");
  ASSERT_TRUE(m.blend.has_value());
  EXPECT_GE(m.blend->self_weight, 0.8);  // the prior is 12 deg off at the knee: the self fit carries it
  EXPECT_EQ(m.blend->folds, "trials");
  // It plays as any model does.
  const std::string walk =
      write_planted(dir, "walk.csv", planted_walk(9, rehab::Side::kRightArmLeftLeg, 0.0));
  r = dir.rehab({"evaluate", "--compare", "blend.yaml", "population.yaml", walk, "--json", "cmp.json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(read_json(dir / "cmp.json")["a_minus_b"]["knee"].value("verdict", ""), "lower");

  // Bad priors: one for the other side, a file that is no model, and --prior without --mirror.
  ASSERT_EQ(dir.rehab({"calibrate", "--side", "left", healthy[0], healthy[1], "-o", "left.yaml"}).exit_code,
            0);
  expect_input_error(
      dir.rehab(concat(concat({"calibrate", "--mirror"}, healthy), {"--prior", "left.yaml", "-o", "x.yaml"})),
      {"--prior left.yaml", "the prior is a model for left-arm-right-leg"});
  expect_input_error(
      dir.rehab(concat(concat({"calibrate", "--mirror"}, healthy), {"--prior", others[0], "-o", "x.yaml"})),
      {"other4.csv"});
  expect_input_error(
      dir.rehab(concat(concat({"calibrate"}, others), {"--prior", "population.yaml", "-o", "x.yaml"})),
      {"--prior needs --mirror"});
  EXPECT_FALSE(fs::exists(dir / "x.yaml"));
}

// The bundled walks: a mirrored model of a style, with its rate bounds from the other pair.
// The report of a self session and the comparison page (issue 15's report and demo): a self model from the
// healthy pair of three bundled normal walks (6 cycles each, 10 are needed), its blend with a population
// calibrated on the other styles, and the three compared on the next walks of that style.
TEST(RehabCliMirror, TheSelfReportSaysWhichModelTheRigPlaysAndCompareScoresThemOnTheNextWalks) {
  TempDir dir;
  const std::vector<std::string> healthy = {bandai("normal", 1), bandai("normal", 2), bandai("normal", 3)};
  std::vector<std::string> others;
  for (const char* style : {"active", "elderly", "feminine", "youthful"})
    for (int take = 1; take <= 2; ++take) others.push_back(bandai(style, take));
  ASSERT_EQ(dir.rehab(concat(concat({"calibrate"}, others), {"-o", "population.yaml"}), 60).exit_code, 0);
  ASSERT_EQ(dir.rehab(concat(concat({"calibrate", "--mirror"}, healthy), {"-o", "self.yaml"}), 60).exit_code,
            0);
  CliRun r = dir.rehab(
      concat(concat({"calibrate", "--mirror"}, healthy), {"--prior", "population.yaml", "-o", "blend.yaml"}),
      120);
  ASSERT_EQ(r.exit_code, 0) << r;

  // The blend's report on the next walk: the rig's choice with the cross-validated figures, the healthy leg
  // mirrored beside the blend's own prior (figure 3s).
  r = dir.rehab({"report", "--model", "blend.yaml", bandai("normal", 4), "-o", "blend-report"}, 60);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "(9 figures)")) << r;
  std::string page = read_bytes(dir / "blend-report/index.html");
  EXPECT_TRUE(contains(page, "Self calibration: which model will the rig use?"));
  EXPECT_TRUE(contains(page, "The rig will play the ")) << page.substr(0, 3000);
  EXPECT_TRUE(contains(page, "cross-validated over 3 folds by trials")) << page.substr(0, 3000);
  EXPECT_TRUE(contains(page, "the left-arm-right-leg limbs, mirrored onto the right-arm-left-leg side"));
  EXPECT_TRUE(contains(page, "Shown beside it: the population model population.yaml, the blend's prior"));
  EXPECT_TRUE(fs::exists(dir / "blend-report/fig3s_self_reference.png"));
  // A self model alone, on its own calibration inputs (the other pair), beside a population given.
  r = dir.rehab({"report", "--model", "self.yaml", "--population", "population.yaml", "-o", "self-report"},
                60);
  ASSERT_EQ(r.exit_code, 0) << r;
  page = read_bytes(dir / "self-report/index.html");
  EXPECT_TRUE(contains(page, "The rig will play the self model alone"));
  EXPECT_TRUE(contains(page,
                       "Shown beside it: the population model population.yaml (population: calibrated on "
                       "the right-arm-left-leg pair of 8 trials"));
  // A population model has no self section.
  r = dir.rehab({"report", "--model", "population.yaml", bandai("normal", 4), "-o", "pop-report"}, 60);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_FALSE(contains(read_bytes(dir / "pop-report/index.html"), "Self calibration"));

  // The three on the same cycles of the next two walks.
  r = dir.rehab({"report", "--compare", "population.yaml", "self.yaml", "blend.yaml", bandai("normal", 4),
                 bandai("normal", 5), "-o", "compare"},
                60);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "Compared on 2 trials, ")) << r;
  EXPECT_TRUE(contains(r.out, "  self = self.yaml (")) << r;
  EXPECT_TRUE(contains(r.out, "Comparison written to compare/index.html (1 figure)")) << r;
  // The walker's own coupling carries the knee far closer than the other styles' (ACCURACY.md, issue 15).
  EXPECT_TRUE(contains(r.out, "population - self per cycle")) << r;
  const std::size_t pair = r.out.find("population - self per cycle");
  EXPECT_TRUE(contains(r.out.substr(pair, r.out.find('\n', pair) - pair), "knee ")) << r;
  EXPECT_TRUE(contains(r.out.substr(r.out.find("knee", pair)), "self is lower")) << r;
  const std::string models = read_bytes(dir / "compare/compare_models.csv");
  EXPECT_EQ(std::count(models.begin(), models.end(), '\n'), 4) << models;
  EXPECT_TRUE(contains(models, "\nself,self.yaml,")) << models;
  EXPECT_TRUE(contains(models, "\nblend,blend.yaml,")) << models;
  EXPECT_TRUE(
      contains(read_bytes(dir / "compare/index.html"), "<li>blend = blend.yaml: blend: self weight "));
  const std::string pairs = read_bytes(dir / "compare/compare_pairs.csv");
  for (const char* p : {"population - self", "population - blend", "self - blend"})
    EXPECT_TRUE(contains(pairs, p)) << pairs;
  EXPECT_TRUE(fs::exists(dir / "compare/compare_played.png"));

  // Bad input, named: a model for another side, a missing file, one model, no trials, --population misused.
  ASSERT_EQ(
      dir.rehab({"calibrate", "--side", "left", bandai("normal", 1), bandai("normal", 2), "-o", "left.yaml"},
                60)
          .exit_code,
      0);
  expect_input_error(dir.rehab({"report", "--model", "self.yaml", "--population", "left.yaml",
                                bandai("normal", 4), "-o", "x"}),
                     {"--population left.yaml", "another side"});
  expect_input_error(
      dir.rehab({"report", "--compare", "population.yaml", "left.yaml", bandai("normal", 4), "-o", "x"}),
      {"left.yaml", "--side"});
  expect_input_error(
      dir.rehab({"report", "--compare", "population.yaml", "missing.yaml", bandai("normal", 4), "-o", "x"}),
      {"missing.yaml"});
  expect_input_error(
      dir.rehab({"report", "--compare", "population.yaml", "self.yaml", dir / "missing.bvh", "-o", "x"}),
      {"missing.bvh"});
  expect_input_error(dir.rehab({"report", "--compare", "population.yaml", bandai("normal", 4), "-o", "x"}),
                     {"--compare", "two or more model files"});
  expect_input_error(dir.rehab({"report", "--compare", "population.yaml", "self.yaml", "-o", "x"}),
                     {"--compare", "name the trials"});
  expect_input_error(dir.rehab({"report", "--model", "population.yaml", "--population", "self.yaml",
                                bandai("normal", 4), "-o", "x"}),
                     {"--population self.yaml", "population.yaml is a population model itself"});
  // The progress page has no self section: --population there would be ignored, so it is refused.
  EXPECT_NE(dir.rehab({"report", "--model", "self.yaml", "--population", "population.yaml", "--sessions",
                       bandai("normal", 4), "-o", "x"})
                .exit_code,
            0);
  EXPECT_FALSE(fs::exists(dir / "x"));
}

TEST(RehabCliMirror, WithinGroupLeaveOneOutMirroredPairsSelfAgainstItsBaselineAndThePopulation) {
  TempDir dir;
  std::vector<std::string> files;
  for (const char* style : {"normal", "elderly"})
    for (int take = 1; take <= 3; ++take) files.push_back(bandai(style, take));
  const CliRun r = dir.rehab(concat(concat({"evaluate", "--leave-one-out", "--mirror", "--within",
                                            "walk_([a-z]+)_", "--against-population", "--blend"},
                                           files),
                                    {"--json", "self.json"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(contains(r.out, "calibrated mirrored, on the other pair of the other trials of its group"))
      << r;
  const nlohmann::json j = read_json(dir / "self.json");
  EXPECT_EQ(j.value("protocol", ""), "leave-one-trial-out-within-group");
  EXPECT_TRUE(j.value("mirrored", false));
  EXPECT_EQ(j["per_trial"].size(), 6u);
  for (const char* key : {"/paired_vs_baseline", "/paired_vs_population"}) {
    SCOPED_TRACE(key);
    const std::string k = key;
    EXPECT_EQ(json_number(j, k + "/pooled/trials"), 6.0);
    EXPECT_GT(json_number(j, k + "/pooled/cycles"), 12.0);
    EXPECT_EQ(json_number(j, k + "/groups/elderly/trials"), 3.0);
    json_number(j, k + "/pooled/a_minus_b/hip/mean_deg");
    json_number(j, k + "/pooled/a_minus_b/knee/ci95_high_deg");
  }
  // The blend, paired with self and with the population on the same cycles; its weight per trial.
  for (const char* key : {"/paired_blend_vs_self", "/paired_blend_vs_population"}) {
    SCOPED_TRACE(key);
    EXPECT_EQ(json_number(j, std::string(key) + "/pooled/trials"), 6.0);
    EXPECT_EQ(json_number(j, std::string(key) + "/pooled/cycles"),
              json_number(j, "/paired_vs_population/pooled/cycles"));
  }
  for (const nlohmann::json& row : j["per_trial"]) {
    const double w = row.value("blend_self_weight", -1.0);
    EXPECT_TRUE(w >= 0.0 && w <= 1.0) << row.dump();
  }
  EXPECT_TRUE(contains(r.out, "blend - population per cycle")) << r;
  // The self model on the same cycles in both pairings.
  EXPECT_DOUBLE_EQ(json_number(j, "/paired_vs_baseline/groups/normal/a/played_hip_rmse_deg"),
                   json_number(j, "/paired_vs_population/groups/normal/a/played_hip_rmse_deg"));
}

}  // namespace
