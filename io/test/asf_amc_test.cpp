#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "../../core/test/temp_dir.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/formats.hpp"
#include "rehab/io/skeleton.hpp"
#include "signal_checks.hpp"

namespace rehab::io {
namespace {

namespace fs = std::filesystem;

const std::string kCmuDir = std::string(REHAB_DATA_DIR) + "/cmu-gpmat";
const std::string kAmc = kCmuDir + "/35_01.amc";
const std::string kAsf = kCmuDir + "/35.asf";
constexpr double kPi = 3.14159265358979323846;

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const fs::path& path, const std::string& content) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
}

// A fresh folder per test, so the ".asf next to the .amc" rules see only what the test puts there.
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(rehab::test::process_temp_dir()) / ("rehab_amc_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string replace_first(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

// The InputError message of loading `amc` next to `asf` (both written to a fresh folder), or "".
std::string load_error(const std::string& name, const std::string& amc, const std::string& asf,
                       LoadOptions options = {}) {
  const fs::path dir = fresh_dir(name);
  write_file(dir / "35_01.amc", amc);
  write_file(dir / "35.asf", asf);
  const std::string path = (dir / "35_01.amc").string();
  try {
    read_amc(path, options);
  } catch (const InputError& e) {
    const std::string message = e.what();
    const bool names_a_file = message.rfind(path, 0) == 0 || message.rfind((dir / "35.asf").string(), 0) == 0;
    EXPECT_TRUE(names_a_file) << "message must start with the file's path: " << message;
    return message;
  }
  return "";
}

using rehab::test::peaks;
using rehab::test::range;

// The raw first value of every `<bone>` line: the AMC's own joint angle, to compare the FK angle with.
std::vector<double> raw_first_value(const std::string& amc, const std::string& bone) {
  std::vector<double> values;
  std::istringstream in(amc);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string name;
    double value = 0.0;
    if (fields >> name && name == bone && fields >> value) values.push_back(value);
  }
  return values;
}

// --- Real files ------------------------------------------------------------------------------------------

TEST(AmcCmu, FrameCountRateAndFormat) {
  const Trial t = read_amc(kAmc, {});
  EXPECT_EQ(t.name, kAmc);
  EXPECT_EQ(t.source_format, "amc");
  EXPECT_EQ(t.size(), 358u);
  EXPECT_EQ(t.rate_hz, 120.0);
  EXPECT_NEAR(t.time_s.back(), 357.0 / 120.0, 1e-12);
  for (const auto& channel : t.angles_deg) {
    ASSERT_EQ(channel.size(), 358u);
    for (double a : channel) ASSERT_TRUE(std::isfinite(a));
  }
  LoadOptions slow;
  slow.amc_rate_hz = 60.0;
  EXPECT_EQ(read_amc(kAmc, slow).rate_hz, 60.0);
}

TEST(AmcCmu, KneeFollowsTheRawTibiaAngle) {
  // SOURCE.md: ltibia rx (the knee's own dof) runs 11..71 degrees with peaks at frames 111 and 245.
  const Trial t = read_amc(kAmc, {});
  const std::vector<double> raw = raw_first_value(read_all(kAmc), "ltibia");
  ASSERT_EQ(raw.size(), t.size());
  const std::vector<double>& knee = t.angle(Channel::kKnee);
  // ltibia's only dof is the knee's hinge, and the thigh frame's lateral axis is that hinge: the knee is
  // the raw angle itself.
  for (std::size_t i = 0; i < raw.size(); ++i) EXPECT_NEAR(knee[i], raw[i], 1e-9) << "frame index " << i;
  const auto [lo, hi] = range(knee);
  EXPECT_NEAR(lo, 11.0, 2.0);
  EXPECT_NEAR(hi, 71.0, 2.0);
  const std::vector<std::size_t> p = peaks(knee, 50.0, 20);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_NEAR(static_cast<double>(p[0]), 111.0, 3.0);
  EXPECT_NEAR(static_cast<double>(p[1]), 245.0, 3.0);
}

