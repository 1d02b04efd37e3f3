// Acclaim ASF/AMC reader (the CMU motion capture database format): skeleton, motion, forward kinematics.
//
// The ASF gives each bone its rest direction and length in global coordinates, its local frame (`axis`,
// Euler angles) and its degrees of freedom; the AMC gives, per frame, one line per bone with the values of
// its dofs. Forward kinematics, per the Acclaim convention:
//   C = rotation of `axis x y z ORDER`, M = rotation of the frame's dof values in dof order,
//   R_bone = R_parent * C * M * C^-1,   bone end = bone start + R_bone * direction * length,
// where a rotation built "in order XYZ" applies X first (C = Rz * Ry * Rx on column vectors).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "rehab/io/formats.hpp"
#include "rehab/io/skeleton.hpp"
#include "role_points.hpp"
#include "text_input.hpp"

namespace rehab::io {

std::map<std::string, std::vector<AsfBonePoint>> asf_role_candidates(Side side) {
  const bool right_arm = side == Side::kRightArmLeftLeg;
  const std::string arm = right_arm ? "r" : "l";
  const std::string leg = right_arm ? "l" : "r";
  return {
      {"pelvis", {{"root", false}}},
      {"thorax", {{"thorax", true}, {"lowerneck", false}}},  // the neck base either way
      {"left_hip", {{"lhipjoint", true}}},
      {"right_hip", {{"rhipjoint", true}}},
      {"shoulder", {{arm + "humerus", false}}},
      {"elbow", {{arm + "humerus", true}}},
      {"wrist", {{arm + "radius", true}}},
      {"hip", {{leg + "femur", false}}},
      {"knee", {{leg + "femur", true}}},
      {"ankle", {{leg + "tibia", true}}},
  };
}

namespace {

namespace fs = std::filesystem;
using detail::fail;
using detail::fail_at;
using detail::quote_text;
using detail::TextFile;

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr std::size_t kRoot = 0;  // the root is bone 0 of every skeleton

// ---------------------------------------------------------------------------------------------------------
// Rotations

enum class Dof { kRx, kRy, kRz, kTx, kTy, kTz, kLength };

std::optional<Dof> parse_dof(std::string_view text) {
  static const std::array<std::pair<std::string_view, Dof>, 7> kNames = {{
      {"rx", Dof::kRx},
      {"ry", Dof::kRy},
      {"rz", Dof::kRz},
      {"tx", Dof::kTx},
      {"ty", Dof::kTy},
      {"tz", Dof::kTz},
      {"l", Dof::kLength},
  }};
  std::string lower(text);
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const auto& [name, dof] : kNames) {
    if (lower == name) return dof;
  }
  return std::nullopt;
}

const char* dof_name(Dof dof) {
  static const std::array<const char*, 7> kNames = {"rx", "ry", "rz", "tx", "ty", "tz", "l"};
  return kNames[static_cast<std::size_t>(dof)];
}

bool is_rotation(Dof dof) { return dof <= Dof::kRz; }
bool is_translation(Dof dof) { return dof >= Dof::kTx && dof <= Dof::kTz; }
int axis_of(Dof dof) { return static_cast<int>(dof) % 3; }

Eigen::Matrix3d axis_rotation(int axis, double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

// An Euler order such as "XYZ" (any case): the axes in the order they are applied.
std::optional<std::array<int, 3>> parse_euler_order(std::string_view text) {
  if (text.size() != 3) return std::nullopt;
  std::array<int, 3> order{};
  std::array<bool, 3> seen{};
  for (std::size_t i = 0; i < 3; ++i) {
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(text[i])));
    if (c < 'X' || c > 'Z') return std::nullopt;
    order[i] = c - 'X';
    if (seen[static_cast<std::size_t>(order[i])]) return std::nullopt;
    seen[static_cast<std::size_t>(order[i])] = true;
  }
  return order;
}

