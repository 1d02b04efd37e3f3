#include "rehab/io/model_yaml.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../../core/test/temp_dir.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/phase_estimator.hpp"
#include "rehab/io/load.hpp"

namespace rehab::io {
namespace {

// A real model: calibrated on the bundled Bandai "normal" walking trials.
const Model& real_model() {
  static const Model model = [] {
    std::vector<Trial> trials;
    for (int i = 1; i <= 8; ++i) {
      trials.push_back(load_trial(std::string(REHAB_DATA_DIR) + "/bandai-namco-2/dataset-2_walk_normal_00" +
                                      std::to_string(i) + ".bvh",
                                  LoadOptions{}));
    }
    Model m = calibration::calibrate(trials, MethodParams{}).model;
    m.provenance.software_version = "test";
    m.provenance.created_utc = "2026-12-14T00:00:00Z";
    m.provenance.command = "rehab calibrate \"quoted\" \\ path";
    m.provenance.inputs.push_back({"data/x.bvh", "bvh", std::string(64, 'a'), 7, 1});
    return m;
  }();
  return model;
}

TEST(ModelYaml, RoundTripIsExact) {
  const Model& m = real_model();
  const std::string text = model_to_yaml(m);
  const Model back = model_from_yaml(text, "mem");
  EXPECT_EQ(model_to_yaml(back), text);  // a second write is byte-identical
  EXPECT_EQ(back.map.T, m.map.T);        // and the numbers are bit-identical
  EXPECT_EQ(back.map.b, m.map.b);
  EXPECT_EQ(back.reference_vectors, m.reference_vectors);
  EXPECT_EQ(back.reference_curves[2].knee.coefficients(), m.reference_curves[2].knee.coefficients());
  EXPECT_EQ(back.mean_curve.hip.coefficients(), m.mean_curve.hip.coefficients());
  EXPECT_EQ(back.calibration_features, m.calibration_features);
  EXPECT_EQ(back.rate_bounds[3].upper_deg_s, m.rate_bounds[3].upper_deg_s);
  EXPECT_EQ(back.params.kmeans.seed, m.params.kmeans.seed);
  EXPECT_EQ(back.params.phase.max_speed, m.params.phase.max_speed);
  EXPECT_EQ(back.params.amplitude.adapt_cycles, m.params.amplitude.adapt_cycles);
  EXPECT_EQ(back.phase_map, m.phase_map);
  ASSERT_TRUE(m.whole_cycle.has_neighbours());  // the neighbour blend's cycles are part of the model
  EXPECT_EQ(back.whole_cycle.range_normalised, m.whole_cycle.range_normalised);
  EXPECT_EQ(back.whole_cycle.neighbours, m.whole_cycle.neighbours);
  EXPECT_EQ(back.whole_cycle.neighbour_weight, m.whole_cycle.neighbour_weight);
  EXPECT_EQ(back.whole_cycle.calibration_z, m.whole_cycle.calibration_z);
  EXPECT_EQ(back.whole_cycle.calibration_targets, m.whole_cycle.calibration_targets);
  EXPECT_NE(m.phase_map, identity_phase_map());  // learned from the calibration arm, not the default
  EXPECT_EQ(back.provenance.command, m.provenance.command);
  EXPECT_EQ(back.provenance.inputs.at(0).cycles_rejected, 1);
}

TEST(ModelYaml, SaveAndLoadThroughAFile) {
  const auto dir = std::filesystem::path(rehab::test::process_temp_dir()) / "model_yaml";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "model.yaml").string();
  save_model(real_model(), path);
  EXPECT_EQ(model_to_yaml(load_model(path)), model_to_yaml(real_model()));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  std::filesystem::remove_all(dir);
}

void expect_error(const std::string& text, const std::string& needle) {
  try {
    model_from_yaml(text, "bad.yaml");
    FAIL() << "expected an InputError mentioning '" << needle << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

// A version 2 file from before the unlike-walker guard: neither its section nor its parameter; it reads as
// a model made without a guard.
TEST(ModelYaml, AFileFromBeforeTheGuardReadsAsNoGuard) {
  std::string text = model_to_yaml(real_model());
  const auto at = text.find("baseline_guard:\n");
  ASSERT_NE(at, std::string::npos);
  text.erase(at, text.find("phase:\n  map:") - at);
  text = replaced(text, "    baseline_guard: 1\n", "");
  const Model back = model_from_yaml(text, "old.yaml");
  EXPECT_TRUE(back.baseline_guard.off());
  EXPECT_EQ(back.params.whole_cycle.baseline_guard, 0);
}

// A self calibration's provenance: mirrored, and from which limbs (issue 15). A file from before it has
// neither line and reads as not mirrored.
TEST(ModelYaml, MirroredProvenanceRoundTripsAndIsChecked) {
  Model m = real_model();
  m.provenance.mirrored_from = Side::kLeftArmRightLeg;
  const std::string text = model_to_yaml(m);
  EXPECT_NE(text.find("\n  mirrored: true\n  mirrored_from: left-arm-right-leg"), std::string::npos) << text;
  const Model back = model_from_yaml(text, "mem");
  ASSERT_TRUE(back.provenance.mirrored_from.has_value());
  EXPECT_EQ(*back.provenance.mirrored_from, Side::kLeftArmRightLeg);
  EXPECT_EQ(model_to_yaml(back), text);

  const std::string plain = model_to_yaml(real_model());
  EXPECT_NE(plain.find("\n  mirrored: false\n  inputs:"), std::string::npos);
  EXPECT_FALSE(
      model_from_yaml(replaced(plain, "  mirrored: false\n", ""), "old.yaml").provenance.mirrored_from);

  // The pair it was learned from must be the one opposite to the model's side, and must be named.
  expect_error(replaced(text, "mirrored_from: left-arm-right-leg", "mirrored_from: right-arm-left-leg"),
               "provenance.mirrored_from");
  expect_error(replaced(text, "  mirrored_from: left-arm-right-leg", "  mirrored_by: left-arm-right-leg"),
               "provenance.mirrored_from: missing");
  expect_error(replaced(text, "mirrored: true", "mirrored: perhaps"), "provenance.mirrored");
}

// A file from before the arm offset adaptation adapts no offset; one that has it keeps its value.
TEST(ModelYaml, AFileFromBeforeTheArmOffsetReadsAsNoOffset) {
  Model m = real_model();
  m.params.amplitude.adapt_offset = 1;
  const std::string text = model_to_yaml(m);
  EXPECT_EQ(model_from_yaml(text, "new.yaml").params.amplitude.adapt_offset, 1);
  const Model old = model_from_yaml(replaced(text, "    adapt_offset: 1\n", ""), "old.yaml");
  EXPECT_EQ(old.params.amplitude.adapt_offset, 0);
  expect_error(replaced(text, "adapt_offset: 1", "adapt_offset: 2"), "amplitude.adapt_offset");
}

// A file from before the choice of play (session 5): no whole_cycle_play section, no phase.follow_s nor
// phase.choose_play. It reads as calibrated without the choice (the whole-cycle mode plays by the clock)
// and plays the phase with the documented default follow_s. A file with them keeps them exactly.
TEST(ModelYaml, AFileFromBeforeTheChoiceOfPlayReadsAsPlayedByTheClock) {
  Model chosen = real_model();
  chosen.whole_cycle_play = WholeCyclePlay{true, 5, 7.25, 7.0};
  chosen.params.phase.follow_s = 0.2;
  chosen.params.phase.choose_play = 1;
  const Model kept = model_from_yaml(model_to_yaml(chosen), "new.yaml");
  EXPECT_TRUE(kept.whole_cycle_play.by_phase);
  EXPECT_EQ(kept.whole_cycle_play.folds, 5);
  EXPECT_EQ(kept.whole_cycle_play.cv_clock_deg, 7.25);
  EXPECT_EQ(kept.whole_cycle_play.cv_phase_deg, 7.0);
  EXPECT_EQ(kept.params.phase.follow_s, 0.2);

  std::string text = model_to_yaml(chosen);
  const auto at = text.find("whole_cycle_play:\n");
  ASSERT_NE(at, std::string::npos);
  text.erase(at, text.find("cycles:\n  mean_s:") - at);
  text = replaced(text, "    follow_s: 0.2\n", "");
  text = replaced(text, "    choose_play: 1\n", "");
  const Model back = model_from_yaml(text, "old.yaml");
  EXPECT_FALSE(back.whole_cycle_play.by_phase);
  EXPECT_EQ(back.whole_cycle_play.folds, 0);
  EXPECT_EQ(back.params.phase.choose_play, 0);
  EXPECT_EQ(back.params.phase.follow_s, PhaseParams{}.follow_s);
  expect_error(replaced(model_to_yaml(chosen), "indexed_by: phase", "indexed_by: sundial"),
               "whole_cycle_play.indexed_by");
}

TEST(ModelYaml, BadFilesAreErrorsNamingTheField) {
  const std::string good = model_to_yaml(real_model());
  expect_error(replaced(good, "version: 2", "version: 3"), "version 3");
  expect_error(replaced(good, "version: 2", "version: 1"), "from before the phase lock");
  expect_error(replaced(good, "format: \"rehab-rig model\"", "format: \"other\""), "format");
  expect_error(good.substr(0, good.find("\nclusters:") + 1), "field clusters: missing");  // cut at a line
  expect_error(good.substr(0, good.find("  b: [") + 12), "not valid YAML");               // cut mid-list
  expect_error(replaced(good, "fourier_order: 6", "fourier_order: six"), "params.reference.fourier_order");
  expect_error(replaced(good, "side: right-arm-left-leg", "side: both"), "side");
  expect_error(replaced(good, "  b: [", "  b: [1, "), "linear_map.b");        // 5 numbers instead of 4
  expect_error(replaced(good, "  map: [0, ", "  map: [0.5, "), "phase.map");  // must start at 0
  expect_error(replaced(good, "adapt_cycles: 0", "adapt_cycles: -1"), "amplitude.adapt_cycles");
  expect_error(replaced(good, "  neighbour_weight: ", "  neighbour_weight: 1"), "whole_cycle");  // > 1
  expect_error(good.substr(0, good.find("  calibration_targets:")) + "  calibration_targets: []\n",
               "field whole_cycle.calibration_targets: expected");
  expect_error(replaced(good, "range_normalised: false", "range_normalised: maybe"),
               "whole_cycle.range_normalised");
  expect_error(replaced(good, "distance: from_", "distance: nowhere_"), "baseline_guard.distance");
  expect_error(replaced(good, "baseline_guard:\n  floor: ", "baseline_guard:\n  floor: 2"), "baseline_guard");
  expect_error("{ [ unbalanced", "not valid YAML");
  expect_error("just a string", "mapping");
  std::string binary(256, '\0');
  for (int i = 0; i < 256; ++i) binary[i] = static_cast<char>(i);
  EXPECT_THROW(model_from_yaml(binary, "bad.yaml"), InputError);
}

TEST(ModelYaml, MissingFileIsAnError) { EXPECT_THROW(load_model("/nonexistent/model.yaml"), InputError); }

}  // namespace
}  // namespace rehab::io
