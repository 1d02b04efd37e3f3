// The self-calibration pieces of the report (issue 15): what a model is, which model the rig plays and why,
// figure 3s (the healthy leg mirrored beside the population) and figure C (models played over one walk),
// and the comparison page, on planted walks (core/test/synthetic.hpp) calibrated for real.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "../../../core/test/synthetic.hpp"
#include "rehab/calibration/calibrate.hpp"
#include "rehab/core/error.hpp"
#include "rehab/core/evaluation.hpp"
#include "rehab/report/figures.hpp"
#include "rehab/report/html.hpp"

namespace rehab::report {
namespace {

namespace fs = std::filesystem;

std::vector<Trial> walks(Side side, double knee_offset_deg, unsigned seed0) {
  std::vector<Trial> trials;
  for (unsigned s = 0; s < 3; ++s) {
    test::SyntheticGait g;
    g.seed = seed0 + s;
    for (int c = 0; c < 8; ++c) {
      g.periods_s.push_back(1.0 + 0.03 * ((c + static_cast<int>(s)) % 3));
      g.shoulder_amp_per_cycle.push_back(16.0 + (c * 3 + static_cast<int>(s)) % 7);
    }
    Trial t = test::make_trial(g);
    for (double& k : t.angle(Channel::kKnee)) k += knee_offset_deg;
    t.side = side;
    trials.push_back(std::move(t));
  }
  return trials;
}

struct Models {
  std::shared_ptr<const Model> population, self;
};

const Models& models() {
  static const Models m = [] {
    Models out;
    // The population walks 10 deg more bent at the knee: its curves must sit apart from self's.
    out.population = std::make_shared<const Model>(
        calibration::calibrate(walks(Side::kRightArmLeftLeg, 10.0, 1), MethodParams{}).model);
    Model self = calibration::calibrate_mirrored(walks(Side::kLeftArmRightLeg, 0.0, 11), MethodParams{}).model;
    for (const char* path : {"w1.csv", "w2.csv", "w3.csv"}) self.provenance.inputs.push_back({path, "csv", "", 6, 0});
    out.self = std::make_shared<const Model>(std::move(self));
    return out;
  }();
  return m;
}

Model blend_of(double self_weight, int fold_count, int folds_unfitted) {
  Model m = *models().self;
  ModelBlend b;
  b.self_weight = self_weight;
  b.prior = models().population;
  b.prior_path = "population.yaml";
  b.folds = "trials";
  b.fold_count = fold_count;
  b.folds_unfitted = folds_unfitted;
  b.cv_self_deg = 3.25;
  b.cv_prior_deg = 7.5;
  b.cv_blend_deg = 3.0;
  m.blend = b;
  return m;
}

std::string all_text(const std::vector<Verdict>& verdicts) {
  std::string s;
  for (const Verdict& v : verdicts) s += v.text + "\n";
  return s;
}

TEST(SelfReport, ModelKindAndOriginSayWhereTheModelComesFrom) {
  EXPECT_EQ(model_kind(*models().population), "population");
  EXPECT_EQ(model_kind(*models().self), "self");
  EXPECT_EQ(model_kind(blend_of(0.5, 3, 0)), "blend");
  EXPECT_NE(model_origin(*models().self).find("mirrored from the patient's left-arm-right-leg pair of 3 trials"),
            std::string::npos)
      << model_origin(*models().self);
  EXPECT_NE(model_origin(blend_of(0.5, 3, 0)).find("self weight 0.5 (the rest the prior population.yaml)"),
            std::string::npos);
  EXPECT_EQ(model_origin(*models().population).rfind("population: calibrated on the right-arm-left-leg", 0), 0u);
}

TEST(SelfReport, RigChoiceNamesTheModelPlayedAndTheFiguresBehindIt) {
  EXPECT_TRUE(rig_choice(*models().population, nullptr, "").empty());

  const std::vector<Verdict> self = rig_choice(*models().self, nullptr, "");
  ASSERT_EQ(self.size(), 3u);
  EXPECT_EQ(self[0].text.rfind("The rig will play the self model alone", 0), 0u) << self[0].text;
  EXPECT_NE(self[0].text.find("--prior"), std::string::npos);
  EXPECT_NE(self[1].text.find("the left-arm-right-leg limbs, mirrored onto the right-arm-left-leg side"),
            std::string::npos)
      << self[1].text;
  EXPECT_NE(self[2].text.find("--population"), std::string::npos) << self[2].text;

  const std::string mixed = rig_choice(blend_of(0.7, 3, 0), models().population.get(), "pop.yaml")[0].text;
  EXPECT_NE(mixed.find("The rig will play the blend: 0.3 × the population prior + 0.7 × self"), std::string::npos)
      << mixed;
  EXPECT_NE(mixed.find("self alone 3.25°, the population prior 7.50°, the blend at the chosen weight 3.00°"),
            std::string::npos)
      << mixed;
  EXPECT_NE(all_text(rig_choice(blend_of(0.7, 3, 0), models().population.get(), "pop.yaml"))
                .find("Shown beside it: the population model pop.yaml"),
            std::string::npos);

  const Verdict all_self = rig_choice(blend_of(1.0, 3, 1), nullptr, "")[0];
  EXPECT_EQ(all_self.text.rfind("The rig will play the self model alone (self weight 1)", 0), 0u) << all_self.text;
  EXPECT_NE(all_self.text.find("1 of the 3 folds too small to calibrate"), std::string::npos) << all_self.text;
  EXPECT_EQ(all_self.kind, "good");

  const Verdict prior = rig_choice(blend_of(0.0, 3, 0), nullptr, "")[0];
  EXPECT_EQ(prior.text.rfind("The rig will play the population prior alone (self weight 0): the patient's", 0), 0u)
      << prior.text;
  const Verdict unfitted = rig_choice(blend_of(0.0, 2, 2), nullptr, "")[0];
  EXPECT_NE(unfitted.text.find("every one of the 2 folds by trials was too small"), std::string::npos)
      << unfitted.text;
  EXPECT_EQ(unfitted.kind, "open");
}

const Series* labelled(const Panel& p, const std::string& label) {
  for (const Series& s : p.series)
    if (s.label == label) return &s;
  return nullptr;
}

TEST(SelfReport, Figure3sDrawsTheSelfCurvesBesideThePopulationsAndTheBlendsMix) {
  const Model blend = blend_of(0.25, 3, 0);
  const Figure f = self_reference_figure(blend, models().population.get(), {});
  ASSERT_EQ(f.panels.size(), 2u);
  for (int joint = 0; joint < 2; ++joint) {
    const Panel& p = f.panels[static_cast<std::size_t>(joint)];
    const Series* self = labelled(p, "self mean curve");
    const Series* population = labelled(p, "population mean curve");
    const Series* mix = labelled(p, "blend of the two mean curves (self weight 0.25)");
    ASSERT_TRUE(self && population && mix) << p.title;
    for (std::size_t i = 0; i < mix->y.size(); i += 37)
      EXPECT_NEAR(mix->y[i], 0.75 * population->y[i] + 0.25 * self->y[i], 1e-9) << p.title << " point " << i;
    const FourierSeries& mean = joint == 0 ? blend.mean_curve.hip : blend.mean_curve.knee;
    EXPECT_NEAR(self->y.front(), mean.evaluate(0.0), 1e-9);
  }
  // The population's knee is 10 deg more bent: its mean curve sits above self's, as planted.
  const Series* self_knee = labelled(f.panels[1], "self mean curve");
  const Series* pop_knee = labelled(f.panels[1], "population mean curve");
  double gap = 0.0;
  for (std::size_t i = 0; i < self_knee->y.size(); ++i) gap += pop_knee->y[i] - self_knee->y[i];
  EXPECT_NEAR(gap / static_cast<double>(self_knee->y.size()), 10.0, 2.0);
  EXPECT_NO_THROW(render(f));

  // Without a population only self's curves; a population model or another side's is refused.
  EXPECT_EQ(labelled(self_reference_figure(*models().self, nullptr, {}).panels[0], "population mean curve"),
            nullptr);
  EXPECT_THROW(self_reference_figure(*models().population, nullptr, {}), InputError);
  Model left = *models().population;
  left.side = Side::kLeftArmRightLeg;
  EXPECT_THROW(self_reference_figure(*models().self, &left, {}), InputError);
}

TEST(SelfReport, FigureCPlaysEveryModelOverTheMeasuredLeg) {
  const Trial walk = walks(Side::kRightArmLeftLeg, 0.0, 21).front();
  const TrialRun pop = run_online(models().population, MapperMode::kWholeCycle, walk);
  const TrialRun self = run_online(models().self, MapperMode::kWholeCycle, walk);
  const Figure f = played_models_figure(walk, "dir/walk.csv", {"population", "self"}, {&pop, &self});
  ASSERT_EQ(f.panels.size(), 2u);
  EXPECT_NE(f.title.find("walk.csv"), std::string::npos);
  for (const Panel& p : f.panels) {
    ASSERT_EQ(p.series.size(), 3u);
    EXPECT_EQ(p.series[0].label, "measured leg");
    EXPECT_EQ(p.series[2].label, "self");
    EXPECT_EQ(p.series[1].x.size(), pop.setpoints.size());
  }
  EXPECT_NO_THROW(render(f));
  EXPECT_THROW(played_models_figure(walk, "w", {"population"}, {&pop, &self}), InputError);
}

TEST(SelfReport, TheComparisonPageHoldsEveryModelAndPairAndRefusesOneModel) {
  const Trial walk = walks(Side::kRightArmLeftLeg, 0.0, 21).front();
  const TrialRun pop = run_online(models().population, MapperMode::kWholeCycle, walk);
  const TrialRun self = run_online(models().self, MapperMode::kWholeCycle, walk);
  ModelComparison c;
  c.command = "rehab report --compare";
  c.trial_paths = {"walk.csv"};
  c.cycles = 6;
  PairedDifference d;
  d.mean = -1.5;
  d.low = -2.0;
  d.high = -1.0;
  d.pairs = 6;
  d.verdict = PairedVerdict::kLower;
  c.models.push_back({"population", "pop.yaml", models().population, MapperMode::kWholeCycle, 9.0, 11.0, 9.5,
                      11.5, d, d});
  c.models.push_back(
      {"self", "self.yaml", models().self, MapperMode::kWholeCycle, 2.0, 3.0, 2.5, 3.5, d, d});
  PairedDifference up = d;
  up.mean = 7.0;
  up.low = 6.0;
  up.high = 8.0;
  up.verdict = PairedVerdict::kHigher;
  c.pairs.push_back({0, 1, up, up, "self is lower", "self is lower"});
  c.featured = &walk;
  c.featured_path = "walk.csv";
  c.featured_runs = {&pop, &self};
  const fs::path dir = fs::path(::testing::TempDir()) / ("rehab_compare_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const ReportFiles files = write_comparison_report(c, dir.string());
  std::ifstream in(files.index_html);
  std::stringstream html;
  html << in.rdbuf();
  const std::string page = html.str();
  EXPECT_NE(page.find("population - self per cycle: hip +7.00° [+6.00, +8.00], self is lower"), std::string::npos);
  EXPECT_NE(page.find("<li>self = self.yaml: self: mirrored from the patient's left-arm-right-leg"),
            std::string::npos)
      << page;
  EXPECT_EQ(page.find("The rig will play"), std::string::npos) << "only a blend file decides what the rig plays";
  EXPECT_NE(page.find("<td>9.00</td><td>11.00</td><td>9.50</td><td>11.50</td>"), std::string::npos);
  EXPECT_EQ(files.figures.size(), 1u);
  EXPECT_TRUE(fs::exists(dir / "compare_models.csv"));
  EXPECT_TRUE(fs::exists(dir / "compare_pairs.csv"));
  c.models.pop_back();
  EXPECT_THROW(write_comparison_report(c, dir.string()), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rehab::report