TEST(AmcCmu, HipShoulderElbowRangesArePlausible) {
  const Trial t = read_amc(kAmc, {});
  const auto [hip_lo, hip_hi] = range(t.angle(Channel::kHip));
  EXPECT_GE(hip_lo, -20.0);
  EXPECT_LE(hip_lo, 0.0);
  EXPECT_GE(hip_hi, 25.0);
  EXPECT_LE(hip_hi, 45.0);
  // lfemur rx, nearly the sagittal hip angle (flexion negative there), spans -29..+18: about 47 degrees
  // (the pelvis-frame hip measures -18.7..+28.6).
  EXPECT_NEAR(hip_hi - hip_lo, 47.0, 6.0);
  const auto [shoulder_lo, shoulder_hi] = range(t.angle(Channel::kShoulder));
  EXPECT_GE(shoulder_hi - shoulder_lo, 5.0);  // a small but present arm swing
  EXPECT_GE(shoulder_lo, -30.0);
  EXPECT_LE(shoulder_hi, 40.0);
  const auto [elbow_lo, elbow_hi] = range(t.angle(Channel::kElbow));
  // rradius rx (the elbow's only dof) spans 21..33 degrees; the 3-D elbow angle is exactly that bend.
  EXPECT_GE(elbow_lo, 10.0);
  EXPECT_LE(elbow_hi, 40.0);
  const std::vector<double> raw = raw_first_value(read_all(kAmc), "rradius");
  for (std::size_t i = 0; i < raw.size(); ++i) EXPECT_NEAR(t.angle(Channel::kElbow)[i], raw[i], 1e-9);
}

TEST(AmcCmu, SidesDifferButHaveSimilarRanges) {
  LoadOptions left_arm;
  left_arm.side = Side::kLeftArmRightLeg;
  const Trial a = read_amc(kAmc, {});
  const Trial b = read_amc(kAmc, left_arm);
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    EXPECT_NE(a.angles_deg[c], b.angles_deg[c]) << kChannelNames[c];
    const auto [a_lo, a_hi] = range(a.angles_deg[c]);
    const auto [b_lo, b_hi] = range(b.angles_deg[c]);
    EXPECT_NEAR(a_hi - a_lo, b_hi - b_lo, 15.0) << kChannelNames[c];
  }
  const std::vector<double> raw = raw_first_value(read_all(kAmc), "rtibia");
  for (std::size_t i = 0; i < raw.size(); ++i) EXPECT_NEAR(b.angle(Channel::kKnee)[i], raw[i], 3.0);
}

TEST(AmcCmu, JointMapOverridesBones) {
  // Pointing the leg roles at the right leg gives the right leg of the other side selection.
  LoadOptions right_leg;
  right_leg.joint_map = {{"hip", "rfemur"}, {"knee", "rfemur"}, {"ankle", "rtibia"}};
  LoadOptions left_arm;
  left_arm.side = Side::kLeftArmRightLeg;
  const Trial mapped = read_amc(kAmc, right_leg);
  const Trial other = read_amc(kAmc, left_arm);
  EXPECT_EQ(mapped.angle(Channel::kHip), other.angle(Channel::kHip));
  EXPECT_EQ(mapped.angle(Channel::kKnee), other.angle(Channel::kKnee));
  EXPECT_EQ(mapped.angle(Channel::kShoulder), read_amc(kAmc, {}).angle(Channel::kShoulder));
}

TEST(AmcCmu, JointMapToAMissingBoneNamesIt) {
  LoadOptions options;
  options.joint_map = {{"elbow", "rhumerous"}};
  try {
    read_amc(kAmc, options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(kAmc, 0), 0u) << m;
    EXPECT_NE(m.find("role 'elbow'"), std::string::npos) << m;
    EXPECT_NE(m.find("'rhumerous'"), std::string::npos) << m;
    EXPECT_NE(m.find("rhumerus"), std::string::npos) << "lists the bones: " << m;
  }
  options.joint_map = {{"elbows", "rhumerus"}};
  EXPECT_THROW(read_amc(kAmc, options), InputError);
}

