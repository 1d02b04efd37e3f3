// rehab-console: the operator's console (docs/CONSOLE.md). A component like the others (params file
// components/config/console.params.yaml, lifecycle, diagnostics "rehab/console") that joins the rig's domain,
// reads every rig topic and serves on ONE port (listen.address, default 127.0.0.1; listen.port, default
// 8765):
//   - HTTP: the operator page's files from web_root (GET /, /console.js, ...) and GET /status.json;
//   - WebSocket foxglove.websocket.v1: every rig topic advertised with its ROS 2 definition, every sample of
//     a subscribed channel as CDR bytes (Foxglove Studio, Lichtblick);
//   - WebSocket rehab.console.v1: the page's frames at page_rate_hz in degrees, the restored reference
//     cycles, the rig's status, and the operator's commands (E-stop always; the rest with operator_token).
// It is never in the safety path: it writes nothing periodic, only the commands an operator sends, and the
// rig runs the same whether it is up, down or stalled. Each client has a bounded queue (client_queue_frames):
// a client that does not read loses its oldest frames (frames_dropped), never a DDS sample.
//
//   rehab-console --domain 7 --param operator_token=$(head -c 16 /dev/urandom | xxd -p) --port 0
//   # stdout: rehab-console: listening on http://127.0.0.1:PORT/
#include "console_component.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "rehab/bag/message_definitions.hpp"
#include "rehab/bag/rig_bag.hpp"
#include "rehab/components/messages.hpp"
#include "rehab/components/node.hpp"
#include "rehab/console/protocol.hpp"
#include "rehab/console/status.hpp"
#include "rehab/core/error.hpp"
#include "rehab/io/model_yaml.hpp"
#include "rehab/version.hpp"
#include "rehab_msgs/msg/ActuatorSafetyPubSubTypes.h"
#include "rehab_msgs/msg/CalibrationModelPubSubTypes.h"
#include "rehab_msgs/msg/LifecycleCommandPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"
#include "web_server.hpp"

#ifndef REHAB_CONSOLE_WEB_DIR
#error "REHAB_CONSOLE_WEB_DIR must be defined (components/console/web)"
#endif

