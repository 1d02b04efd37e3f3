// What every `rehab` command shares: loading inputs (files or folders of any supported format), the
// options that say how to read them, and provenance.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rehab/core/evaluation.hpp"
#include "rehab/core/model.hpp"
#include "rehab/core/online_mapper.hpp"
#include "rehab/io/load.hpp"

namespace rehab::cli {

// --side, --rate, --amc-rate, --asf, --joint-map: how input files are read.
struct InputOptions {
  std::string side = "right-arm-left-leg";
  double rate_hz = 100.0;
  double amc_rate_hz = 120.0;
  std::string asf_path;
  std::string joint_map;                // role=name,role=name
  bool recover_bags = false;            // --recover
  std::string unmarked_bag_angle_unit;  // --angle-unit
  void add_to(CLI::App& app);
  io::LoadOptions load_options() const;  // throws InputError for a bad --side or --joint-map
};

// --angle-unit rad|deg: the unit of a bag without a unit marker (bag::ReadOptions::unmarked_angle_unit).
void add_unmarked_angle_unit_option(CLI::App& app, std::string& unit);

struct LoadedTrial {
  Trial trial;
  std::string path;
  std::string sha256;  // of the file; of the storage file (.db3, .mcap) for a bag
  // A bag of a live session (DDS builds): the mapper's recorded setpoints, one per arm sample, if recorded.
  std::optional<std::vector<LegSetpoint>> recorded_setpoints;
  bool recorded_via_radians = false;  // the bag held radians: see bag::SessionTrial::angles_via_radians
};

// Files are taken as given; a bag folder (metadata.yaml inside, DDS builds) or a bare .db3 / .mcap file is
// one input; other folders
// are searched recursively for supported extensions, in sorted order.
// Throws InputError when a path does not exist or a folder holds no supported file.
std::vector<std::string> expand_inputs(const std::vector<std::string>& paths);
std::vector<LoadedTrial> load_inputs(const std::vector<std::string>& paths, const io::LoadOptions& options);

// --mirror (self calibration, issue 15): the inputs hold the patient's other pair, the limbs opposite to
// `options.side` (e.g. the left arm and the right leg for a right-arm-left-leg rig); they are read with that
// side, as they are. A bag is refused (a rig session records the driving arm and the driven leg only), and a
// file without the other pair's channels is an InputError naming the file and the limbs --mirror wanted.
std::vector<LoadedTrial> load_other_pair(const std::vector<std::string>& paths, io::LoadOptions options);
// The model plays these trials: the same side and rate; an InputError names the model file and the trial.
void require_model_fits(const Model& model, const std::string& model_path,
                        const std::vector<LoadedTrial>& loaded);
// "the left arm and the right leg"
std::string limbs_of(Side side);

std::string command_line(int argc, char** argv);
void ensure_parent_dir(const std::string& path);
// Checked before any long work, so that an hour of calibration is not lost to a typo: an output `what`
// ("-o", "--json") can be written at `path`. A file: not a folder, and writable if it exists, else its
// nearest existing ancestor a writable folder. A folder: a writable folder if it exists, else the same of
// its nearest existing ancestor. Nothing is created; an InputError names the option, the path and why.
void check_output_file(const std::string& path, const std::string& what);
void check_output_folder(const std::string& path, const std::string& what);

// The command line of this process, set once by main() for provenance.
void set_invocation(std::string command);
const std::string& invocation();

// A bag's recorded live output (the mapper's setpoints) against the offline replay of the same arm stream:
// the first mode, the primary one tried first, whose replay equals it bit for bit, and that replay (the
// primary mode's when none does). `replay_in` gives the offline run of a mode. `via_radians`: the recorded
// setpoints crossed the wire in radians (LoadedTrial::recorded_via_radians), so the replay's are compared
// after the same trip (deg_via_rad), which is what the live mapper's output became.
struct LiveOutputMatch {
  std::optional<MapperMode> equal_mode;
  std::size_t differ_from_primary = 0;  // setpoints that differ from the primary mode's replay
  TrialRun replay;
};
LiveOutputMatch match_live_output(const std::vector<LegSetpoint>& played, MapperMode primary,
                                  const std::function<TrialRun(MapperMode)>& replay_in, bool via_radians);
// "847 setpoints (549 valid), equal bit for bit to the offline replay in whole-cycle mode" (or how many
// differ).
std::string describe_live_output(const std::vector<LegSetpoint>& played, const LiveOutputMatch& match,
                                 MapperMode primary);

}  // namespace rehab::cli