// Angles are per axis (x, y, z); the first axis of `order` is applied first.
Eigen::Matrix3d euler_rotation(const Eigen::Vector3d& angles_rad, const std::array<int, 3>& order) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (int axis : order) r = axis_rotation(axis, angles_rad[axis]) * r;
  return r;
}

// ---------------------------------------------------------------------------------------------------------
// ASF skeleton

struct AsfBone {
  std::string name;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // unit, global, rest pose
  double length = 0.0;
  Eigen::Vector3d axis_angles = Eigen::Vector3d::Zero();  // in the ASF's angle unit until finished
  std::array<int, 3> axis_order = {0, 1, 2};
  Eigen::Matrix3d axis = Eigen::Matrix3d::Identity();  // C
  std::vector<Dof> dofs;                               // the root's are its `order`
  int parent = -1;
  std::size_t line = 0;  // where it is defined, for messages
};

struct AsfSkeleton {
  std::string path;
  std::vector<AsfBone> bones;         // bones[kRoot] is the root
  std::vector<std::size_t> fk_order;  // parents before children
  Eigen::Vector3d root_position = Eigen::Vector3d::Zero();
  std::unordered_map<std::string, std::size_t> index;

  std::optional<std::size_t> find(const std::string& name) const {
    const auto it = index.find(name);
    if (it == index.end()) return std::nullopt;
    return it->second;
  }
  std::string bone_names() const {
    std::vector<std::string> names;
    for (const AsfBone& b : bones) names.push_back(b.name);
    return detail::join(names);
  }
};

bool is_section(const std::vector<std::string_view>& fields) {
  return !fields.empty() && fields[0].front() == ':';
}

bool is_comment_or_blank(const std::vector<std::string_view>& fields) {
  return fields.empty() || fields[0].front() == '#';
}

class AsfParser {
 public:
  explicit AsfParser(const TextFile& file) : file_(file) {
    AsfBone root;
    root.name = "root";
    skeleton_.path = file.path;
    skeleton_.bones.push_back(root);
    skeleton_.index["root"] = kRoot;
  }

  AsfSkeleton parse() {
    while (line_ < file_.lines.size()) {
      const std::vector<std::string_view> fields = fields_at(line_);
      if (is_comment_or_blank(fields)) {
        ++line_;
        continue;
      }
      if (!is_section(fields)) fail_here("expected a ':' section keyword, got " + quote_text(fields[0]));
      const std::string_view section = fields[0];
      ++line_;
      if (section == ":units") {
        parse_units();
      } else if (section == ":root") {
        parse_root();
      } else if (section == ":bonedata") {
        parse_bonedata();
      } else if (section == ":hierarchy") {
        parse_hierarchy();
      } else {
        skip_section();  // :version, :name, :documentation and extensions carry nothing the angles need
      }
    }
    finish();
    return std::move(skeleton_);
  }

 private:
  std::vector<std::string_view> fields_at(std::size_t line) const {
    return detail::split_fields(file_.lines[line]);
  }

  [[noreturn]] void fail_here(const std::string& message) const { fail_at(file_, line_, message); }

  // Lines of the current section up to the next ':' keyword; comments and blank lines skipped.
  bool next_section_line(std::vector<std::string_view>* fields) {
    while (line_ < file_.lines.size()) {
      *fields = fields_at(line_);
      if (is_section(*fields)) return false;
      if (!is_comment_or_blank(*fields)) return true;
      ++line_;
    }
    return false;
  }

  void skip_section() {
    std::vector<std::string_view> fields;
    while (next_section_line(&fields)) ++line_;
  }

  double number(const std::vector<std::string_view>& fields, std::size_t i, const std::string& what) const {
    double value = 0.0;
    if (i >= fields.size()) fail_here(what + ": missing value");
    if (!detail::parse_finite_double(fields[i], &value)) {
      fail_here(what + ": " + quote_text(fields[i]) + " is not a finite number");
    }
    return value;
  }

