#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "../../core/test/temp_dir.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/formats.hpp"
#include "rehab/io/load.hpp"

namespace rehab::io {
namespace {

const std::string kHeader =
    "time_s,shoulder_flexion_deg,elbow_flexion_deg,hip_flexion_deg,knee_flexion_deg\n";
const std::string kMetadata =
    "# format: rehab-rig canonical trial v1\n"
    "# side: right-arm-left-leg\n"
    "# rate_hz: 100\n";
const std::string kRows =
    "0,-12.5,40.1,18.2,3.4\n"
    "0.01,-12.25,40.2,18,3.9\n"
    "0.02,-12,40.3,17.5,4.5\n";

std::string temp_path(const std::string& name) {
  return (std::filesystem::path(rehab::test::process_temp_dir()) / name).string();
}

std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = temp_path(name);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return path;
}

// The InputError message of reading `text` as a canonical CSV; "" if it was read.
std::string csv_error(const std::string& text, const LoadOptions& options = {}) {
  const std::string path = write_text("bad.csv", text);
  try {
    read_canonical_csv(path, options);
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(path, 0), 0u) << "message does not start with the path: " << message;
    return message;
  }
  return "";
}

Trial sample_trial() {
  Trial t;
  t.name = "sample";
  t.source_format = "c3d";
  t.side = Side::kLeftArmRightLeg;
  t.rate_hz = 120.0;
  t.start_time_s = 1.4700000000000002;
  t.foot_strikes_s = {0.55, 1.5799999999999998};
  t.foot_offs_s = {1.18};
  for (std::size_t i = 0; i < 250; ++i) {
    t.time_s.push_back(static_cast<double>(i) / t.rate_hz);
    for (std::size_t c = 0; c < kChannelCount; ++c) {
      // Values with full 53-bit mantissas, so lost digits would show.
      t.angles_deg[c].push_back(30.0 * std::sin(0.05 * static_cast<double>(i) + static_cast<double>(c)) +
                                1e-13);
    }
  }
  t.angle(Channel::kElbow)[7] = std::numeric_limits<double>::quiet_NaN();
  t.angle(Channel::kKnee)[0] = std::numeric_limits<double>::quiet_NaN();
  t.angle(Channel::kHip)[249] = std::numeric_limits<double>::quiet_NaN();
  t.angle(Channel::kShoulder)[3] = -0.0;
  t.angle(Channel::kShoulder)[4] = 1e-300;
  return t;
}

LoadOptions left_arm() {
  LoadOptions options;
  options.side = Side::kLeftArmRightLeg;
  return options;
}

TEST(CsvRoundTrip, WriteThenReadIsExact) {
  const Trial original = sample_trial();
  const std::string path = temp_path("round_trip.csv");
  write_canonical_csv(original, path, {{"source", "data/x.c3d"}, {"source_sha256", "abc123"}});
  const Trial read = read_canonical_csv(path, left_arm());
  EXPECT_EQ(read.name, path);
  EXPECT_EQ(read.source_format, "csv");
  EXPECT_EQ(read.side, original.side);
  EXPECT_EQ(read.rate_hz, original.rate_hz);
  EXPECT_EQ(read.start_time_s, original.start_time_s);
  EXPECT_EQ(read.foot_strikes_s, original.foot_strikes_s);
  EXPECT_EQ(read.foot_offs_s, original.foot_offs_s);
  EXPECT_EQ(read.time_s, original.time_s);
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    ASSERT_EQ(read.angles_deg[c].size(), original.angles_deg[c].size());
    for (std::size_t i = 0; i < original.size(); ++i) {
      const double a = original.angles_deg[c][i];
      const double b = read.angles_deg[c][i];
      if (std::isnan(a)) {
        EXPECT_TRUE(std::isnan(b)) << c << "," << i;
      } else {
        EXPECT_EQ(a, b) << c << "," << i;
      }
    }
  }
  EXPECT_TRUE(std::signbit(read.angle(Channel::kShoulder)[3]));
}

