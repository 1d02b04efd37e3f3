// Cross-validation folds, one rule for every cross-validation of calibration (the whole-cycle map's, the
// unlike-walker guard's, the play choice's, the blend's): keys (trials, walkers, sources) in order of first
// appearance, dealt round robin, so that a key is never split between folds.
//
//   std::vector<int> fold_of = rehab::round_robin_folds(walker_of_row, 10);  // row i's fold, in [0, 10)
//   std::vector<int> fold_of = rehab::group_folds(trial_of_row, 5);          // by trial, or by row
//   // trial i in fold i % 5:
//   std::vector<int> fold_of = rehab::round_robin_folds(rehab::item_keys(trials.size()), 5);
#pragma once

#include <cstddef>
#include <vector>

namespace rehab {

// fold_of[i] = (index of keys[i] among the distinct keys, in order of first appearance) mod folds: a key per
// fold when there are no more keys than folds. Requires folds >= 1.
std::vector<int> round_robin_folds(const std::vector<int>& keys, int folds);

// By group (round_robin_folds) when there are at least `folds` groups, else by item (item i in fold
// i mod folds): how the whole-cycle map folds its calibration cycles by trial. Requires folds >= 1.
std::vector<int> group_folds(const std::vector<int>& groups, int folds);

// 0, 1, ..., count - 1: each item its own key.
std::vector<int> item_keys(std::size_t count);

}  // namespace rehab
