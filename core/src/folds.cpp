#include "rehab/core/folds.hpp"

#include <map>
#include <numeric>

#include "rehab/core/error.hpp"

namespace rehab {

std::vector<int> round_robin_folds(const std::vector<int>& keys, int folds) {
  require(folds >= 1, "cross-validation: need at least 1 fold");
  std::map<int, int> index;
  std::vector<int> fold_of(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i)
    fold_of[i] = index.emplace(keys[i], static_cast<int>(index.size())).first->second % folds;
  return fold_of;
}

std::vector<int> group_folds(const std::vector<int>& groups, int folds) {
  std::vector<int> fold_of = round_robin_folds(groups, folds);
  std::map<int, int> distinct;
  for (int g : groups) distinct.emplace(g, 0);
  if (static_cast<int>(distinct.size()) < folds)
    for (std::size_t i = 0; i < fold_of.size(); ++i)
      fold_of[i] = static_cast<int>(i % static_cast<std::size_t>(folds));
  return fold_of;
}

std::vector<int> item_keys(std::size_t count) {
  std::vector<int> keys(count);
  std::iota(keys.begin(), keys.end(), 0);
  return keys;
}

}  // namespace rehab