  Eigen::Vector3d vector3(const std::vector<std::string_view>& fields, const std::string& what) const {
    if (fields.size() < 4) fail_here(what + " needs 3 numbers, got " + std::to_string(fields.size() - 1));
    return {number(fields, 1, what + " x"), number(fields, 2, what + " y"), number(fields, 3, what + " z")};
  }

  void expect_field_count(const std::vector<std::string_view>& fields, std::size_t count,
                          const std::string& what) const {
    if (fields.size() != count) {
      fail_here(what + " takes " + std::to_string(count - 1) + " value(s), got " +
                std::to_string(fields.size() - 1));
    }
  }

  void parse_units() {
    std::vector<std::string_view> fields;
    while (next_section_line(&fields)) {
      if (fields[0] == "angle") {
        expect_field_count(fields, 2, ":units angle");
        if (fields[1] == "deg") {
          angle_to_rad_ = kDegToRad;
        } else if (fields[1] == "rad") {
          angle_to_rad_ = 1.0;
        } else {
          fail_here(":units angle must be 'deg' or 'rad', got " + quote_text(fields[1]));
        }
      } else if (fields[0] == "length" || fields[0] == "mass") {
        // Lengths scale every point alike, so the angles do not depend on them; still a unit must be sane.
        expect_field_count(fields, 2, ":units " + std::string(fields[0]));
        if (!(number(fields, 1, ":units " + std::string(fields[0])) > 0.0)) {
          fail_here(":units " + std::string(fields[0]) + " must be > 0");
        }
      }
      ++line_;
    }
  }

  void parse_root() {
    has_root_ = true;
    AsfBone& root = skeleton_.bones[kRoot];
    root.line = line_ - 1;
    std::vector<std::string_view> fields;
    while (next_section_line(&fields)) {
      if (fields[0] == "order") {
        root.dofs = parse_dofs(fields, "root order", /*allow_translation=*/true);
      } else if (fields[0] == "axis") {
        expect_field_count(fields, 2, ":root axis");
        root.axis_order = euler_order(fields[1], ":root axis");
      } else if (fields[0] == "position") {
        expect_field_count(fields, 4, ":root position");
        skeleton_.root_position = vector3(fields, ":root position");
      } else if (fields[0] == "orientation") {
        expect_field_count(fields, 4, ":root orientation");
        root.axis_angles = vector3(fields, ":root orientation");
      } else {
        fail_here("unknown :root field " + quote_text(fields[0]));
      }
      ++line_;
    }
  }

  std::array<int, 3> euler_order(std::string_view text, const std::string& what) const {
    const std::optional<std::array<int, 3>> order = parse_euler_order(text);
    if (!order) fail_here(what + ": " + quote_text(text) + " is not an axis order such as XYZ");
    return *order;
  }

  std::vector<Dof> parse_dofs(const std::vector<std::string_view>& fields, const std::string& what,
                              bool allow_translation) const {
    std::vector<Dof> dofs;
    for (std::size_t i = 1; i < fields.size(); ++i) {
      const std::optional<Dof> dof = parse_dof(fields[i]);
      if (!dof) fail_here(what + ": unknown dof " + quote_text(fields[i]) + " (expected rx ry rz tx ty tz)");
      // Only the root translates in the skeletons this reads; a translating or stretching bone has no
      // agreed meaning across Acclaim exporters, so refuse it rather than guess.
      if (!is_rotation(*dof) && !(allow_translation && is_translation(*dof))) {
        fail_here(what + ": dof " + quote_text(fields[i]) + " is not supported (only rotations on bones)");
      }
      if (std::find(dofs.begin(), dofs.end(), *dof) != dofs.end()) {
        fail_here(what + ": dof " + quote_text(fields[i]) + " repeated");
      }
      dofs.push_back(*dof);
    }
    return dofs;
  }

  void parse_bonedata() {
    std::vector<std::string_view> fields;
    while (next_section_line(&fields)) {
      if (fields[0] != "begin" || fields.size() != 1)
        fail_here("expected 'begin' of a bone, got " + quote_text(fields[0]));
      ++line_;
      parse_bone();
    }
  }

