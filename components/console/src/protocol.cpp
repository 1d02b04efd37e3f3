#include "rehab/console/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "rehab/components/lifecycle.hpp"
#include "rehab/components/messages.hpp"
#include "rehab_msgs/msg/LifecycleCommand.h"

namespace rehab::console {

using nlohmann::json;
namespace Cmd = rehab_msgs::msg::LifecycleCommand_Constants;

std::optional<Subprotocol> choose_subprotocol(const std::vector<std::string>& requested) {
  for (const std::string& p : requested) {
    if (p == kFoxgloveSubprotocol) return Subprotocol::kFoxglove;
    if (p == kPageSubprotocol) return Subprotocol::kPage;
  }
  return std::nullopt;
}

// ---- foxglove.websocket.v1 -------------------------------------------------------------------------------

std::string foxglove_server_info(const std::string& name, const std::string& session_id) {
  return json{{"op", "serverInfo"},
              {"name", name},
              {"capabilities", json::array()},
              {"supportedEncodings", {"cdr"}},
              {"metadata", json::object()},
              {"sessionId", session_id}}
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string foxglove_advertise(const std::vector<FoxgloveChannel>& channels) {
  json list = json::array();
  for (const FoxgloveChannel& c : channels)
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", "cdr"},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", "ros2msg"}});
  return json{{"op", "advertise"}, {"channels", list}}.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string foxglove_status(int level, const std::string& message) {
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump(-1, ' ', false,
                                                                             json::error_handler_t::replace);
}

namespace {
template <class Int>
void put_le(std::string& out, Int v) {
  for (std::size_t i = 0; i < sizeof(Int); ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
}  // namespace

std::string foxglove_message_data(std::uint32_t subscription_id, std::uint64_t receive_ns,
                                  const std::vector<std::uint8_t>& cdr) {
  std::string out;
  out.reserve(1 + 4 + 8 + cdr.size());
  out.push_back(static_cast<char>(0x01));
  put_le(out, subscription_id);
  put_le(out, receive_ns);
  out.append(reinterpret_cast<const char*>(cdr.data()), cdr.size());
  return out;
}

namespace {

// A JSON number that is a whole number 0..2^32-1, else a ProtocolError-style message.
std::optional<std::uint32_t> as_u32(const json& v) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0)) return std::nullopt;
  const auto x = v.get<std::uint64_t>();
  if (x > 0xffffffffu) return std::nullopt;
  return static_cast<std::uint32_t>(x);
}

}  // namespace

FoxgloveClientOp parse_foxglove_client_op(const std::string& text) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return ProtocolError{"not a JSON object"};
  const auto op = j.find("op");
  if (op == j.end() || !op->is_string()) return ProtocolError{"no \"op\" string"};
  const std::string name = op->get<std::string>();
  if (name == "subscribe") {
    const auto subs = j.find("subscriptions");
    if (subs == j.end() || !subs->is_array()) return ProtocolError{"subscribe: no \"subscriptions\" array"};
    FoxgloveSubscribe out;
    for (const json& s : *subs) {
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId"))
        return ProtocolError{"subscribe: a subscription without \"id\" and \"channelId\""};
      const auto id = as_u32(s["id"]);
      const auto channel = as_u32(s["channelId"]);
      if (!id || !channel) return ProtocolError{"subscribe: \"id\" and \"channelId\" must be uint32"};
      out.subscriptions.emplace_back(*id, *channel);
    }
    return out;
  }
  if (name == "unsubscribe") {
    const auto ids = j.find("subscriptionIds");
    if (ids == j.end() || !ids->is_array()) return ProtocolError{"unsubscribe: no \"subscriptionIds\" array"};
    FoxgloveUnsubscribe out;
    for (const json& v : *ids) {
      const auto id = as_u32(v);
      if (!id) return ProtocolError{"unsubscribe: subscription ids must be uint32"};
      out.subscription_ids.push_back(*id);
    }
    return out;
  }
  return ProtocolError{"op \"" + name + "\" is not supported by this server (capabilities: none)"};
}

