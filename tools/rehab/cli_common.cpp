#include "cli_common.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>

#include "rehab/core/error.hpp"
#include "rehab/core/units.hpp"
#ifdef REHAB_HAVE_DDS
#include "rehab/bag/bag.hpp"
#include "rehab/bag/rig_bag.hpp"
#endif

namespace rehab::cli {

namespace fs = std::filesystem;

void InputOptions::add_to(CLI::App& app) {
  app.add_option("--side", side,
                 "Which arm drives which leg: right-arm-left-leg (default) or left-arm-right-leg");
  app.add_option("--rate", rate_hz, "Resample every input to this rate in Hz (0 keeps the file's rate)");
  app.add_option("--amc-rate", amc_rate_hz, "Capture rate of .amc files, which do not record it (CMU: 120)");
  app.add_option("--asf", asf_path, "Skeleton (.asf) for .amc inputs; default: found next to each .amc");
  app.add_flag(
      "--recover", recover_bags,
      "Bags: read the intact messages of a damaged MCAP file (truncated, a bad chunk), with a warning");
  add_unmarked_angle_unit_option(app, unmarked_bag_angle_unit);
  app.add_option(
      "--joint-map", joint_map,
      "Joint/bone names for BVH and ASF skeletons: role=name,... (roles: pelvis, thorax, left_hip, "
      "right_hip, shoulder, elbow, wrist, hip, knee, ankle)");
}

void add_unmarked_angle_unit_option(CLI::App& app, std::string& unit) {
  app.add_option("--angle-unit", unit,
                 "Bags without a unit marker hold angles in this unit: rad (e.g. a ros2 bag record of a "
                 "rehab-rig 0.2 rig) or deg (default: deg, as rehab-rig 0.1 recorded); a marked bag that "
                 "says otherwise is refused")
      ->check(CLI::IsMember({"rad", "deg"}));
}

io::LoadOptions InputOptions::load_options() const {
  io::LoadOptions o;
  const auto s = parse_side(side);
  require(s.has_value(), "--side: '" + side + "' is not right-arm-left-leg or left-arm-right-leg");
  o.side = *s;
  require(rate_hz >= 0.0 && rate_hz <= 10000.0, "--rate: must be in [0, 10000] Hz");
  o.rate_hz = rate_hz;
  require(amc_rate_hz > 0.0 && amc_rate_hz <= 10000.0, "--amc-rate: must be in (0, 10000] Hz");
  o.amc_rate_hz = amc_rate_hz;
  o.asf_path = asf_path;
  o.recover_bags = recover_bags;
  o.unmarked_bag_angle_unit = unmarked_bag_angle_unit;
  std::size_t start = 0;
  while (start < joint_map.size()) {
    const std::size_t end = std::min(joint_map.find(',', start), joint_map.size());
    const std::string item = joint_map.substr(start, end - start);
    const std::size_t eq = item.find('=');
    require(eq != std::string::npos && eq > 0 && eq + 1 < item.size(),
            "--joint-map: '" + item + "' is not role=name");
    o.joint_map[item.substr(0, eq)] = item.substr(eq + 1);
    start = end + 1;
  }
  return o;
}

namespace {

bool is_bag(const std::string& path) {
#ifdef REHAB_HAVE_DDS
  return bag::is_bag_dir(path);
#else
  (void)path;
  return false;
#endif
}

// rosbag2's storage files (read bare by components/bag).
bool is_bag_file_name(const fs::path& p) { return p.extension() == ".db3" || p.extension() == ".mcap"; }

bool supported(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  const auto& exts = io::supported_extensions();
  return std::find(exts.begin(), exts.end(), ext) != exts.end();
}

}  // namespace

std::vector<std::string> expand_inputs(const std::vector<std::string>& paths) {
  std::vector<std::string> files;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (is_bag(p)) {
      files.push_back(p);
    } else if (fs::is_directory(p, ec)) {
      std::vector<std::string> found;
      fs::recursive_directory_iterator it(p, ec), end;
      for (; !ec && it != end; it.increment(ec)) {
        const fs::directory_entry& e = *it;
        std::error_code dir_ec;
        if (e.is_directory(dir_ec) && fs::is_regular_file(e.path() / "metadata.yaml", dir_ec)) {
          // A bag among the trials: an input of its own (never walked into, never silently skipped).
          require(is_bag(e.path().string()), e.path().string() + ": a bag folder (metadata.yaml) inside " +
                                                 p +
                                                 "; this rehab is built without DDS and cannot read bags");
          found.push_back(e.path().string());
          it.disable_recursion_pending();
        } else if (e.is_regular_file() && is_bag_file_name(e.path())) {
          // A bare bag file among the trials: an input too, never skipped.
          require(is_bag(e.path().string()), e.path().string() + ": a bag file inside " + p +
                                                 "; this rehab is built without DDS and cannot read bags");
          found.push_back(e.path().string());
        } else if (e.is_regular_file() && supported(e.path())) {
          found.push_back(e.path().string());
        }
      }
      require(!ec, p + ": cannot list the folder: " + ec.message());
      require(!found.empty(),
              p + ": the folder holds no .c3d, .bvh, .amc or .csv file and no bag (.db3, .mcap)");
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else {
      require(fs::exists(p, ec), p + ": no such file or folder");
      files.push_back(p);
    }
  }
  require(!files.empty(), "no input files given");
  return files;
}

std::vector<LoadedTrial> load_inputs(const std::vector<std::string>& paths, const io::LoadOptions& options) {
  std::vector<LoadedTrial> out;
  for (const std::string& f : expand_inputs(paths)) {
    LoadedTrial lt;
    lt.path = f;
#ifdef REHAB_HAVE_DDS
    if (bag::is_bag_dir(f)) {
      const bag::BagReader reader(f, {options.recover_bags, options.unmarked_bag_angle_unit});
      for (const std::string& p : reader.info().problems)
        std::cerr << "rehab: warning: " << reader.info().db_file << ": " << p << "\n";
      bag::SessionTrial session = bag::session_trial(reader);
      lt.trial = std::move(session.trial);
      lt.recorded_setpoints = std::move(session.setpoints);
      lt.recorded_via_radians = session.angles_via_radians;
      lt.sha256 = io::sha256_file(reader.info().db_file);
      out.push_back(std::move(lt));
      continue;
    }
#endif
    lt.trial = io::load_trial(f, options);
    lt.sha256 = io::sha256_file(f);
    out.push_back(std::move(lt));
  }
  return out;
}

void require_model_fits(const Model& model, const std::string& model_path,
                        const std::vector<LoadedTrial>& loaded) {
  require(model.side == loaded.front().trial.side,
          model_path + ": the model is " + std::string(to_string(model.side)) +
              " but the inputs were read as " + std::string(to_string(loaded.front().trial.side)) +
              " (use --side)");
  for (const auto& lt : loaded)
    require(std::abs(lt.trial.rate_hz - model.rate_hz) < 1e-9,
            lt.path + ": trial is at " + std::to_string(lt.trial.rate_hz) + " Hz, the model " + model_path +
                " at " + std::to_string(model.rate_hz) + " Hz (use --rate)");
}

std::string limbs_of(Side side) {
  return side == Side::kRightArmLeftLeg ? "the right arm and the left leg" : "the left arm and the right leg";
}

std::vector<LoadedTrial> load_other_pair(const std::vector<std::string>& paths, io::LoadOptions options) {
  const Side driven = options.side;
  options.side = opposite(driven);
  const std::string wanted = "--mirror reads " + limbs_of(options.side) + " (" +
                             std::string(to_string(options.side)) + "), the pair opposite to --side " +
                             std::string(to_string(driven));
  const std::vector<std::string> files = expand_inputs(paths);
  for (const std::string& f : files) {
    require(!is_bag(f) && !is_bag_file_name(f),
            f + ": a bag of a rig session holds only the driving arm and the driven leg; " + wanted);
  }
  try {
    return load_inputs(files, options);
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (" + wanted + ")");
  }
}

std::string command_line(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

void ensure_parent_dir(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  require(!ec, path + ": cannot create folder " + parent.string() + ": " + ec.message());
}

namespace {

// The nearest ancestor of `p` that exists (p itself excluded), made absolute.
fs::path nearest_existing_ancestor(const fs::path& p) {
  fs::path a = fs::absolute(p).parent_path();
  std::error_code ec;
  while (!a.empty() && !fs::exists(a, ec) && a != a.root_path()) a = a.parent_path();
  return a;
}

void require_writable_folder(const fs::path& dir, const std::string& path, const std::string& what) {
  std::error_code ec;
  require(fs::is_directory(dir, ec),
          what + " " + path + ": " + dir.string() + " is not a folder, so nothing can be written there");
  require(::access(dir.c_str(), W_OK) == 0,
          what + " " + path + ": the folder " + dir.string() + " is not writable: " + std::strerror(errno));
}

}  // namespace

void check_output_file(const std::string& path, const std::string& what) {
  require(!path.empty(), what + ": an empty path");
  std::error_code ec;
  if (fs::exists(path, ec)) {
    require(!fs::is_directory(path, ec), what + " " + path + ": is a folder, not a file");
    require(::access(path.c_str(), W_OK) == 0, what + " " + path + ": not writable: " + std::strerror(errno));
    return;
  }
  require_writable_folder(nearest_existing_ancestor(path), path, what);
}

void check_output_folder(const std::string& path, const std::string& what) {
  require(!path.empty(), what + ": an empty path");
  std::error_code ec;
  if (fs::exists(path, ec)) {
    require_writable_folder(path, path, what);
    return;
  }
  require_writable_folder(nearest_existing_ancestor(path), path, what);
}

namespace {
std::string& invocation_storage() {
  static std::string s;
  return s;
}
}  // namespace

void set_invocation(std::string command) { invocation_storage() = std::move(command); }
const std::string& invocation() { return invocation_storage(); }

LiveOutputMatch match_live_output(const std::vector<LegSetpoint>& played, MapperMode primary,
                                  const std::function<TrialRun(MapperMode)>& replay_in, bool via_radians) {
  std::vector<MapperMode> order{primary};
  for (MapperMode m : all_mapper_modes())
    if (m != primary) order.push_back(m);
  LiveOutputMatch match;
  for (MapperMode m : order) {
    TrialRun replay = replay_in(m);
    std::size_t d = 0;
    if (via_radians) {
      std::vector<LegSetpoint> as_sent = replay.setpoints;
      for (LegSetpoint& p : as_sent) {
        p.hip_deg = deg_via_rad(p.hip_deg);
        p.knee_deg = deg_via_rad(p.knee_deg);
      }
      d = setpoint_differences(as_sent, played);
    } else {
      d = setpoint_differences(replay.setpoints, played);
    }
    if (m == primary) {
      match.differ_from_primary = d;
      match.replay = replay;
    }
    if (d == 0) {
      match.equal_mode = m;
      match.replay = std::move(replay);
      break;
    }
  }
  return match;
}

std::string describe_live_output(const std::vector<LegSetpoint>& played, const LiveOutputMatch& match,
                                 MapperMode primary) {
  std::size_t valid = 0;
  for (const LegSetpoint& p : played) valid += p.valid ? 1 : 0;
  return std::to_string(played.size()) + " setpoints (" + std::to_string(valid) + " valid), " +
         (match.equal_mode ? "equal bit for bit to the offline replay in " +
                                 std::string(to_string(*match.equal_mode)) + " mode"
                           : "NOT equal to the offline replay: " + std::to_string(match.differ_from_primary) +
                                 " setpoints differ from " + std::string(to_string(primary)) + " mode");
}

}  // namespace rehab::cli
