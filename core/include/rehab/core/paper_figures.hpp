// The paper's published figures (Shao, Li, Yu, Tables I-III and eq. 8), the one copy every report prints
// beside ours: the terminal tables of `rehab evaluate` and the HTML report both read them from here.
// Units as the paper labels them; docs/METRICS.md § Paper figures discusses what they likely are.
#pragma once

namespace rehab::paper {

inline constexpr int kExperiments = 3;

// Table I: y' - y of the linear model, per component (y1 hip trough, y2 hip peak, y3 knee peak,
// y4 knee trough), degrees. The paper's y3/y4 use a negative knee convention (docs/METHOD.md).
inline constexpr double kTable1Mean[4] = {-2.6e-4, -2.7e-5, -4.2e-4, -1.5e-3};
inline constexpr double kTable1Std[4] = {3.4532, 2.9461, 2.0199, 2.6823};

// Table II: restoration error per experiment (output - original, output translated back one cycle).
inline constexpr double kPhaseMean[kExperiments] = {-0.0378, -0.0300, -0.0456};
inline constexpr double kPhaseStd[kExperiments] = {0.0383, 0.0141, 0.0113};
inline constexpr double kHipMean[kExperiments] = {0.1888, -2.1999, -2.6807};
inline constexpr double kHipStd[kExperiments] = {7.1506, 6.1676, 4.7426};
inline constexpr double kKneeMean[kExperiments] = {-2.1223, 2.8640, 1.1271};
inline constexpr double kKneeStd[kExperiments] = {6.1905, 8.8241, 8.1681};

// Table III: arm-leg phase difference in the current cycle, original data and output per experiment.
inline constexpr double kTable3OriginalMean = 0.0254, kTable3OriginalStd = 0.0242;
inline constexpr double kTable3OutputMean[kExperiments] = {-0.0611, 0.0433, -0.0089};
inline constexpr double kTable3OutputStd[kExperiments] = {0.0348, 0.0250, 0.0093};

// Condition number of the paper's eq. (8) reference matrix (computed from its printed vectors).
inline constexpr double kReferenceCondition = 1500.0;

}  // namespace rehab::paper