TEST(CsvRoundTrip, WriterLayout) {
  const std::string path = temp_path("layout.csv");
  Trial t = sample_trial();
  t.rate_hz = 100.0;
  for (std::size_t i = 0; i < t.size(); ++i) t.time_s[i] = static_cast<double>(i) / 100.0;
  write_canonical_csv(t, path, {{"source", "walk.c3d"}});
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "# format: rehab-rig canonical trial v1");
  std::getline(in, line);
  EXPECT_EQ(line, "# side: left-arm-right-leg");
  std::getline(in, line);
  EXPECT_EQ(line, "# rate_hz: 100");
  std::getline(in, line);
  EXPECT_EQ(line, "# start_time_s: 1.4700000000000002");
  std::getline(in, line);
  EXPECT_EQ(line, "# foot_strikes_s: 0.55 1.5799999999999998");
  std::getline(in, line);
  EXPECT_EQ(line, "# foot_offs_s: 1.18");
  std::getline(in, line);
  EXPECT_EQ(line, "# source: walk.c3d");
  std::getline(in, line);
  EXPECT_EQ(line + "\n", kHeader);
  std::getline(in, line);
  EXPECT_EQ(line.substr(line.size() - 1), ",");  // knee[0] is NaN: an empty last cell
  EXPECT_EQ(line.substr(0, 2), "0,");
}

TEST(CsvRead, MinimalFile) {
  const std::string path = write_text("minimal.csv", kMetadata + kHeader + kRows);
  const Trial t = read_canonical_csv(path, {});
  EXPECT_EQ(t.size(), 3u);
  EXPECT_EQ(t.rate_hz, 100.0);
  EXPECT_EQ(t.start_time_s, 0.0);
  EXPECT_TRUE(t.foot_strikes_s.empty());
  EXPECT_EQ(t.angle(Channel::kHip)[1], 18.0);
  EXPECT_EQ(t.angle(Channel::kKnee)[2], 4.5);
}

TEST(CsvRead, ToleratesCommentsCrlfBomAndUnknownKeys) {
  std::string text = "\xEF\xBB\xBF# a free comment without a key\n" + kMetadata +
                     "# source: somewhere\n# operator: J. Doe\n#foot_strikes_s:  0.01   0.02 \n\n" + kHeader +
                     kRows + "\n\n";
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const Trial t = read_canonical_csv(write_text("lenient.csv", crlf), {});
  EXPECT_EQ(t.size(), 3u);
  EXPECT_EQ(t.foot_strikes_s, (std::vector<double>{0.01, 0.02}));
}

TEST(CsvRead, EmptyCellIsGap) {
  const std::string path =
      write_text("gap.csv", kMetadata + kHeader + "0,1,2,3,4\n0.01,, 2 ,3,\n0.02,1,2,3,4\n");
  const Trial t = read_canonical_csv(path, {});
  EXPECT_TRUE(std::isnan(t.angle(Channel::kShoulder)[1]));
  EXPECT_TRUE(std::isnan(t.angle(Channel::kKnee)[1]));
  EXPECT_EQ(t.angle(Channel::kElbow)[1], 2.0);
}

TEST(CsvRead, LoadTrialResamples) {
  const std::string path = write_text("to_resample.csv", kMetadata + kHeader + kRows);
  LoadOptions options;
  options.rate_hz = 200.0;
  const Trial t = load_trial(path, options);
  EXPECT_EQ(t.rate_hz, 200.0);
  EXPECT_EQ(t.size(), 5u);
  EXPECT_EQ(t.angle(Channel::kShoulder)[2], -12.25);
}

// Each bad case: the message names the file (checked in csv_error), the line and the column or key.
TEST(CsvBadInput, NaNText) {
  const std::string message = csv_error(kMetadata + kHeader + "0,1,2,3,4\n0.01,1,nan,3,4\n");
  EXPECT_NE(message.find(":6: column 'elbow_flexion_deg': 'nan' is not a finite number"), std::string::npos)
      << message;
}

