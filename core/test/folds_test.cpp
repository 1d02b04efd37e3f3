// Cross-validation folds: keys dealt round robin in order of first appearance, never split; by item when
// there are fewer groups than folds.
#include "rehab/core/folds.hpp"

#include <gtest/gtest.h>

#include "rehab/core/error.hpp"

namespace rehab {
namespace {

TEST(Folds, KeysAreDealtRoundRobinInOrderOfFirstAppearance) {
  // Keys 7, 3, 9, 5 appear in that order: indices 0, 1, 2, 3, dealt into 3 folds.
  EXPECT_EQ(round_robin_folds({7, 7, 3, 9, 3, 5, 7}, 3), (std::vector<int>{0, 0, 1, 2, 1, 0, 0}));
  // No more keys than folds: each key its own fold.
  EXPECT_EQ(round_robin_folds({4, 2, 4}, 5), (std::vector<int>{0, 1, 0}));
  EXPECT_TRUE(round_robin_folds({}, 2).empty());
  EXPECT_THROW(round_robin_folds({1}, 0), InputError);
}

TEST(Folds, GroupFoldsAreByItemWithFewerGroupsThanFolds) {
  EXPECT_EQ(group_folds({0, 0, 1, 1, 2, 2}, 3), (std::vector<int>{0, 0, 1, 1, 2, 2}));
  EXPECT_EQ(group_folds({0, 0, 1, 1, 1}, 3), (std::vector<int>{0, 1, 2, 0, 1}));  // 2 groups < 3 folds
}

TEST(Folds, ItemKeysMakeEveryItemItsOwnKey) {
  EXPECT_EQ(item_keys(4), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(round_robin_folds(item_keys(5), 2), (std::vector<int>{0, 1, 0, 1, 0}));
}

}  // namespace
}  // namespace rehab