  void parse_bone() {
    const std::size_t begin_line = line_ - 1;
    AsfBone bone;
    bone.line = begin_line;
    bool has_direction = false, has_length = false, has_axis = false;
    std::vector<std::string_view> fields;
    for (;;) {
      if (!next_section_line(&fields)) {
        fail_at(file_, begin_line, "bone block has no 'end' (" + end_of_block_reason() + ")");
      }
      const std::string_view key = fields[0];
      const std::string what =
          "bone " +
          (bone.name.empty() ? "at line " + std::to_string(begin_line + 1) : "'" + bone.name + "'") + " " +
          std::string(key);
      if (key == "end") {
        break;
      } else if (key == "begin") {
        fail_here("'begin' inside the bone block started at line " + std::to_string(begin_line + 1) +
                  " (missing 'end')");
      } else if (key == "id" || key == "bodymass" || key == "cofmass") {
        // Not needed for kinematics.
      } else if (key == "name") {
        expect_field_count(fields, 2, "bone name");
        bone.name = std::string(fields[1]);
      } else if (key == "direction") {
        expect_field_count(fields, 4, what);
        bone.direction = vector3(fields, what);
        has_direction = true;
      } else if (key == "length") {
        expect_field_count(fields, 2, what);
        bone.length = number(fields, 1, what);
        if (bone.length < 0.0) fail_here(what + " must be >= 0");
        has_length = true;
      } else if (key == "axis") {
        expect_field_count(fields, 5, what + " (x y z ORDER)");
        bone.axis_angles = vector3(fields, what);
        bone.axis_order = euler_order(fields[4], what);
        has_axis = true;
      } else if (key == "dof") {
        bone.dofs = parse_dofs(fields, what, /*allow_translation=*/false);
      } else if (key == "limits") {
        skip_limit_lines();
        continue;
      } else {
        fail_here("unknown bone field " + quote_text(key));
      }
      ++line_;
    }
    ++line_;  // past 'end'
    add_bone(std::move(bone), begin_line, has_direction && has_length && has_axis);
  }

  std::string end_of_block_reason() const {
    return line_ < file_.lines.size()
               ? "reached " + quote_text(fields_at(line_)[0]) + " at line " + std::to_string(line_ + 1)
               : "reached the end of the file";
  }

  // `limits (lo hi)` continues with one "(lo hi)" line per further dof; they bound the capture, not the FK.
  void skip_limit_lines() {
    ++line_;
    std::vector<std::string_view> fields;
    while (next_section_line(&fields) && fields[0].front() == '(') ++line_;
  }

  void add_bone(AsfBone bone, std::size_t begin_line, bool complete) {
    if (bone.name.empty()) fail_at(file_, begin_line, "bone has no name");
    if (!complete) {
      fail_at(file_, begin_line, "bone '" + bone.name + "' needs direction, length and axis");
    }
    if (skeleton_.find(bone.name)) {
      fail_at(file_, begin_line, "bone name '" + bone.name + "' is used twice (or is the reserved 'root')");
    }
    const double norm = bone.direction.norm();
    if (norm > 0.0) bone.direction /= norm;  // the ASF writes unit vectors; length carries the size
    skeleton_.index[bone.name] = skeleton_.bones.size();
    skeleton_.bones.push_back(std::move(bone));
  }

  void parse_hierarchy() {
    std::vector<std::string_view> fields;
    if (!next_section_line(&fields) || fields[0] != "begin") fail_here(":hierarchy must start with 'begin'");
    ++line_;
    has_hierarchy_ = true;
    for (;;) {
      if (!next_section_line(&fields)) fail_here(":hierarchy has no 'end'");
      ++line_;
      if (fields[0] == "end") return;
      const std::size_t parent = bone_in_hierarchy(fields[0]);
      for (std::size_t i = 1; i < fields.size(); ++i) {
        const std::size_t child = bone_in_hierarchy(fields[i]);
        AsfBone& bone = skeleton_.bones[child];
        if (child == kRoot) fail_at(file_, line_ - 1, ":hierarchy: the root cannot be a child");
        if (bone.parent >= 0)
          fail_at(file_, line_ - 1, ":hierarchy: bone '" + bone.name + "' has two parents");
        bone.parent = static_cast<int>(parent);
      }
    }
  }

