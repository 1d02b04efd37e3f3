// The ROS 2 managed-node state machine, without any I/O: which transition is allowed in which state and
// where it leads. The component runtime (node.hpp) drives it from the lifecycle command topic.
//
//   rehab::components::Lifecycle lc;                                     // unconfigured
//   auto r = lc.request(Transition::kConfigure, [] { return CallbackResult::kSuccess; });
//   // r.to == LifecycleState::kInactive
//
// Transitions (primary states only; the ROS 2 transition states are the callbacks themselves):
//   configure   unconfigured -> inactive      cleanup     inactive -> unconfigured
//   activate    inactive -> active            deactivate  active -> inactive
//   shutdown    unconfigured | inactive | active -> finalized
// A callback that fails leaves the state where it was; one that errors (throws in the component) sends it to
// unconfigured, as ROS 2's error processing does; shutdown ends in finalized whatever its callback returns.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string_view>

namespace rehab::components {

enum class LifecycleState : std::uint8_t { kUnconfigured, kInactive, kActive, kFinalized };

// Ids as in ROS 2 lifecycle_msgs/msg/Transition where one exists; kShutdown stands for its three
// *_SHUTDOWN transitions. Same numbers as rehab_msgs/msg/LifecycleCommand.
enum class Transition : std::uint8_t {
  kConfigure = 1,
  kCleanup = 2,
  kActivate = 3,
  kDeactivate = 4,
  kShutdown = 5
};

enum class CallbackResult : std::uint8_t { kSuccess, kFailure, kError };

std::string_view to_string(LifecycleState state);
std::string_view to_string(Transition transition);
std::optional<Transition> parse_transition(std::string_view name);  // "configure", "activate", ...
std::optional<Transition> transition_from_id(std::uint8_t id);

struct TransitionOutcome {
  bool allowed = false;    // the transition exists from the state it was requested in
  bool succeeded = false;  // ... and its callback returned kSuccess
  LifecycleState from = LifecycleState::kUnconfigured;
  LifecycleState to = LifecycleState::kUnconfigured;  // state after the request
};

class Lifecycle final {
 public:
  LifecycleState state() const { return state_; }

  // Where `transition` leads from the current state; nullopt when it is not allowed there.
  std::optional<LifecycleState> target(Transition transition) const;

  // Runs `callback` only when the transition is allowed, then moves as described above.
  TransitionOutcome request(Transition transition, const std::function<CallbackResult()>& callback);

 private:
  LifecycleState state_ = LifecycleState::kUnconfigured;
};

}  // namespace rehab::components
