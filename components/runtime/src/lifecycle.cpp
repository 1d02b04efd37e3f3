#include "rehab/components/lifecycle.hpp"

namespace rehab::components {

std::string_view to_string(LifecycleState state) {
  switch (state) {
    case LifecycleState::kUnconfigured:
      return "unconfigured";
    case LifecycleState::kInactive:
      return "inactive";
    case LifecycleState::kActive:
      return "active";
    case LifecycleState::kFinalized:
      return "finalized";
  }
  return "unknown";
}

std::string_view to_string(Transition transition) {
  switch (transition) {
    case Transition::kConfigure:
      return "configure";
    case Transition::kCleanup:
      return "cleanup";
    case Transition::kActivate:
      return "activate";
    case Transition::kDeactivate:
      return "deactivate";
    case Transition::kShutdown:
      return "shutdown";
  }
  return "unknown";
}

std::optional<Transition> parse_transition(std::string_view name) {
  for (std::uint8_t id = 1; id <= 5; ++id) {
    const auto t = static_cast<Transition>(id);
    if (name == to_string(t)) return t;
  }
  return std::nullopt;
}

std::optional<Transition> transition_from_id(std::uint8_t id) {
  if (id < 1 || id > 5) return std::nullopt;
  return static_cast<Transition>(id);
}

std::optional<LifecycleState> Lifecycle::target(Transition transition) const {
  using S = LifecycleState;
  switch (transition) {
    case Transition::kConfigure:
      if (state_ == S::kUnconfigured) return S::kInactive;
      break;
    case Transition::kCleanup:
      if (state_ == S::kInactive) return S::kUnconfigured;
      break;
    case Transition::kActivate:
      if (state_ == S::kInactive) return S::kActive;
      break;
    case Transition::kDeactivate:
      if (state_ == S::kActive) return S::kInactive;
      break;
    case Transition::kShutdown:
      if (state_ != S::kFinalized) return S::kFinalized;
      break;
  }
  return std::nullopt;
}

TransitionOutcome Lifecycle::request(Transition transition, const std::function<CallbackResult()>& callback) {
  TransitionOutcome out;
  out.from = state_;
  const std::optional<LifecycleState> to = target(transition);
  if (!to) {
    out.to = state_;
    return out;
  }
  out.allowed = true;
  const CallbackResult result = callback ? callback() : CallbackResult::kSuccess;
  out.succeeded = result == CallbackResult::kSuccess;
  if (transition == Transition::kShutdown || out.succeeded)
    state_ = *to;
  else if (result == CallbackResult::kError)
    state_ = LifecycleState::kUnconfigured;
  out.to = state_;
  return out;
}

}  // namespace rehab::components