  std::size_t bone_in_hierarchy(std::string_view name) const {
    const std::optional<std::size_t> index = skeleton_.find(std::string(name));
    if (!index)
      fail_at(file_, line_ - 1, ":hierarchy names " + quote_text(name) + ", which :bonedata does not define");
    return *index;
  }

  // Converts the axis angles now that the unit is known, and orders the bones for forward kinematics.
  void finish() {
    if (!has_root_) fail(file_.path, "no :root section");
    if (skeleton_.bones.size() > 1 && !has_hierarchy_) fail(file_.path, "no :hierarchy section");
    for (AsfBone& bone : skeleton_.bones) {
      bone.axis = euler_rotation(bone.axis_angles * angle_to_rad_, bone.axis_order);
    }
    std::vector<std::vector<std::size_t>> children(skeleton_.bones.size());
    for (std::size_t b = 1; b < skeleton_.bones.size(); ++b) {
      const AsfBone& bone = skeleton_.bones[b];
      if (bone.parent < 0) fail_at(file_, bone.line, "bone '" + bone.name + "' has no parent in :hierarchy");
      children[static_cast<std::size_t>(bone.parent)].push_back(b);
    }
    // Breadth first from the root; a bone not reached sits on a parent cycle.
    skeleton_.fk_order = {kRoot};
    for (std::size_t i = 0; i < skeleton_.fk_order.size(); ++i) {
      for (std::size_t child : children[skeleton_.fk_order[i]]) skeleton_.fk_order.push_back(child);
    }
    if (skeleton_.fk_order.size() != skeleton_.bones.size()) {
      std::vector<bool> reached(skeleton_.bones.size(), false);
      for (std::size_t b : skeleton_.fk_order) reached[b] = true;
      const auto lost =
          static_cast<std::size_t>(std::find(reached.begin(), reached.end(), false) - reached.begin());
      fail_at(file_, skeleton_.bones[lost].line,
              "bone '" + skeleton_.bones[lost].name + "' is not connected to the root in :hierarchy (cycle)");
    }
  }

  const TextFile& file_;
  std::size_t line_ = 0;
  AsfSkeleton skeleton_;
  double angle_to_rad_ = kDegToRad;  // Acclaim's default, and what CMU writes
  bool has_root_ = false;
  bool has_hierarchy_ = false;
};

// ---------------------------------------------------------------------------------------------------------
// Finding the ASF

bool has_asf_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".asf";
}

// options.asf_path; else `<prefix>.asf` next to the AMC (35_01.amc -> 35.asf); else the only .asf there.
std::string find_asf(const std::string& amc_path, const LoadOptions& options) {
  std::error_code ec;
  if (!options.asf_path.empty()) {
    if (!fs::is_regular_file(options.asf_path, ec)) {
      fail(amc_path, "skeleton file '" + options.asf_path + "' (asf_path) does not exist");
    }
    return options.asf_path;
  }
  const fs::path amc(amc_path);
  const fs::path folder = amc.has_parent_path() ? amc.parent_path() : fs::path(".");
  const std::string stem = amc.stem().string();
  const fs::path by_prefix = folder / (stem.substr(0, stem.find('_')) + ".asf");
  if (fs::is_regular_file(by_prefix, ec)) return by_prefix.string();

  std::vector<std::string> found;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (has_asf_extension(it->path()) && it->is_regular_file(ec)) found.push_back(it->path().string());
  }
  std::sort(found.begin(), found.end());
  if (found.size() == 1) return found.front();
  fail(amc_path,
       "no skeleton: '" + by_prefix.string() + "' does not exist and the folder has " +
           (found.empty() ? "no .asf file"
                          : std::to_string(found.size()) + " .asf files (" + detail::join(found) + ")") +
           "; give the skeleton with asf_path");
}