TEST(CsvBadInput, InfAndTextValues) {
  EXPECT_NE(csv_error(kMetadata + kHeader + "0,1,2,3,4\n0.01,inf,2,3,4\n")
                .find(":6: column 'shoulder_flexion_deg'"),
            std::string::npos);
  EXPECT_NE(csv_error(kMetadata + kHeader + "0,1,2,3,-Infinity\n0.01,1,2,3,4\n")
                .find(":5: column 'knee_flexion_deg'"),
            std::string::npos);
  EXPECT_NE(
      csv_error(kMetadata + kHeader + "0,1,2,3,4\n0.01,1,2,12deg,4\n").find("'12deg' is not a finite number"),
      std::string::npos);
  EXPECT_NE(csv_error(kMetadata + kHeader + "0,1,2,3,4\n0.01,1,2,1e999,4\n").find("'1e999'"),
            std::string::npos);
}

TEST(CsvBadInput, NonMonotonicTime) {
  const std::string message = csv_error(kMetadata + kHeader + "0,1,2,3,4\n0.01,1,2,3,4\n0.01,1,2,3,4\n");
  EXPECT_NE(message.find(":7: column 'time_s': '0.01' does not increase strictly"), std::string::npos)
      << message;
}

TEST(CsvBadInput, NonUniformTime) {
  const std::string message = csv_error(kMetadata + kHeader + "0,1,2,3,4\n0.01,1,2,3,4\n0.025,1,2,3,4\n");
  EXPECT_NE(message.find(":7: column 'time_s': '0.025' is off the uniform grid"), std::string::npos)
      << message;
  EXPECT_NE(csv_error(kMetadata + kHeader + "0.5,1,2,3,4\n0.51,1,2,3,4\n")
                .find(":5: column 'time_s': '0.5' must be 0"),
            std::string::npos);
  EXPECT_NE(csv_error(kMetadata + kHeader + "0,1,2,3,4\n,1,2,3,4\n").find(":6: column 'time_s': '' is not"),
            std::string::npos);
}

TEST(CsvBadInput, MissingColumn) {
  const std::string header = "time_s,shoulder_flexion_deg,elbow_flexion_deg,hip_flexion_deg\n";
  const std::string message = csv_error(kMetadata + header + "0,1,2,3\n0.01,1,2,3\n");
  EXPECT_NE(message.find(":4: header is missing column 'knee_flexion_deg'"), std::string::npos) << message;
}

TEST(CsvBadInput, WrongOrExtraColumn) {
  const std::string swapped =
      "time_s,elbow_flexion_deg,shoulder_flexion_deg,hip_flexion_deg,knee_flexion_deg\n";
  EXPECT_NE(csv_error(kMetadata + swapped + kRows).find(":4: header column 2 is 'elbow_flexion_deg'"),
            std::string::npos);
  const std::string extra =
      "time_s,shoulder_flexion_deg,elbow_flexion_deg,hip_flexion_deg,knee_flexion_deg,ankle\n";
  EXPECT_NE(csv_error(kMetadata + extra + kRows).find(":4: header has 6 columns"), std::string::npos);
  EXPECT_NE(csv_error(kMetadata).find("no header line"), std::string::npos);
}

TEST(CsvBadInput, WrongSide) {
  const std::string message = csv_error(kMetadata + kHeader + kRows, left_arm());
  EXPECT_NE(
      message.find(":2: side: the file holds right-arm-left-leg data but left-arm-right-leg was asked for"),
      std::string::npos)
      << message;
  const std::string unknown =
      csv_error("# format: rehab-rig canonical trial v1\n# side: both\n# rate_hz: 100\n" + kHeader + kRows);
  EXPECT_NE(unknown.find(":2: side: 'both' is not"), std::string::npos) << unknown;
}