namespace rehab::components {
namespace {

namespace fs = std::filesystem;
using console::Subprotocol;
using console::WebServer;
using CommandWriter = Writer<rehab_msgs::msg::LifecycleCommand, rehab_msgs::msg::LifecycleCommandPubSubType>;

// A page frame carries at most this many samples per stream (100 Hz streams bring 3 or 4 per frame at 30/s;
// more only after a stall), the rest thinned out.
constexpr std::size_t kMaxSamplesPerFrame = 50;
// What a stream may pile up between two ticks before its oldest half goes (a tick held up for seconds).
constexpr std::size_t kMaxPendingSamples = 20000;
constexpr double kStatusPeriod_s = 0.5;

std::uint64_t now_wall_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

double deg_at(const std::vector<double>& v, std::size_t i) {
  return i < v.size() ? wire_to_deg(v[i]) : std::nan("");
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class Console final : public Component {
 public:
  Console(Node& node, Params& p) : node_(node), started_(Clock::now()) {
    address_ = p.get_string("listen.address", "127.0.0.1");
    port_ = static_cast<std::uint16_t>(p.get_int("listen.port", 8765, 0, 65535));
    token_ = p.get_string("operator_token", "");
    web_root_ = p.get_string("web_root", "");
    if (web_root_.empty()) web_root_ = REHAB_CONSOLE_WEB_DIR;
    page_rate_hz_ = p.get_double("page_rate_hz", 30.0, 1.0, 120.0);
    queue_frames_ = static_cast<std::size_t>(p.get_int("client_queue_frames", 64, 2, 100000));
    buffer_bytes_ = static_cast<std::size_t>(p.get_int("client_buffer_bytes", 262144, 4096, 1 << 26));
  }

  void on_configure() override {
    std::error_code ec;
    require(fs::is_directory(web_root_, ec),
            "parameter 'web_root': '" + web_root_ + "' is not a directory (the page's files)");
    auto commands = std::make_unique<CommandWriter>(node_.participant(), topics::kLifecycleCommand);
    WebServer::Handlers h;
    h.opened = [this](WebServer::ClientId id, Subprotocol p, const std::string& peer) {
      opened(id, p, peer);
    };
    h.closed = [this](WebServer::ClientId id) { closed(id); };
    h.text = [this](WebServer::ClientId id, const std::string& text) { text_from(id, text); };
    h.http = [this](const std::string& target) { return http(target); };
    WebServer::Options o;
    o.address = address_;
    o.port = port_;
    o.queue_frames = queue_frames_;
    o.max_buffered_bytes = buffer_bytes_;
    auto server = std::make_unique<WebServer>(o, std::move(h));
    commands_ = std::move(commands);
    {
      std::lock_guard<std::mutex> lock(server_mutex_);
      server_ = std::move(server);
    }
    const std::string host = address_.find(':') == std::string::npos ? address_ : "[" + address_ + "]";
    std::cout << "rehab-console: listening on http://" << host << ":" << server_->port() << "/" << std::endl;
    subscribe_rig_topics();
  }

  void on_activate() override { active_ = true; }
  void on_deactivate() override { active_ = false; }

  void on_cleanup() override {
    active_ = false;
    subscriptions_.clear();  // first: no sample arrives for a server that is gone
    std::unique_ptr<WebServer> server;
    {
      std::lock_guard<std::mutex> lock(server_mutex_);
      server = std::move(server_);
    }
    server.reset();
    commands_.reset();
    channels_.clear();
  }

  Clock::time_point on_tick(Clock::time_point now) override {
    send_frame(now);
    const double t = seconds_since_start(now);
    bool due = false;
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      due = status_dirty_ || t - last_status_s_ >= kStatusPeriod_s;
      status_dirty_ = false;
    }
    if (due) {
      last_status_s_ = t;
      broadcast_page(status_text());
    }
    next_tick_ +=
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / page_rate_hz_));
    if (next_tick_ < now) next_tick_ = now;  // behind (a stall): no burst of frames to catch up
    return next_tick_;
  }

  void diagnose(Diagnosis& d) override {
    // The DDS readers' matched counts first, with no lock of ours held: Fast DDS holds a reader's mutex
    // while its listener runs sample(), which takes ours.
    std::vector<int> writers;
    for (const auto& s : subscriptions_) writers.push_back(s->matched());
    std::lock_guard<std::mutex> lock(server_mutex_);
    d.add("listening", server_ ? address_ + ":" + std::to_string(server_->port()) : std::string("no"));
    d.add("clients", static_cast<std::uint64_t>(server_ ? server_->clients() : 0));
    d.add("page_clients", static_cast<std::uint64_t>(server_ ? server_->clients(Subprotocol::kPage) : 0));
    d.add("foxglove_clients",
          static_cast<std::uint64_t>(server_ ? server_->clients(Subprotocol::kFoxglove) : 0));
    d.add("frames_sent", server_ ? server_->frames_sent() : 0);
    d.add("frames_dropped", server_ ? server_->frames_dropped() : 0);
    d.add("samples_received", samples_.load());
    d.add("commands_accepted", accepted_.load());
    d.add("commands_refused", refused_.load());
    d.add("operator_token", std::string(token_.empty() ? "none (control refused)" : "set"));
    // The writers each reader has matched: "is the console seeing the sensor bridge?" (and the tests wait for
    // it before a replay starts, as discovery is not symmetric).
    for (std::size_t i = 0; i < writers.size(); ++i)
      d.add("writers:" + channels_[i].topic, static_cast<std::uint64_t>(writers[i]));
    if (server_ && server_->frames_dropped() > 0) d.raise(1, "frames dropped for slow clients");
    if (commands_ && commands_->failures() > 0) d.raise(2, "command writes failed");
  }

 private:
  double seconds_since_start(Clock::time_point now) const {
    return std::chrono::duration<double>(now - started_).count();
  }