// ---------------------------------------------------------------------------------------------------------
// Roles

struct RolePoint {
  std::size_t bone = 0;
  bool at_end = false;
};

std::array<RolePoint, kRoleCount> resolve_roles(const std::string& amc_path, const AsfSkeleton& skeleton,
                                                const LoadOptions& options) {
  const auto candidates = asf_role_candidates(options.side);
  std::array<RolePoint, kRoleCount> chosen{};
  for (std::size_t role = 0; role < kRoleCount; ++role) {
    std::vector<AsfBonePoint> looked_for = candidates.at(kSkeletonRoles[role]);
    const auto mapped = options.joint_map.find(kSkeletonRoles[role]);
    if (mapped != options.joint_map.end()) looked_for = {{mapped->second, looked_for.front().at_end}};
    std::optional<std::size_t> bone;
    for (const AsfBonePoint& point : looked_for) {
      bone = skeleton.find(point.bone);
      if (bone) {
        chosen[role] = {*bone, point.at_end};
        break;
      }
    }
    if (!bone) {
      std::vector<std::string> names;
      for (const AsfBonePoint& p : looked_for)
        names.push_back(std::string(p.at_end ? "end" : "start") + " of '" + p.bone + "'");
      fail(amc_path, "no bone for role '" + std::string(kSkeletonRoles[role]) + "': looked for " +
                         detail::join(names, " or ") +
                         (mapped != options.joint_map.end() ? " (from joint_map)" : "") + "; " +
                         skeleton.path + " has bones " + skeleton.bone_names() + ". Map it with joint_map " +
                         kSkeletonRoles[role] + "=<bone>");
    }
  }
  return chosen;
}

// ---------------------------------------------------------------------------------------------------------
// AMC motion

// Bone start and end points of one frame.
class AcclaimForwardKinematics {
 public:
  explicit AcclaimForwardKinematics(const AsfSkeleton& skeleton)
      : skeleton_(skeleton),
        rotation_(skeleton.bones.size()),
        start_(skeleton.bones.size()),
        end_(skeleton.bones.size()) {}

  // values[b] holds bone b's dof values, in radians for rotations.
  void solve(const std::vector<std::vector<double>>& values) {
    for (std::size_t b : skeleton_.fk_order) {
      const AsfBone& bone = skeleton_.bones[b];
      Eigen::Matrix3d motion = Eigen::Matrix3d::Identity();
      Eigen::Vector3d translation = skeleton_.root_position;
      for (std::size_t d = 0; d < bone.dofs.size(); ++d) {
        if (is_rotation(bone.dofs[d])) {
          motion = axis_rotation(axis_of(bone.dofs[d]), values[b][d]) * motion;  // earlier dofs apply first
        } else {
          translation[axis_of(bone.dofs[d])] = values[b][d];
        }
      }
      const Eigen::Matrix3d local = bone.axis * motion * bone.axis.transpose();
      if (b == kRoot) {
        rotation_[b] = local;
        start_[b] = end_[b] = translation;
      } else {
        const auto parent = static_cast<std::size_t>(bone.parent);
        rotation_[b] = rotation_[parent] * local;
        start_[b] = end_[parent];
        end_[b] = start_[b] + rotation_[b] * (bone.direction * bone.length);
      }
    }
  }

  const Eigen::Vector3d& point(const RolePoint& p) const { return p.at_end ? end_[p.bone] : start_[p.bone]; }

  // The bone ending at a role point: the role's own bone if the point is its end, else its parent.
  detail::CarryingSegment carrying(const RolePoint& p) const {
    const int parent = skeleton_.bones[p.bone].parent;
    const std::size_t b = p.at_end || parent < 0 ? p.bone : static_cast<std::size_t>(parent);
    return {start_[b], rotation_[b]};
  }

 private:
  const AsfSkeleton& skeleton_;
  std::vector<Eigen::Matrix3d> rotation_;
  std::vector<Eigen::Vector3d> start_, end_;
};