TEST(AmcCmu, ThoraxFallsBackToTheLowerNeck) {
  // thorax role = end of 'thorax' or, without that bone, start of 'lowerneck': the same point.
  const std::string asf = replace_all(read_all(kAsf), "thorax", "chest");
  const std::string amc = replace_all(read_all(kAmc), "thorax", "chest");
  const fs::path dir = fresh_dir("thorax_fallback");
  write_file(dir / "35_01.amc", amc);
  write_file(dir / "35.asf", asf);
  const Trial renamed = read_amc((dir / "35_01.amc").string(), {});
  const Trial original = read_amc(kAmc, {});
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    for (std::size_t i = 0; i < original.size(); ++i) {
      EXPECT_NEAR(renamed.angles_deg[c][i], original.angles_deg[c][i], 1e-9);
    }
  }
}

TEST(AmcCmu, LfLineEndingsReadTheSameAsCrlf) {
  const fs::path dir = fresh_dir("lf");
  write_file(dir / "35_01.amc", replace_all(read_all(kAmc), "\r\n", "\n"));
  write_file(dir / "35.asf", replace_all(read_all(kAsf), "\r\n", "\n"));
  EXPECT_EQ(read_amc((dir / "35_01.amc").string(), {}).angles_deg, read_amc(kAmc, {}).angles_deg);
}

// Rewrites every rotation value of an AMC in radians (the root's first three values are translations).
std::string amc_in_radians(const std::string& amc) {
  std::istringstream in(amc);
  std::ostringstream out;
  out << std::setprecision(17);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream fields(line);
    std::string name;
    fields >> name;
    if (name == ":DEGREES") continue;
    const bool bone_line = !name.empty() && std::isalpha(static_cast<unsigned char>(name[0]));
    if (!bone_line) {
      out << line << "\n";
      continue;
    }
    out << name;
    double value = 0.0;
    for (int i = 0; fields >> value; ++i)
      out << " " << ((name == "root" && i < 3) ? value : value * kPi / 180.0);
    out << "\n";
  }
  return out.str();
}

TEST(AmcCmu, AmcWithoutDegreesIsInRadians) {
  const fs::path dir = fresh_dir("radians");
  write_file(dir / "35_01.amc", amc_in_radians(read_all(kAmc)));
  fs::copy_file(kAsf, dir / "35.asf");
  const Trial radians = read_amc((dir / "35_01.amc").string(), {});
  const Trial degrees = read_amc(kAmc, {});
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    for (std::size_t i = 0; i < degrees.size(); ++i) {
      EXPECT_NEAR(radians.angles_deg[c][i], degrees.angles_deg[c][i], 1e-6);
    }
  }
}

// --- Finding the ASF -------------------------------------------------------------------------------------

TEST(AsfLookup, PrefixBeforeUnderscoreIsTriedFirst) {
  const fs::path dir = fresh_dir("lookup_prefix");
  fs::copy_file(kAmc, dir / "35_01.amc");
  fs::copy_file(kAsf, dir / "35.asf");
  write_file(dir / "other.asf", "not a skeleton");
  EXPECT_EQ(read_amc((dir / "35_01.amc").string(), {}).size(), 358u);
}

TEST(AsfLookup, TheOnlyAsfInTheFolderIsUsed) {
  const fs::path dir = fresh_dir("lookup_only");
  fs::copy_file(kAmc, dir / "walk_fast.amc");
  fs::copy_file(kAsf, dir / "subject.ASF");
  EXPECT_EQ(read_amc((dir / "walk_fast.amc").string(), {}).size(), 358u);
}