TEST(CsvBadInput, RaggedRow) {
  const std::string message = csv_error(kMetadata + kHeader + "0,1,2,3,4\n0.01,1,2,3\n");
  EXPECT_NE(message.find(":6: row has 4 cells, expected 5"), std::string::npos) << message;
  EXPECT_NE(csv_error(kMetadata + kHeader + "0,1,2,3,4\n0.01,1,2,3,4,5\n").find(":6: row has 6 cells"),
            std::string::npos);
  EXPECT_NE(csv_error(kMetadata + kHeader + "0,1,2,3,4\n\n0.01,1,2,3,4\n").find(":6: row has 1 cells"),
            std::string::npos);
}

TEST(CsvBadInput, TooShort) {
  EXPECT_NE(csv_error(kMetadata + kHeader + "0,1,2,3,4\n").find("1 data rows, at least 2"),
            std::string::npos);
  EXPECT_NE(csv_error(kMetadata + kHeader).find("0 data rows, at least 2"), std::string::npos);
}

TEST(CsvBadInput, MissingFormatLine) {
  const std::string message = csv_error("# side: right-arm-left-leg\n# rate_hz: 100\n" + kHeader + kRows);
  EXPECT_NE(message.find("missing metadata line '# format: ...'"), std::string::npos) << message;
  EXPECT_NE(
      csv_error("# format: rehab-rig canonical trial v2\n# side: right\n# rate_hz: 100\n" + kHeader + kRows)
          .find(":1: format: 'rehab-rig canonical trial v2' is not"),
      std::string::npos);
  EXPECT_NE(csv_error(kHeader + kRows).find("missing metadata line '# format"), std::string::npos);
}

TEST(CsvBadInput, BadMetadataValues) {
  const std::string base = "# format: rehab-rig canonical trial v1\n# side: right-arm-left-leg\n";
  EXPECT_NE(csv_error(base + kHeader + kRows).find("missing metadata line '# rate_hz"), std::string::npos);
  EXPECT_NE(
      csv_error(base + "# rate_hz: fast\n" + kHeader + kRows).find(":3: rate_hz: 'fast' is not a finite"),
      std::string::npos);
  EXPECT_NE(csv_error(base + "# rate_hz: -100\n" + kHeader + kRows).find(":3: rate_hz: -100 must be > 0"),
            std::string::npos);
  EXPECT_NE(
      csv_error(kMetadata + "# foot_strikes_s: 0.1 x\n" + kHeader + kRows).find(":4: foot_strikes_s: 'x'"),
      std::string::npos);
  EXPECT_NE(csv_error(kMetadata + "# start_time_s: nan\n" + kHeader + kRows).find(":4: start_time_s: 'nan'"),
            std::string::npos);
  EXPECT_NE(csv_error(kMetadata + "# rate_hz: 50\n" + kHeader + kRows)
                .find(":4: metadata key 'rate_hz' given twice"),
            std::string::npos);
}

TEST(CsvBadInput, MissingFile) {
  try {
    read_canonical_csv("/nonexistent/trial.csv", {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/trial.csv: cannot open file", 0), 0u) << e.what();
  }
}

TEST(CsvWrite, RejectsBadProvenanceAndUnwritablePath) {
  const Trial t = sample_trial();
  EXPECT_THROW(write_canonical_csv(t, temp_path("p.csv"), {{"rate_hz", "1"}}), InputError);
  EXPECT_THROW(write_canonical_csv(t, temp_path("p.csv"), {{"a:b", "1"}}), InputError);
  EXPECT_THROW(write_canonical_csv(t, temp_path("p.csv"), {{"note", "two\nlines"}}), InputError);
  EXPECT_THROW(write_canonical_csv(t, temp_path("p.csv"), {{"", "x"}}), InputError);
  try {
    write_canonical_csv(t, "/nonexistent/dir/out.csv", {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/dir/out.csv: cannot open for writing", 0), 0u)
        << e.what();
  }
}

TEST(CsvWrite, RejectsInvalidTrial) {
  Trial t = sample_trial();
  t.angle(Channel::kHip).pop_back();
  EXPECT_THROW(write_canonical_csv(t, temp_path("invalid.csv"), {}), InputError);
}

}  // namespace
}  // namespace rehab::io