// Reads AMC frames one at a time and hands each complete frame to a callback.
class AmcReader {
 public:
  AmcReader(const TextFile& file, const AsfSkeleton& skeleton)
      : file_(file),
        skeleton_(skeleton),
        values_(skeleton.bones.size()),
        seen_(skeleton.bones.size(), false) {
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b)
      values_[b].resize(skeleton.bones[b].dofs.size(), 0.0);
  }

  template <typename OnFrame>
  std::size_t read(OnFrame&& on_frame) {
    std::size_t line = read_header();
    for (; line < file_.lines.size(); ++line) {
      const std::vector<std::string_view> fields = detail::split_fields(file_.lines[line]);
      if (is_comment_or_blank(fields)) continue;
      long long number = 0;
      if (fields.size() == 1 && detail::parse_integer(fields[0], &number)) {
        if (in_frame_) finish_frame(on_frame, /*at_end_of_file=*/false);
        start_frame(line, number);
      } else {
        read_bone_line(line, fields);
      }
    }
    if (in_frame_) finish_frame(on_frame, /*at_end_of_file=*/true);
    if (frames_ == 0) fail(file_.path, "no frames (a frame starts with a line holding its number)");
    return frames_;
  }

 private:
  // Header: comments and ':' keywords up to the first frame number. Without :DEGREES angles are radians.
  std::size_t read_header() {
    std::size_t line = 0;
    for (; line < file_.lines.size(); ++line) {
      const std::vector<std::string_view> fields = detail::split_fields(file_.lines[line]);
      if (is_comment_or_blank(fields)) continue;
      if (!is_section(fields)) break;
      if (fields[0] == ":DEGREES") angle_to_rad_ = kDegToRad;
      if (fields[0] == ":RADIANS") angle_to_rad_ = 1.0;
    }
    return line;
  }

  void start_frame(std::size_t line, long long number) {
    if (in_frame_ && number != frame_number_ + 1) {
      fail_at(file_, line,
              "frame number " + std::to_string(number) + " follows frame " + std::to_string(frame_number_) +
                  " (expected " + std::to_string(frame_number_ + 1) + ")");
    }
    in_frame_ = true;
    frame_number_ = number;
    frame_line_ = line;
    std::fill(seen_.begin(), seen_.end(), false);
  }

  std::string frame_label() const { return "frame " + std::to_string(frame_number_); }

  void read_bone_line(std::size_t line, const std::vector<std::string_view>& fields) {
    if (!in_frame_) fail_at(file_, line, "expected a frame number, got " + quote_text(fields[0]));
    const std::optional<std::size_t> index = skeleton_.find(std::string(fields[0]));
    if (!index) {
      fail_at(file_, line,
              frame_label() + ": bone " + quote_text(fields[0]) + " is not in the skeleton " +
                  skeleton_.path + detail::truncation_hint(file_, line));
    }
    const AsfBone& bone = skeleton_.bones[*index];
    if (seen_[*index]) fail_at(file_, line, frame_label() + ": bone '" + bone.name + "' appears twice");
    seen_[*index] = true;
    if (fields.size() - 1 != bone.dofs.size()) {
      fail_at(file_, line,
              frame_label() + ": bone '" + bone.name + "' has " + std::to_string(fields.size() - 1) +
                  " values, its dof in the skeleton lists " + std::to_string(bone.dofs.size()) + " (" +
                  dof_list(bone) + ")" + detail::truncation_hint(file_, line));
    }
    for (std::size_t d = 0; d < bone.dofs.size(); ++d) {
      double value = 0.0;
      if (!detail::parse_finite_double(fields[d + 1], &value)) {
        fail_at(file_, line,
                frame_label() + ", bone '" + bone.name + "' " + dof_name(bone.dofs[d]) + ": " +
                    quote_text(fields[d + 1]) + " is not a finite number" +
                    detail::truncation_hint(file_, line));
      }
      values_[*index][d] = is_rotation(bone.dofs[d]) ? value * angle_to_rad_ : value;
    }
  }

  static std::string dof_list(const AsfBone& bone) {
    std::vector<std::string> names;
    for (Dof d : bone.dofs) names.push_back(dof_name(d));
    return names.empty() ? "none" : detail::join(names, " ");
  }

  // A frame is complete when every bone that moves has its line: a truncated file ends mid-frame.
  template <typename OnFrame>
  void finish_frame(OnFrame&& on_frame, bool at_end_of_file) {
    std::vector<std::string> missing;
    for (std::size_t b = 0; b < skeleton_.bones.size(); ++b) {
      if (!seen_[b] && !skeleton_.bones[b].dofs.empty()) missing.push_back(skeleton_.bones[b].name);
    }
    if (!missing.empty()) {
      fail_at(file_, frame_line_,
              frame_label() + " has no line for bone(s) " + detail::join(missing) +
                  (at_end_of_file ? " (the file ends in this frame: truncated?)" : ""));
    }
    on_frame(values_);
    ++frames_;
  }

  const TextFile& file_;
  const AsfSkeleton& skeleton_;
  std::vector<std::vector<double>> values_;
  std::vector<bool> seen_;
  double angle_to_rad_ = 1.0;
  bool in_frame_ = false;
  long long frame_number_ = 0;
  std::size_t frame_line_ = 0;
  std::size_t frames_ = 0;
};

}  // namespace