// ---- rehab.console.v1: server -> page ------------------------------------------------------------------

bool thin(Series& s, std::size_t max_samples) {
  const std::size_t n = s.size();
  if (n <= max_samples) return false;
  if (max_samples == 0) {
    s = Series{};
    return true;
  }
  Series out;
  // Indices round((n - 1) * k / (max - 1)), k = 0..max-1: evenly spaced, first and last kept.
  for (std::size_t k = 0; k < max_samples; ++k) {
    const std::size_t i =
        max_samples == 1
            ? n - 1
            : static_cast<std::size_t>(std::llround(static_cast<double>(n - 1) * static_cast<double>(k) /
                                                    static_cast<double>(max_samples - 1)));
    out.push(s.t[i], s.a[i], s.b[i]);
  }
  s = std::move(out);
  return true;
}

namespace {

// NaN and infinities are not JSON: null.
json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json numbers(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(number_or_null(x));
  return a;
}

void put_series(json& j, const char* key, const std::optional<Series>& s, const char* a, const char* b) {
  if (!s || s->empty()) return;
  j[key] = {{"t", numbers(s->t)}, {a, numbers(s->a)}, {b, numbers(s->b)}};
}

}  // namespace

std::string page_frame_json(const PageFrame& f) {
  json j = {{"op", "frame"}, {"t", number_or_null(f.t)}};
  put_series(j, "arm", f.arm, "shoulder", "elbow");
  put_series(j, "setpoint", f.setpoint, "hip", "knee");
  put_series(j, "actuator", f.actuator, "hip", "knee");
  put_series(j, "leg", f.leg, "hip", "knee");
  if (f.thinned) j["thinned"] = true;
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string page_hello_json(const PageHello& h) {
  return json{{"op", "hello"},
              {"version", h.version},
              {"node", h.node},
              {"domain", h.domain},
              {"page_rate_hz", h.page_rate_hz},
              {"control_requires_token", h.control_requires_token}}
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string page_reference_json(const Reference& r) {
  return json{{"op", "reference"}, {"cycle", r.cycle},      {"start_t", number_or_null(r.start_t)},
              {"t", numbers(r.t)}, {"hip", numbers(r.hip)}, {"knee", numbers(r.knee)}}
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string page_result_json(std::int64_t id, bool ok, const std::string& error) {
  json j = {{"op", "result"}, {"id", id}, {"ok", ok}};
  if (!ok) j["error"] = error;
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

// ---- rehab.console.v1: page -> server ------------------------------------------------------------------

PageCommandOrError parse_page_command(const std::string& text) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return PageCommandError{0, "not a JSON object"};
  std::int64_t id = 0;
  if (const auto it = j.find("id"); it != j.end()) {
    if (!it->is_number_integer()) return PageCommandError{0, "\"id\" must be an integer"};
    id = it->get<std::int64_t>();
  }
  const auto op = j.find("op");
  if (op == j.end() || !op->is_string()) return PageCommandError{id, "no \"op\" string"};
  if (op->get<std::string>() != "command")
    return PageCommandError{id,
                            "op \"" + op->get<std::string>() + "\" is not one the console takes (command)"};
  const auto text_of = [&](const char* key) -> std::optional<std::string> {
    const auto it = j.find(key);
    if (it == j.end() || it->is_null()) return std::string();
    if (!it->is_string()) return std::nullopt;
    return it->get<std::string>();
  };
  const auto action = text_of("action");
  const auto token = text_of("token");
  if (!action || action->empty()) return PageCommandError{id, "no \"action\" string"};
  if (!token) return PageCommandError{id, "\"token\" must be a string"};
  PageCommand c;
  c.id = id;
  c.action_name = *action;
  c.token = *token;
  if (*action == "estop") {
    c.action = Action::kEstop;
  } else if (*action == "rearm") {
    c.action = Action::kRearm;
  } else if (*action == "session_start") {
    c.action = Action::kSessionStart;
  } else if (*action == "session_stop") {
    c.action = Action::kSessionStop;
  } else if (*action == "lifecycle") {
    c.action = Action::kLifecycle;
    const auto node = text_of("node");
    const auto transition = text_of("transition");
    if (!node || node->empty()) return PageCommandError{id, "lifecycle: no \"node\" string"};
    if (!transition) return PageCommandError{id, "lifecycle: \"transition\" must be a string"};
    const auto t = components::parse_transition(*transition);
    // Shutdown is not offered: a node shut down from the page cannot be brought back from it.
    if (!t || *t == components::Transition::kShutdown)
      return PageCommandError{id, "lifecycle: transition '" + *transition +
                                      "' is not one of configure, activate, deactivate, cleanup"};
    c.node = *node;
    c.transition = *transition;
  } else {
    return PageCommandError{
        id, "action '" + *action + "' is not one of estop, rearm, session_start, session_stop, lifecycle"};
  }
  return c;
}

bool token_matches(std::string_view given, std::string_view configured) {
  // Every byte of the longer one is looked at, whatever differs where: the time tells only the lengths.
  const std::size_t n = std::max(given.size(), configured.size());
  unsigned diff = given.size() == configured.size() ? 0u : 1u;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char g = i < given.size() ? static_cast<unsigned char>(given[i]) : 0;
    const unsigned char c = i < configured.size() ? static_cast<unsigned char>(configured[i]) : 0;
    diff |= static_cast<unsigned>(g ^ c);
  }
  // volatile: keep the compiler from ending the loop early once diff is known non-zero.
  volatile unsigned result = diff;
  return result == 0;
}

std::string refusal_of(const PageCommand& c, const std::string& configured_token) {
  if (c.action == Action::kEstop) return "";
  if (configured_token.empty()) return "no operator token configured";
  if (!token_matches(c.token, configured_token)) return "operator token refused";
  return "";
}

LifecycleCommandFields lifecycle_command_of(const PageCommand& c) {
  switch (c.action) {
    case Action::kEstop:
      return {"", Cmd::ESTOP};
    case Action::kRearm:
      return {"", Cmd::REARM};
    case Action::kSessionStart:
      return {"calibration", *components::lifecycle_command_id("session_start")};
    case Action::kSessionStop:
      return {"calibration", *components::lifecycle_command_id("session_stop")};
    case Action::kLifecycle:
      break;
  }
  return {c.node, *components::lifecycle_command_id(c.transition)};  // checked by parse_page_command
}

// ---- HTTP ------------------------------------------------------------------------------------------------

std::optional<std::string> web_file_of(const std::string& target) {
  std::string path = target.substr(0, target.find_first_of("?#"));
  if (path.empty() || path[0] != '/') return std::nullopt;
  path.erase(0, 1);
  if (path.empty()) return std::string("index.html");
  if (path[0] == '.') return std::nullopt;
  for (char ch : path) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                    ch == '.' || ch == '-' || ch == '_';
    if (!ok) return std::nullopt;  // '/', '%', '\\': no directories, no escapes
  }
  if (path.find("..") != std::string::npos) return std::nullopt;
  return path;
}

std::string content_type_of(const std::string& file_name) {
  const auto dot = file_name.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : file_name.substr(dot + 1);
  if (ext == "html" || ext == "htm") return "text/html; charset=utf-8";
  if (ext == "js") return "text/javascript; charset=utf-8";
  if (ext == "css") return "text/css; charset=utf-8";
  if (ext == "json") return "application/json";
  if (ext == "png") return "image/png";
  if (ext == "svg") return "image/svg+xml";
  if (ext == "ico") return "image/x-icon";
  if (ext == "txt" || ext == "md") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

}  // namespace rehab::console