TEST(AsfLookup, AsfPathOptionWins) {
  const fs::path dir = fresh_dir("lookup_option");
  fs::copy_file(kAmc, dir / "35_01.amc");
  write_file(dir / "35.asf", "broken");
  LoadOptions options;
  options.asf_path = kAsf;
  EXPECT_EQ(read_amc((dir / "35_01.amc").string(), options).size(), 358u);
  options.asf_path = (dir / "missing.asf").string();
  try {
    read_amc((dir / "35_01.amc").string(), options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.asf' (asf_path) does not exist"), std::string::npos)
        << e.what();
  }
}

TEST(AsfLookup, NoAsfSaysWhatWasTried) {
  const fs::path dir = fresh_dir("lookup_none");
  fs::copy_file(kAmc, dir / "35_01.amc");
  const std::string amc = (dir / "35_01.amc").string();
  try {
    read_amc(amc, {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(amc, 0), 0u) << m;
    EXPECT_NE(m.find((dir / "35.asf").string() + "' does not exist"), std::string::npos) << m;
    EXPECT_NE(m.find("no .asf file"), std::string::npos) << m;
  }
  write_file(dir / "a.asf", "");
  write_file(dir / "b.asf", "");
  try {
    read_amc(amc, {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("2 .asf files"), std::string::npos) << m;
    EXPECT_NE(m.find("a.asf"), std::string::npos) << m;
  }
}

// --- Planted skeleton ------------------------------------------------------------------------------------

// A standing CMU-named skeleton in a Y-up world: x is the person's left, so the body faces +z. Bones hang
// or rise along y with identity `axis`, so a bone's rx is a rotation about the lateral axis: rx < 0 swings
// a hanging bone forward.
struct PlantedBone {
  std::string name, parent;
  std::string direction;
  double length;
  std::string dof;
};

const std::vector<PlantedBone> kBones = {
    {"lhipjoint", "root", "1 0 0", 10, ""},
    {"lfemur", "lhipjoint", "0 -1 0", 40, "rx ry rz"},
    {"ltibia", "lfemur", "0 -1 0", 40, "rx"},
    {"rhipjoint", "root", "-1 0 0", 10, ""},
    {"rfemur", "rhipjoint", "0 -1 0", 40, "rx ry rz"},
    {"rtibia", "rfemur", "0 -1 0", 40, "rx"},
    {"lowerback", "root", "0 1 0", 20, ""},
    {"thorax", "lowerback", "0 1 0", 30, "rx ry rz"},
    {"lclavicle", "thorax", "1 0 0", 18, ""},
    {"lhumerus", "lclavicle", "0 -1 0", 30, "rx ry rz"},
    {"lradius", "lhumerus", "0 -1 0", 25, "rx"},
    {"rclavicle", "thorax", "-1 0 0", 18, ""},
    {"rhumerus", "rclavicle", "0 -1 0", 30, "rx ry rz"},
    {"rradius", "rhumerus", "0 -1 0", 25, "rx"},
};

// `axis` and `dof` lines per bone can be overridden to probe the rotation conventions.
struct PlantedOverrides {
  std::map<std::string, std::string> axis;  // "x y z ORDER"
  std::map<std::string, std::string> dof;
};

std::string planted_asf(const PlantedOverrides& o = {}) {
  std::ostringstream out;
  out << ":version 1.10\n:name planted\n:units\n  mass 1.0\n  length 1.0\n  angle deg\n:documentation\n"
      << "  standing, facing +z\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n"
      << "  orientation 0 0 0\n:bonedata\n";
  int id = 1;
  for (const PlantedBone& b : kBones) {
    const auto axis = o.axis.find(b.name);
    const auto dof = o.dof.find(b.name);
    out << "  begin\n    id " << id++ << "\n    name " << b.name << "\n    direction " << b.direction
        << "\n    length " << b.length << "\n    axis " << (axis != o.axis.end() ? axis->second : "0 0 0 XYZ")
        << "\n";
    const std::string dofs = dof != o.dof.end() ? dof->second : b.dof;
    if (!dofs.empty()) {
      out << "    dof " << dofs << "\n    limits (-180 180)\n";
      for (std::size_t n = std::count(dofs.begin(), dofs.end(), ' '); n > 0; --n)
        out << "           (-180 180)\n";
    }
    out << "  end\n";
  }
  out << ":hierarchy\n  begin\n";
  for (const std::string parent : {"root", "lhipjoint", "lfemur", "rhipjoint", "rfemur", "lowerback",
                                   "thorax", "lclavicle", "lhumerus", "rclavicle", "rhumerus"}) {
    out << "    " << parent;
    for (const PlantedBone& b : kBones) {
      if (b.parent == parent) out << " " << b.name;
    }
    out << "\n";
  }
  out << "  end\n";
  return out.str();
}

// One frame; every bone with dofs gets zeros unless `values` says otherwise.
std::string planted_amc(const std::map<std::string, std::string>& values, const PlantedOverrides& o = {},
                        int frames = 1) {
  std::ostringstream out;
  out << "#!OML:ASF planted.asf\n:FULLY-SPECIFIED\n:DEGREES\n";
  for (int f = 1; f <= frames; ++f) {
    out << f << "\n";
    const auto root = values.find("root");
    out << "root " << (root != values.end() ? root->second : "0 0 0 0 0 0") << "\n";
    for (const PlantedBone& b : kBones) {
      const auto dof = o.dof.find(b.name);
      const std::string dofs = dof != o.dof.end() ? dof->second : b.dof;
      if (dofs.empty()) continue;
      const auto given = values.find(b.name);
      std::string zeros = "0";
      for (std::size_t n = std::count(dofs.begin(), dofs.end(), ' '); n > 0; --n) zeros += " 0";
      out << b.name << " " << (given != values.end() ? given->second : zeros) << "\n";
    }
  }
  return out.str();
}

std::array<double, 4> planted_angles(const std::string& name,
                                     const std::map<std::string, std::string>& values,
                                     const PlantedOverrides& o = {}, const LoadOptions& options = {}) {
  const fs::path dir = fresh_dir(name);
  write_file(dir / "planted.asf", planted_asf(o));
  write_file(dir / "planted.amc", planted_amc(values, o));
  const Trial t = read_amc((dir / "planted.amc").string(), options);
  EXPECT_EQ(t.size(), 1u);
  return {t.angles_deg[0][0], t.angles_deg[1][0], t.angles_deg[2][0], t.angles_deg[3][0]};
}

void expect_angles(const std::array<double, 4>& actual, const std::array<double, 4>& expected) {
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(actual[i], expected[i], 1e-9) << kChannelNames[i];
}

TEST(AmcPlanted, StandingIsZero) { expect_angles(planted_angles("standing", {}), {0, 0, 0, 0}); }

TEST(AmcPlanted, DofsGiveTheJointAngles) {
  expect_angles(
      planted_angles("dofs",
                     {{"rhumerus", "-30 0 0"}, {"rradius", "-45"}, {"lfemur", "-20 0 0"}, {"ltibia", "20"}}),
      {30, 45, 20, 20});
  LoadOptions left_arm;
  left_arm.side = Side::kLeftArmRightLeg;
  expect_angles(planted_angles("dofs_left", {{"lhumerus", "-10 0 0"}, {"rfemur", "15 0 0"}, {"rtibia", "40"}},
                               {}, left_arm),
                {10, 0, -15, 40});
}

TEST(AmcPlanted, RootPoseDoesNotChangeAngles) {
  expect_angles(planted_angles("root_pose", {{"root", "12 34 -56 10 90 -20"}, {"rhumerus", "-30 0 0"}}),
                {30, 0, 0, 0});
}

TEST(AmcPlanted, AxisFrameConjugatesTheDofRotation) {
  // axis 0 90 0: the bone's local z is the global x (lateral) axis, so its rz swings it in the sagittal
  // plane. R = C * M * C^-1 gives +30 for rz = -30; the wrong conjugation (C^-1 * M * C) would give -30.
  PlantedOverrides o;
  o.axis = {{"rhumerus", "0 90 0 XYZ"}};
  o.dof = {{"rhumerus", "rz"}};
  EXPECT_NEAR(planted_angles("axis_conjugation", {{"rhumerus", "-30"}}, o)[0], 30.0, 1e-9);
}

TEST(AmcPlanted, AxisOrderIsTheOrderRotationsApply) {
  // 90 90 0 ZYX (X applied last) maps local z to global x: rz swings the arm forward. In XYZ order the
  // same angles map local z to the vertical: rz spins the hanging arm about itself, no flexion.
  PlantedOverrides zyx;
  zyx.axis = {{"rhumerus", "90 90 0 ZYX"}};
  zyx.dof = {{"rhumerus", "rz"}};
  EXPECT_NEAR(planted_angles("axis_zyx", {{"rhumerus", "-30"}}, zyx)[0], 30.0, 1e-9);
  PlantedOverrides xyz = zyx;
  xyz.axis = {{"rhumerus", "90 90 0 XYZ"}};
  EXPECT_NEAR(planted_angles("axis_xyz", {{"rhumerus", "-30"}}, xyz)[0], 0.0, 1e-9);
}

TEST(AmcPlanted, DofsApplyInTheirListedOrder) {
  // rx first, then rz 90: the forward-swung arm is turned to horizontal-forward-outward: 90 degrees.
  // rz first: the arm points straight sideways, then rx spins it about itself: no sagittal angle.
  PlantedOverrides xz;
  xz.dof = {{"rhumerus", "rx rz"}};
  EXPECT_NEAR(planted_angles("dof_order_xz", {{"rhumerus", "-30 90"}}, xz)[0], 90.0, 1e-9);
  PlantedOverrides zx;
  zx.dof = {{"rhumerus", "rz rx"}};
  EXPECT_TRUE(std::isnan(planted_angles("dof_order_zx", {{"rhumerus", "90 -30"}}, zx)[0]));
}

TEST(AmcPlanted, RadianAsfAxisAngles) {
  PlantedOverrides o;
  o.axis = {{"rhumerus", "0 1.5707963267948966 0 XYZ"}};
  o.dof = {{"rhumerus", "rz"}};
  const fs::path dir = fresh_dir("asf_radians");
  write_file(dir / "planted.asf", replace_first(planted_asf(o), "angle deg", "angle rad"));
  write_file(dir / "planted.amc", planted_amc({{"rhumerus", "-30"}}, o));
  EXPECT_NEAR(read_amc((dir / "planted.amc").string(), {}).angles_deg[0][0], 30.0, 1e-9);
}

// --- Bad input -------------------------------------------------------------------------------------------

TEST(AmcBadInput, TruncatedMidFrame) {
  const std::string amc = read_all(kAmc);
  const std::string asf = read_all(kAsf);
  const std::size_t last_frame = amc.rfind("\n358\r\n");
  ASSERT_NE(last_frame, std::string::npos);
  const std::size_t after_rfemur = amc.find('\n', amc.find("rfemur", last_frame)) + 1;
  std::string message = load_error("truncated_bones", amc.substr(0, after_rfemur), asf);
  EXPECT_NE(
      message.find("frame 358 has no line for bone(s) lfemur, ltibia, lfoot, ltoes, rtibia, rfoot, rtoes"),
      std::string::npos)
      << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  EXPECT_NE(message.find(".amc:"), std::string::npos) << "names the frame's line: " << message;

  message = load_error("truncated_midline", amc.substr(0, amc.find("lfemur", last_frame) + 12), asf);
  EXPECT_NE(message.find("frame 358: bone 'lfemur' has 1 values, its dof in the skeleton lists 3 (rx ry rz)"),
            std::string::npos)
      << message;
  for (const std::size_t cut : {std::size_t{0}, std::size_t{30}, std::size_t{50}, std::size_t{51}}) {
    EXPECT_NE(load_error("truncated_header", amc.substr(0, cut), asf), "") << cut;
  }
}

TEST(AmcBadInput, UnknownBone) {
  const std::string message =
      load_error("unknown_bone", replace_first(read_all(kAmc), "rradius", "rradios"), read_all(kAsf));
  EXPECT_NE(message.find(".amc:14: frame 1: bone 'rradios' is not in the skeleton"), std::string::npos)
      << message;
}

TEST(AmcBadInput, BadDofCount) {
  const std::string message = load_error(
      "dof_count", replace_first(read_all(kAmc), "rradius 31.043", "rradius 31.043 2"), read_all(kAsf));
  EXPECT_NE(message.find(":14: frame 1: bone 'rradius' has 2 values, its dof in the skeleton lists 1 (rx)"),
            std::string::npos)
      << message;
}

TEST(AmcBadInput, NonNumericValue) {
  const std::string message = load_error(
      "non_numeric", replace_first(read_all(kAmc), "ltibia 22.5608", "ltibia 22,5608"), read_all(kAsf));
  EXPECT_NE(message.find(":31: frame 1, bone 'ltibia' rx: '22,5608' is not a finite number"),
            std::string::npos)
      << message;
}

TEST(AmcBadInput, FramesOutOfSequenceOrAbsent) {
  const std::string amc = read_all(kAmc);
  const std::string asf = read_all(kAsf);
  EXPECT_NE(load_error("sequence", replace_first(amc, "\n2\r\n", "\n3\r\n"), asf)
                .find("frame number 3 follows frame 1"),
            std::string::npos);
  EXPECT_NE(load_error("no_frames", "#!OML:ASF\r\n:FULLY-SPECIFIED\r\n:DEGREES\r\n", asf).find("no frames"),
            std::string::npos);
  EXPECT_NE(load_error("bone_before_frame", replace_first(amc, ":DEGREES\r\n1\r\n", ":DEGREES\r\n"), asf)
                .find("expected a frame number, got 'root'"),
            std::string::npos);
  EXPECT_NE(load_error("duplicate_bone", replace_first(amc, "rradius 31.043", "rtibia 31.043"), asf)
                .find("bone 'rtibia' appears twice"),
            std::string::npos);
}

TEST(AmcBadInput, BadRate) {
  LoadOptions options;
  options.amc_rate_hz = 0.0;
  EXPECT_THROW(read_amc(kAmc, options), InputError);
}

TEST(AsfBadInput, MalformedSkeleton) {
  const std::string amc = read_all(kAmc);
  const std::string asf = read_all(kAsf);
  const std::map<std::string, std::pair<std::string, std::string>> cases = {
      {"unknown_dof", {"dof rx ry rz", "dof rx ry rq"}},
      {"translation_dof", {"dof rx ry rz", "dof rx ry tz"}},
      {"bad_length", {"length 7.41015", "length seven"}},
      {"negative_length", {"length 7.41015", "length -7.41015"}},
      {"short_direction", {"direction 0.34202 -0.939693 0", "direction 0.34202 -0.939693"}},
      {"bad_axis_order", {"axis 0 0 20  XYZ", "axis 0 0 20  XYY"}},
      {"bad_angle_unit", {"angle deg", "angle grad"}},
      {"unknown_field", {"length 7.41015", "lenght 7.41015"}},
      {"missing_end", {"  end\r\n  begin\r\n     id 2", "  begin\r\n     id 2"}},
      {"duplicate_name", {"name lfemur", "name lhipjoint"}},
      {"hierarchy_unknown", {"lfemur ltibia", "lfemur lshin"}},
      {"two_parents", {"lfemur ltibia", "lfemur ltibia lfoot"}},
      {"no_parent", {"    lfemur ltibia\r\n", ""}},
      {"no_hierarchy", {":hierarchy", ":hierarchies"}},
      {"no_root", {":root", ":rooot"}},
      {"not_a_section", {":version 1.10", "version 1.10"}},
  };
  for (const auto& [name, edit] : cases) {
    const std::string message = load_error(name, amc, replace_first(asf, edit.first, edit.second));
    EXPECT_NE(message, "") << name;
    EXPECT_NE(message.find("35.asf"), std::string::npos) << name << ": " << message;
  }
}

TEST(AsfBadInput, CycleInHierarchy) {
  // ltibia becomes lfemur's parent as well as its child: neither is reachable from the root.
  const std::string asf = replace_first(replace_first(read_all(kAsf), "    lhipjoint lfemur\r\n", ""),
                                        "ltibia lfoot", "ltibia lfoot lfemur");
  const std::string message = load_error("cycle", read_all(kAmc), asf);
  EXPECT_NE(message.find("not connected to the root"), std::string::npos) << message;
}

TEST(AsfBadInput, EveryByteMutationIsAnInputErrorOrLoads) {
  // Poor man's fuzzing of the skeleton and of a two-frame motion: bytes replaced by characters that open
  // sections or break names and numbers, and prefixes (truncated files).
  const std::string asf = planted_asf();
  const std::string amc = planted_amc({}, {}, 2);
  const fs::path dir = fresh_dir("fuzz");
  const std::string amc_path = (dir / "planted.amc").string();
  auto load_survives = [&](const fs::path& path, const std::string& text) {
    write_file(path, text);
    try {
      read_amc(amc_path, {});
    } catch (const InputError&) {
    }
  };
  write_file(amc_path, amc);
  for (std::size_t i = 0; i < asf.size(); i += 3) {
    std::string mutated = asf;
    mutated[i] = (i % 2 == 0) ? ':' : 'x';
    load_survives(dir / "planted.asf", mutated);
    load_survives(dir / "planted.asf", asf.substr(0, i));
  }
  write_file(dir / "planted.asf", asf);
  // An AMC has no frame count: cut right after frame 1 it is a valid one-frame file.
  const std::size_t end_of_frame_one = amc.find("\n2\n");
  for (std::size_t i = 0; i < amc.size(); ++i) {
    std::string mutated = amc;
    mutated[i] = (i % 2 == 0) ? '\n' : 'x';
    load_survives(amc_path, mutated);
    if (i + 2 < amc.size() && i != end_of_frame_one && i != end_of_frame_one + 1) {
      write_file(amc_path, amc.substr(0, i));
      EXPECT_THROW(read_amc(amc_path, {}), InputError) << "prefix of " << i << " bytes";
    }
  }
}

TEST(AsfPresets, CandidatesFollowTheSide) {
  auto right_arm = asf_role_candidates(Side::kRightArmLeftLeg);
  EXPECT_EQ(right_arm.size(), kRoleCount);
  EXPECT_EQ(right_arm["shoulder"].front().bone, "rhumerus");
  EXPECT_FALSE(right_arm["shoulder"].front().at_end);
  EXPECT_EQ(right_arm["knee"].front().bone, "lfemur");
  EXPECT_TRUE(right_arm["knee"].front().at_end);
  auto left_arm = asf_role_candidates(Side::kLeftArmRightLeg);
  EXPECT_EQ(left_arm["wrist"].front().bone, "lradius");
  EXPECT_EQ(left_arm["ankle"].front().bone, "rtibia");
  EXPECT_EQ(left_arm["left_hip"].front().bone, "lhipjoint");
}

}  // namespace
}  // namespace rehab::io