Trial read_amc(const std::string& path, const LoadOptions& options) {
  detail::check_joint_map_roles(path, options.joint_map);
  const std::string asf_path = find_asf(path, options);
  return parse_amc(detail::read_whole_file(path), path, detail::read_whole_file(asf_path), asf_path, options);
}

Trial parse_amc(std::string_view amc_text, const std::string& amc_name, std::string_view asf_text,
                const std::string& asf_name, const LoadOptions& options) {
  const std::string& path = amc_name;
  detail::check_joint_map_roles(path, options.joint_map);
  if (!(options.amc_rate_hz > 0.0) || !std::isfinite(options.amc_rate_hz)) {
    fail(path, "amc_rate_hz must be > 0 (the AMC format does not record its rate), got " +
                   std::to_string(options.amc_rate_hz));
  }
  const TextFile amc = detail::text_from_bytes(path, amc_text);
  const TextFile asf = detail::text_from_bytes(asf_name, asf_text);
  const AsfSkeleton skeleton = AsfParser(asf).parse();
  const std::array<RolePoint, kRoleCount> roles = resolve_roles(path, skeleton, options);

  Trial trial;
  trial.name = path;
  trial.source_format = "amc";
  trial.side = options.side;
  trial.rate_hz = options.amc_rate_hz;

  AcclaimForwardKinematics fk(skeleton);
  // The ASF is the skeleton standing in its rest pose (all dofs 0, every bone's rotation the identity):
  // the pelvis's up axis there, carried by the root's rotation, is the pelvis's P axis.
  std::vector<std::vector<double>> rest(skeleton.bones.size());
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) rest[b].assign(skeleton.bones[b].dofs.size(), 0.0);
  fk.solve(rest);
  const Eigen::Vector3d pelvis_up_at_rest = fk.point(roles[detail::kThoraxRole]) - fk.point(roles[0]);
  std::vector<SkeletonPose> poses;
  const std::size_t frames =
      AmcReader(amc, skeleton).read([&](const std::vector<std::vector<double>>& values) {
        fk.solve(values);
        detail::RolePoints points;
        for (std::size_t role = 0; role < kRoleCount; ++role) points[role] = fk.point(roles[role]);
        poses.push_back(detail::to_pose(points, fk.carrying(roles[detail::kLegHipRole]),
                                        fk.carrying(roles[detail::kThoraxRole]),
                                        fk.carrying(roles[detail::kKneeRole])));
      });
  detail::append_angles(poses, &pelvis_up_at_rest, &trial);
  detail::fill_time(frames, trial.rate_hz, &trial);
  return trial;
}

}  // namespace rehab::io
