// The lifecycle state machine alone: allowed transitions, failures, errors, shutdown from every state.
#include "rehab/components/lifecycle.hpp"

#include <gtest/gtest.h>

namespace rehab::components {
namespace {

using S = LifecycleState;
using T = Transition;

CallbackResult ok() { return CallbackResult::kSuccess; }

TEST(Lifecycle, HappyPathLikeRos2ManagedNodes) {
  Lifecycle lc;
  EXPECT_EQ(lc.state(), S::kUnconfigured);
  EXPECT_EQ(lc.request(T::kConfigure, ok).to, S::kInactive);
  EXPECT_EQ(lc.request(T::kActivate, ok).to, S::kActive);
  EXPECT_EQ(lc.request(T::kDeactivate, ok).to, S::kInactive);
  EXPECT_EQ(lc.request(T::kCleanup, ok).to, S::kUnconfigured);
  const TransitionOutcome r = lc.request(T::kShutdown, ok);
  EXPECT_TRUE(r.allowed);
  EXPECT_EQ(r.from, S::kUnconfigured);
  EXPECT_EQ(r.to, S::kFinalized);
}

TEST(Lifecycle, DisallowedTransitionsDoNotRunTheCallbackNorMove) {
  Lifecycle lc;
  int calls = 0;
  auto counted = [&] {
    ++calls;
    return CallbackResult::kSuccess;
  };
  for (T t : {T::kActivate, T::kDeactivate, T::kCleanup}) {
    const TransitionOutcome r = lc.request(t, counted);
    EXPECT_FALSE(r.allowed) << to_string(t);
    EXPECT_EQ(r.to, S::kUnconfigured);
  }
  EXPECT_EQ(calls, 0);
  lc.request(T::kConfigure, ok);
  EXPECT_FALSE(lc.request(T::kConfigure, counted).allowed);
  lc.request(T::kActivate, ok);
  EXPECT_FALSE(lc.request(T::kActivate, counted).allowed);
  EXPECT_FALSE(lc.request(T::kCleanup, counted).allowed);
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(lc.state(), S::kActive);
}

TEST(Lifecycle, FailureStaysErrorGoesToUnconfigured) {
  Lifecycle lc;
  const TransitionOutcome f = lc.request(T::kConfigure, [] { return CallbackResult::kFailure; });
  EXPECT_TRUE(f.allowed);
  EXPECT_FALSE(f.succeeded);
  EXPECT_EQ(lc.state(), S::kUnconfigured);
  lc.request(T::kConfigure, ok);
  lc.request(T::kActivate, [] { return CallbackResult::kFailure; });
  EXPECT_EQ(lc.state(), S::kInactive);
  lc.request(T::kActivate, ok);
  const TransitionOutcome e = lc.request(T::kDeactivate, [] { return CallbackResult::kError; });
  EXPECT_FALSE(e.succeeded);
  EXPECT_EQ(e.to, S::kUnconfigured);
}

TEST(Lifecycle, ShutdownFromEveryPrimaryStateEvenIfItsCallbackFails) {
  for (int start = 0; start < 3; ++start) {
    Lifecycle lc;
    if (start >= 1) lc.request(T::kConfigure, ok);
    if (start >= 2) lc.request(T::kActivate, ok);
    const TransitionOutcome r = lc.request(T::kShutdown, [] { return CallbackResult::kFailure; });
    EXPECT_TRUE(r.allowed);
    EXPECT_EQ(r.to, S::kFinalized);
    // Finalized is final.
    for (T t : {T::kConfigure, T::kCleanup, T::kActivate, T::kDeactivate, T::kShutdown})
      EXPECT_FALSE(lc.request(t, ok).allowed);
  }
}

TEST(Lifecycle, NamesAndIds) {
  for (std::uint8_t id = 1; id <= 5; ++id) {
    const auto t = transition_from_id(id);
    ASSERT_TRUE(t);
    EXPECT_EQ(parse_transition(to_string(*t)), t);
  }
  EXPECT_FALSE(transition_from_id(0));
  EXPECT_FALSE(transition_from_id(6));
  EXPECT_FALSE(parse_transition("explode"));
  EXPECT_EQ(to_string(S::kActive), "active");
}

}  // namespace
}  // namespace rehab::components