  // ---- DDS side (listener threads): never blocks on a client ------------------------------------------
  void subscribe_rig_topics() {
    std::uint32_t next_id = 1;
    for (const RigTopic& t : rig_topics()) {
      const bag::CdrType* type = bag::find_cdr_type(t.ros_type);
      if (!type) throw std::runtime_error("no CDR type for " + t.ros_type);  // a unit test keeps them listed
      console::FoxgloveChannel c;
      c.id = next_id++;
      c.topic = bag::ros_topic_name(t.spec->name);
      c.schema_name = t.ros_type;
      c.schema = bag::message_definition(t.ros_type);
      channels_.push_back(c);
    }
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      const RigTopic& t = rig_topics()[i];
      const std::uint32_t channel = channels_[i].id;
      const TopicSpec* spec = t.spec;
      subscriptions_.push_back(
          bag::find_cdr_type(t.ros_type)
              ->subscribe(node_.participant(), *t.spec,
                          [this, channel, spec](std::vector<std::uint8_t>&& cdr, std::string&&) {
                            sample(channel, *spec, cdr);
                          }));
    }
  }

  void sample(std::uint32_t channel, const TopicSpec& spec, const std::vector<std::uint8_t>& cdr) {
    if (!active_) return;
    ++samples_;
    const std::uint64_t received_ns = now_wall_ns();
    {
      std::lock_guard<std::mutex> lock(fox_mutex_);
      std::lock_guard<std::mutex> server_lock(server_mutex_);
      if (!server_) return;
      for (const auto& [client, subs] : fox_subscriptions_)
        for (const auto& [sub, ch] : subs)
          if (ch == channel)
            server_->send_binary(client, console::foxglove_message_data(sub, received_ns, cdr));
    }
    for_page(spec, cdr);
  }

  void for_page(const TopicSpec& spec, const std::vector<std::uint8_t>& cdr) {
    using JS = sensor_msgs::msg::JointState;
    using JSP = sensor_msgs::msg::JointStatePubSubType;
    const auto joint_state = [&](console::Series& into) {
      const JS m = bag::from_cdr<JSP, JS>(cdr, spec.name);
      std::lock_guard<std::mutex> lock(page_mutex_);
      into.push(to_seconds(m.header().stamp()), deg_at(m.position(), 0), deg_at(m.position(), 1));
      if (into.size() > kMaxPendingSamples) {
        const auto half = static_cast<std::ptrdiff_t>(into.size() / 2);
        into.t.erase(into.t.begin(), into.t.begin() + half);
        into.a.erase(into.a.begin(), into.a.begin() + half);
        into.b.erase(into.b.begin(), into.b.begin() + half);
      }
    };
    if (spec.name == topics::kArmJointStates.name) return joint_state(arm_);
    if (spec.name == topics::kLegSetpoints.name) return joint_state(setpoint_);
    if (spec.name == topics::kActuatorJointStates.name) return joint_state(actuator_);
    if (spec.name == topics::kLegJointStates.name) return joint_state(leg_);
    if (spec.name == topics::kRestoredCycle.name) return reference(cdr);
    if (spec.name == topics::kActuatorSafety.name) return safety(cdr);
    if (spec.name == topics::kDiagnostics.name) return diagnostics(cdr);
    if (spec.name == topics::kCalibrationModel.name) return model(cdr);
  }

  void reference(const std::vector<std::uint8_t>& cdr) {
    const auto m =
        bag::from_cdr<trajectory_msgs::msg::JointTrajectoryPubSubType, trajectory_msgs::msg::JointTrajectory>(
            cdr, topics::kRestoredCycle.name);
    console::Reference r;
    const std::string& f = m.header().frame_id();
    if (f.rfind("cycle=", 0) == 0) r.cycle = std::strtoll(f.c_str() + 6, nullptr, 10);
    r.start_t = to_seconds(m.header().stamp());
    for (const auto& pt : m.points()) {
      builtin_interfaces::msg::Time tfs;
      tfs.sec(pt.time_from_start().sec());
      tfs.nanosec(pt.time_from_start().nanosec());
      r.t.push_back(to_seconds(tfs));
      r.hip.push_back(deg_at(pt.positions(), 0));
      r.knee.push_back(deg_at(pt.positions(), 1));
    }
    const std::string text = console::page_reference_json(r);
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      last_reference_ = text;
    }
    broadcast_page(text);
  }

  void safety(const std::vector<std::uint8_t>& cdr) {
    const auto m = bag::from_cdr<rehab_msgs::msg::ActuatorSafetyPubSubType, rehab_msgs::msg::ActuatorSafety>(
        cdr, topics::kActuatorSafety.name);
    console::ActuatorReport a;
    a.state = m.state_name();
    a.cause = m.cause_name();
    a.detail = m.detail();
    a.estop_latched = m.estop_latched();
    a.stops = m.stops();
    a.estop_commands = m.estop_commands();
    a.rearm_commands = m.rearm_commands();
    a.last_rearm_accepted = m.last_rearm_accepted();
    a.last_rearm_reason = m.last_rearm_reason();
    for (std::uint8_t l : m.limited()) a.limited.push_back(l);
    std::lock_guard<std::mutex> lock(status_mutex_);
    if (status_.take_actuator(a)) status_dirty_ = true;
  }

  void diagnostics(const std::vector<std::uint8_t>& cdr) {
    const auto m =
        bag::from_cdr<diagnostic_msgs::msg::DiagnosticArrayPubSubType, diagnostic_msgs::msg::DiagnosticArray>(
            cdr, topics::kDiagnostics.name);
    const double now = seconds_since_start(Clock::now());
    std::lock_guard<std::mutex> lock(status_mutex_);
    for (const auto& st : m.status()) {
      if (st.name().rfind("rehab/", 0) != 0) continue;  // not one of the rig's nodes
      console::NodeReport r{st.name(), st.level(), st.message(), st.hardware_id(), {}};
      for (const auto& kv : st.values()) r.values.emplace_back(kv.key(), kv.value());
      if (status_.take_diagnostics(r, now)) status_dirty_ = true;
    }
  }

  void model(const std::vector<std::uint8_t>& cdr) {
    const auto m =
        bag::from_cdr<rehab_msgs::msg::CalibrationModelPubSubType, rehab_msgs::msg::CalibrationModel>(
            cdr, topics::kCalibrationModel.name);
    console::ModelReport r;
    r.sha256 = m.sha256();
    r.created_utc = m.created_utc();
    try {
      const Model model = io::model_from_yaml(m.yaml(), topics::kCalibrationModel.name);
      static const char* kNames[4] = {"y1 hip trough", "y2 hip peak", "y3 knee peak", "y4 knee trough"};
      for (int j = 0; j < 4; ++j)
        r.table1.push_back({kNames[j], model.map.residual_mean[j], model.map.residual_std[j]});
    } catch (const std::exception& e) {
      // The mapper refuses such a model; the console shows its hash without a table, and says why.
      std::cerr << "rehab-console: the model on " << topics::kCalibrationModel.name
                << " does not read: " << e.what() << "\n";
    }
    std::lock_guard<std::mutex> lock(status_mutex_);
    if (status_.take_model(r)) status_dirty_ = true;
  }

  // ---- Page frames (node thread) ------------------------------------------------------------------------
  void send_frame(Clock::time_point now) {
    console::PageFrame f;
    f.t = seconds_since_start(now);
    {
      std::lock_guard<std::mutex> lock(page_mutex_);
      const auto take = [](console::Series& s) {
        std::optional<console::Series> out;
        if (!s.empty()) out = std::move(s);
        s = console::Series{};
        return out;
      };
      f.arm = take(arm_);
      f.setpoint = take(setpoint_);
      f.actuator = take(actuator_);
      f.leg = take(leg_);
    }
    for (auto* s : {&f.arm, &f.setpoint, &f.actuator, &f.leg})
      if (*s && console::thin(**s, kMaxSamplesPerFrame)) f.thinned = true;
    broadcast_page(console::page_frame_json(f));
  }

  std::string status_text() {
    const double now = seconds_since_start(Clock::now());
    std::size_t clients = 0;
    {
      std::lock_guard<std::mutex> lock(server_mutex_);
      clients = server_ ? server_->clients() : 0;
    }
    std::lock_guard<std::mutex> lock(status_mutex_);
    return console::status_json(status_, now, clients);
  }

  void broadcast_page(const std::string& text) {
    std::lock_guard<std::mutex> lock(server_mutex_);
    if (server_) server_->broadcast_text(Subprotocol::kPage, text);
  }

  // ---- Clients (server thread) -------------------------------------------------------------------------
  void opened(WebServer::ClientId id, Subprotocol p, const std::string& peer) {
    {
      std::lock_guard<std::mutex> lock(fox_mutex_);
      peers_[id] = peer;
      if (p == Subprotocol::kFoxglove) fox_clients_[id] = true;
    }
    std::lock_guard<std::mutex> lock(server_mutex_);
    if (!server_) return;
    if (p == Subprotocol::kFoxglove) {
      server_->send_text(
          id, console::foxglove_server_info("rehab-console " + std::string(kSoftwareVersion),
                                            "domain-" + std::to_string(node_.participant().domain_id())));
      server_->send_text(id, console::foxglove_advertise(channels_));
      return;
    }
    console::PageHello hello{kSoftwareVersion, node_.name(), node_.participant().domain_id(), page_rate_hz_,
                             true};
    server_->send_text(id, console::page_hello_json(hello));
    std::string reference;
    {
      std::lock_guard<std::mutex> status_lock(status_mutex_);
      reference = last_reference_;
      status_dirty_ = true;  // the new page gets the status with the next frame
    }
    if (!reference.empty()) server_->send_text(id, reference);
  }

  void closed(WebServer::ClientId id) {
    std::lock_guard<std::mutex> lock(fox_mutex_);
    fox_subscriptions_.erase(id);
    fox_clients_.erase(id);
    peers_.erase(id);
  }

  void text_from(WebServer::ClientId id, const std::string& text) {
    // A client speaks one of the two; its subprotocol decides which parser reads it.
    if (is_foxglove(id)) return foxglove_op(id, text);
    const console::PageCommandOrError c = console::parse_page_command(text);
    if (const auto* e = std::get_if<console::PageCommandError>(&c)) {
      ++refused_;
      std::cerr << "rehab-console: bad command from " << peer_of(id) << ": " << e->message << "\n";
      send_to(id, console::page_result_json(e->id, false, e->message));
      return;
    }
    const console::PageCommand cmd = std::get<console::PageCommand>(c);
    // Commands are written from the node's thread, as every DDS write of a component.
    node_.post([this, id, cmd] { command(id, cmd); });
  }

  bool is_foxglove(WebServer::ClientId id) {
    std::lock_guard<std::mutex> lock(fox_mutex_);
    return fox_clients_.count(id) > 0;
  }

  void foxglove_op(WebServer::ClientId id, const std::string& text) {
    const console::FoxgloveClientOp op = console::parse_foxglove_client_op(text);
    if (const auto* e = std::get_if<console::ProtocolError>(&op)) {
      send_to(id, console::foxglove_status(2, e->message));
      return;
    }
    std::lock_guard<std::mutex> lock(fox_mutex_);
    auto& subs = fox_subscriptions_[id];
    if (const auto* s = std::get_if<console::FoxgloveSubscribe>(&op)) {
      for (const auto& [sub, channel] : s->subscriptions) {
        if (channel == 0 || channel > channels_.size()) {
          send_to(id, console::foxglove_status(2, "subscribe: no channel " + std::to_string(channel)));
          continue;
        }
        subs[sub] = channel;
      }
    } else {
      for (std::uint32_t sub : std::get<console::FoxgloveUnsubscribe>(op).subscription_ids) subs.erase(sub);
    }
  }

  void command(WebServer::ClientId id, const console::PageCommand& c) {
    std::string why = console::refusal_of(c, token_);
    if (why.empty() && c.action != console::Action::kEstop && !node_.active())
      why = "the console is " + std::string(to_string(node_.state())) + ": only the E-stop is taken";
    if (why.empty() && !commands_) why = "the console is not configured";
    // The log names the client and the action, never the token.
    if (!why.empty()) {
      ++refused_;
      std::cerr << "rehab-console: refused " << describe(c) << " from " << peer_of(id) << ": " << why << "\n";
      send_to(id, console::page_result_json(c.id, false, why));
      return;
    }
    const console::LifecycleCommandFields f = console::lifecycle_command_of(c);
    rehab_msgs::msg::LifecycleCommand msg;
    msg.node(f.node);
    msg.transition(f.transition);
    const bool ok = commands_->write(msg);
    if (ok)
      ++accepted_;
    else
      ++refused_;
    std::cerr << "rehab-console: " << (ok ? "sent " : "could not write ") << describe(c) << " from "
              << peer_of(id) << " (to " << (f.node.empty() ? std::string("every node") : f.node) << ")\n";
    send_to(id, console::page_result_json(c.id, ok, ok ? "" : "the command could not be written"));
  }

  static std::string describe(const console::PageCommand& c) {
    return c.action == console::Action::kLifecycle ? "lifecycle " + c.node + " " + c.transition
                                                   : c.action_name;
  }

  std::string peer_of(WebServer::ClientId id) {
    std::lock_guard<std::mutex> lock(fox_mutex_);
    const auto it = peers_.find(id);
    return "client " + std::to_string(id) + " (" + (it == peers_.end() ? std::string("gone") : it->second) +
           ")";
  }

  void send_to(WebServer::ClientId id, std::string text) {
    std::lock_guard<std::mutex> lock(server_mutex_);
    if (server_) server_->send_text(id, std::move(text));
  }

  WebServer::Http http(const std::string& target) {
    const std::string path = target.substr(0, target.find_first_of("?#"));
    if (path == "/status.json") return {200, "application/json", status_text()};
    const auto file = console::web_file_of(target);
    if (!file) return {404, "text/plain; charset=utf-8", "not found: " + path + "\n"};
    const fs::path p = fs::path(web_root_) / *file;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) return {404, "text/plain; charset=utf-8", "not found: " + path + "\n"};
    return {200, console::content_type_of(*file), read_file(p)};
  }

  Node& node_;
  const Clock::time_point started_;
  Clock::time_point next_tick_ = Clock::now();
  std::string address_, token_, web_root_;
  std::uint16_t port_ = 8765;
  double page_rate_hz_ = 30.0;
  std::size_t queue_frames_ = 64;
  std::size_t buffer_bytes_ = 262144;
  std::atomic<bool> active_{false};

  std::unique_ptr<CommandWriter> commands_;
  std::vector<console::FoxgloveChannel> channels_;
  std::vector<std::unique_ptr<bag::Endpoint>> subscriptions_;

  // Lock order: fox_mutex_, then server_mutex_, then status_mutex_ / page_mutex_; no DDS call while one is
  // held (a DDS listener holds its reader's mutex while it takes ours).
  std::mutex server_mutex_;
  std::unique_ptr<WebServer> server_;

  std::mutex fox_mutex_;
  std::map<WebServer::ClientId, std::string> peers_;
  std::map<WebServer::ClientId, bool> fox_clients_;
  std::map<WebServer::ClientId, std::map<std::uint32_t, std::uint32_t>> fox_subscriptions_;  // sub -> channel

  std::mutex page_mutex_;
  console::Series arm_, setpoint_, actuator_, leg_;

  std::mutex status_mutex_;
  console::RigStatus status_;
  bool status_dirty_ = true;
  std::string last_reference_;
  double last_status_s_ = -1.0;

  std::atomic<std::uint64_t> samples_{0}, accepted_{0}, refused_{0};
};

}  // namespace
}  // namespace rehab::components

namespace rehab::components {

ComponentEntry console_component() {
  NodeSpec spec{"console",
                "rehab-console: the operator's console (web page, Foxglove WebSocket) on one port",
                {{"--port", "listen.port", "TCP port (0: any free one, printed)", false},
                 {"--address", "listen.address", "IP address to listen on (default 127.0.0.1)", false},
                 {"--token", "operator_token", "the operator token control actions need", false},
                 {"--web-root", "web_root", "directory of the page's files", false}}};
  return {std::move(spec), [](Node& node, Params& params) -> std::unique_ptr<Component> {
            return std::make_unique<Console>(node, params);
          }};
}

}  // namespace rehab::components
