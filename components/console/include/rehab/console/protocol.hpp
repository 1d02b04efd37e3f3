// The operator console's wire formats (docs/CONSOLE.md), as pure functions of their inputs: no sockets, no
// DDS, no clock. rehab-console (components/console/console_component.cpp) moves the bytes; everything it says
// to a Foxglove client or to the operator page is made here, and everything it takes from them is parsed
// here.
//
//   using namespace rehab::console;
//   std::string info = foxglove_server_info("rehab-console", "session-1");           // JSON text frame
//   std::string data = foxglove_message_data(subscription, receive_ns, cdr_bytes);   // binary frame
//   Series s;  s.push(1.25, 10.0, 20.0);  thin(s, 50);                               // page series
//   if (!token_matches(given, configured)) ... ;                                      // constant time
//   PageCommandOrError c = parse_page_command(R"({"op":"command","id":1,"action":"estop"})");
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace rehab::console {

// ---- Subprotocols --------------------------------------------------------------------------------------
inline constexpr std::string_view kFoxgloveSubprotocol = "foxglove.websocket.v1";
inline constexpr std::string_view kPageSubprotocol = "rehab.console.v1";

enum class Subprotocol { kFoxglove, kPage };

// The subprotocol the server speaks to a client that offered `requested` (Sec-WebSocket-Protocol, in the
// client's order of preference): the first one it knows; nullopt when it knows none.
std::optional<Subprotocol> choose_subprotocol(const std::vector<std::string>& requested);

// ---- foxglove.websocket.v1 (https://github.com/foxglove/ws-protocol, docs/spec.md) ----------------------
struct FoxgloveChannel {
  std::uint32_t id = 0;
  std::string topic;        // ROS 2 name: /rehab/arm/joint_states
  std::string schema_name;  // sensor_msgs/msg/JointState
  std::string schema;       // the ROS 2 message definition text (ros2msg), as rosbag2 stores it
};

std::string foxglove_server_info(const std::string& name, const std::string& session_id);
std::string foxglove_advertise(const std::vector<FoxgloveChannel>& channels);
// A "status" op: level 0 info, 1 warning, 2 error (shown to the user by Foxglove).
std::string foxglove_status(int level, const std::string& message);
// Binary messageData: opcode 0x01, uint32 subscription id, uint64 receive time (ns), then `cdr` (with its
// 4-byte encapsulation header), little-endian.
std::string foxglove_message_data(std::uint32_t subscription_id, std::uint64_t receive_ns,
                                  const std::vector<std::uint8_t>& cdr);

struct FoxgloveSubscribe {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscriptions;  // (subscription id, channel id)
};
struct FoxgloveUnsubscribe {
  std::vector<std::uint32_t> subscription_ids;
};
struct ProtocolError {
  std::string message;  // what is wrong with the client's frame, for a status/result answer
};
using FoxgloveClientOp = std::variant<FoxgloveSubscribe, FoxgloveUnsubscribe, ProtocolError>;
// A text frame from a Foxglove client. Ops the console does not offer (advertise, publish, getParameters,
// ...) and malformed JSON are a ProtocolError naming the op or field.
FoxgloveClientOp parse_foxglove_client_op(const std::string& text);

// ---- rehab.console.v1: server -> page ------------------------------------------------------------------
// One stream of samples for the page: times (s) and two angle channels (degrees; NaN for "none").
struct Series {
  std::vector<double> t, a, b;
  void push(double time, double first, double second) {
    t.push_back(time);
    a.push_back(first);
    b.push_back(second);
  }
  std::size_t size() const { return t.size(); }
  bool empty() const { return t.empty(); }
};

// Keeps at most `max_samples` of `s`, evenly spaced, always the last one (the page draws up to "now").
// Returns true when samples were dropped.
bool thin(Series& s, std::size_t max_samples);

struct PageFrame {
  double t = 0.0;                                      // seconds since the console started
  std::optional<Series> arm, setpoint, actuator, leg;  // nullopt or empty: omitted
  bool thinned = false;
};
// {"op":"frame","t":..,"arm":{"t":[..],"shoulder":[..],"elbow":[..]},"setpoint":{"t","hip","knee"},...};
// NaN as null.
std::string page_frame_json(const PageFrame& f);

struct PageHello {
  std::string version;
  std::string node;
  int domain = 0;
  double page_rate_hz = 30.0;
  bool control_requires_token = true;
};
std::string page_hello_json(const PageHello& h);

// The restored cycle (rt/rehab/leg/restored_cycle) in degrees.
struct Reference {
  std::int64_t cycle = -1;  // from frame_id "cycle=<id>"; -1 when it has none
  double start_t = 0.0;
  std::vector<double> t, hip, knee;
};
std::string page_reference_json(const Reference& r);

std::string page_result_json(std::int64_t id, bool ok, const std::string& error);

// ---- rehab.console.v1: page -> server ------------------------------------------------------------------
enum class Action { kEstop, kRearm, kSessionStart, kSessionStop, kLifecycle };
struct PageCommand {
  std::int64_t id = 0;
  Action action = Action::kEstop;
  std::string action_name;  // as sent, for logs
  std::string node;         // kLifecycle only
  std::string transition;   // kLifecycle only: configure, activate, deactivate, cleanup
  std::string token;        // "" when missing
};
struct PageCommandError {
  std::int64_t id = 0;  // the command's id when it had one, else 0
  std::string message;
};
using PageCommandOrError = std::variant<PageCommand, PageCommandError>;
PageCommandOrError parse_page_command(const std::string& text);

// The console's control rule: the E-stop is always allowed; every other action needs `given` to equal the
// configured token, and nothing is allowed while none is configured. "" when allowed, else the reason
// given to the page ("operator token refused", "no operator token configured").
std::string refusal_of(const PageCommand& c, const std::string& configured_token);

// Equality of two secrets in a time that depends on their lengths only, never on where they differ.
bool token_matches(std::string_view given, std::string_view configured);

// What goes on rt/rehab/lifecycle/command for `c` (rehab_msgs LifecycleCommand node and transition): the
// E-stop and re-arm to every node, as `rehab estop` / `rehab rearm` send them; the session commands to
// `calibration`; a lifecycle transition to its node.
struct LifecycleCommandFields {
  std::string node;
  std::uint8_t transition = 0;
};
LifecycleCommandFields lifecycle_command_of(const PageCommand& c);

// ---- HTTP ------------------------------------------------------------------------------------------------
// The file of web_root a GET of `target` asks for ("/" -> "index.html"; a query or fragment is ignored):
// a plain file name of letters, digits, '.', '-' and '_' (no '/', no "..", no leading '.'); nullopt for
// anything else (404).
std::optional<std::string> web_file_of(const std::string& target);
// Content-Type by extension (text/html; charset=utf-8, ...); application/octet-stream when unknown.
std::string content_type_of(const std::string& file_name);

}  // namespace rehab::console
