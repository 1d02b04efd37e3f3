// The operator page in a real browser during a live loopback session (label integration, DDS domain 77,
// harness.hpp): rehab-sensor-bridge replays a walk in a loop, rehab-mapper maps it with a fresh model,
// rehab-actuator-bridge tracks it, rehab-console serves the page on a free port with an operator token.
// Headless Chromium is driven over the Chrome DevTools Protocol (a websocketpp client, one flattened
// session): the page connects, its charts draw (coloured pixels on every strip chart, different a second
// later), a calibration session started and stopped from the page shows its fitted model's Table I, a real
// mouse click on the E-stop button latches the stop with cause estop on
// rt/rehab/actuator/safety (read here by a DDS reader) and the page shows it in red, nothing moves while it
// is latched, a wrong token is refused and shown, the right token typed into the field re-arms and the
// actuator tracks again with the charts moving, and the Space key with Re-arm focused E-stops (never
// re-arms). Every wait is bounded; the watchdog kills every child (Chromium's helpers end with its main
// process), and the fixture kills Chromium's whole process group (every Child has its own) when it ends.
//
//   ctest --test-dir build -R ConsoleBrowser
//   REHAB_KEEP_SCREENSHOT=docs/img/console.png build/tests/rehab_console_browser_tests   # keep the shot
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include "harness.hpp"
#include "model_fixture.hpp"
#include "rehab/components/dds.hpp"
#include "safety_watch.hpp"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using namespace dds_test;
using json = nlohmann::json;
namespace SC = rehab_msgs::msg::ActuatorSafety_Constants;

constexpr int kDomain = 77;  // harness.hpp: 77 the console's browser test
const std::string kBin = REHAB_BIN_DIR;
const std::string kToken = "browser-test-operator-token";
const char* kChromium = "/usr/lib/chromium/chromium";  // the binary itself: /usr/bin/chromium is a wrapper
                                                       // script that would stand between us and its pid

// One Chrome DevTools Protocol connection (the browser endpoint) with synchronous calls: `call` sends a
// method and waits for its answer (a DevTools error or no answer in time is a test failure and an empty
// result). Events are not needed by this test and are dropped.
class DevTools final {
 public:
  explicit DevTools(const std::string& url) {
    client_.clear_access_channels(websocketpp::log::alevel::all);
    client_.clear_error_channels(websocketpp::log::elevel::all);
    client_.init_asio();
    client_.set_open_handler([this](Hdl) { set_state(State::kOpen); });
    client_.set_fail_handler([this](Hdl) { set_state(State::kFailed); });
    client_.set_close_handler([this](Hdl) { set_state(State::kClosed); });
    client_.set_message_handler([this](Hdl, Client::message_ptr msg) { take(msg->get_payload()); });
    websocketpp::lib::error_code ec;
    Client::connection_ptr con = client_.get_connection(url, ec);
    if (ec) throw std::runtime_error("DevTools URL " + url + ": " + ec.message());
    hdl_ = con->get_handle();
    client_.connect(con);
    thread_ = std::thread([this] { client_.run(); });
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, 10s, [this] { return state_ != State::kConnecting; }) || state_ != State::kOpen)
      throw std::runtime_error("cannot open the DevTools socket " + url);
  }
  ~DevTools() {
    websocketpp::lib::error_code ec;
    if (is_open()) client_.close(hdl_, websocketpp::close::status::normal, "done", ec);
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, 3s, [this] { return state_ != State::kOpen; });
    }
    client_.stop();
    thread_.join();
  }
  DevTools(const DevTools&) = delete;
  DevTools& operator=(const DevTools&) = delete;

  json call(const std::string& method, json params = json::object(), const std::string& session = "") {
    json msg = {{"method", method}, {"params", std::move(params)}};
    if (!session.empty()) msg["sessionId"] = session;
    int id = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      id = ++last_id_;
    }
    msg["id"] = id;
    websocketpp::lib::error_code ec;
    client_.send(hdl_, msg.dump(), websocketpp::frame::opcode::text, ec);
    if (ec) {
      ADD_FAILURE() << method << ": cannot send: " << ec.message();
      return json();
    }
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, 20s, [&] { return answers_.count(id) > 0 || state_ != State::kOpen; })) {
      ADD_FAILURE() << method << ": no answer from Chromium within 20 s";
      return json();
    }
    if (!answers_.count(id)) {
      ADD_FAILURE() << method << ": the DevTools socket closed";
      return json();
    }
    json answer = std::move(answers_[id]);
    answers_.erase(id);
    if (answer.contains("error")) {
      ADD_FAILURE() << method << ": " << answer["error"].dump();
      return json();
    }
    return answer.value("result", json::object());
  }
  // Sends without waiting for the answer: for Browser.close, whose answer may never come.
  void send(const std::string& method) {
    websocketpp::lib::error_code ec;
    client_.send(hdl_, json{{"id", 1000000}, {"method", method}}.dump(), websocketpp::frame::opcode::text,
                 ec);
    if (ec) ADD_FAILURE() << method << ": cannot send: " << ec.message();
  }
  bool is_open() {
    std::lock_guard<std::mutex> lock(mutex_);
    return state_ == State::kOpen;
  }

 private:
  using Client = websocketpp::client<websocketpp::config::asio_client>;
  using Hdl = websocketpp::connection_hdl;
  enum class State { kConnecting, kOpen, kFailed, kClosed };

  void set_state(State s) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      state_ = s;
    }
    cv_.notify_all();
  }
  void take(const std::string& payload) {
    json m = json::parse(payload, nullptr, false);
    if (m.is_discarded() || !m.contains("id") || !m["id"].is_number_integer()) return;  // an event
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const int id = m["id"].get<int>();
      answers_[id] = std::move(m);
    }
    cv_.notify_all();
  }

  Client client_;
  Hdl hdl_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
  State state_ = State::kConnecting;
  int last_id_ = 0;
  std::map<int, json> answers_;
};

// The page in one tab: JavaScript evaluated for reading the page's state, and real input events.
class Tab final {
 public:
  Tab(DevTools& devtools, const std::string& session) : dt_(devtools), session_(session) {}

  // The value of `expression` in the page; a script error is a failure, or with `quiet` (polling a page
  // that may still be loading) a null value.
  json eval(const std::string& expression, bool quiet = false) {
    const json r =
        dt_.call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}}, session_);
    if (r.contains("exceptionDetails")) {
      if (!quiet)
        ADD_FAILURE() << "page script failed: " << r["exceptionDetails"].dump() << "\n" << expression;
      return json();
    }
    return r.contains("result") ? r["result"].value("value", json()) : json();
  }
  std::string text(const std::string& id) {
    const json v = eval("document.getElementById('" + id + "').textContent");
    return v.is_string() ? v.get<std::string>() : "";
  }
  // A left click at the centre of the element's box, as a mouse gives it: moved, pressed, released.
  void click(const std::string& id) {
    const json box =
        eval("(() => { const e = document.getElementById('" + id +
             "'); e.scrollIntoView({block: 'center'}); const r = e.getBoundingClientRect();"
             " return {x: r.x + r.width / 2, y: r.y + r.height / 2, w: r.width, h: r.height}; })()");
    ASSERT_TRUE(box.is_object()) << id;
    ASSERT_GT(box["w"].get<double>(), 0) << id << " is not displayed";
    const double x = box["x"], y = box["y"];
    dt_.call("Input.dispatchMouseEvent", {{"type", "mouseMoved"}, {"x", x}, {"y", y}}, session_);
    for (const char* type : {"mousePressed", "mouseReleased"})
      dt_.call("Input.dispatchMouseEvent",
               {{"type", type}, {"x", x}, {"y", y}, {"button", "left"}, {"buttons", 1}, {"clickCount", 1}},
               session_);
  }
  void type(const std::string& text) { dt_.call("Input.insertText", {{"text", text}}, session_); }
  void press_space() {
    for (const char* type : {"keyDown", "keyUp"})
      dt_.call("Input.dispatchKeyEvent",
               {{"type", type},
                {"key", " "},
                {"code", "Space"},
                {"windowsVirtualKeyCode", 32},
                {"nativeVirtualKeyCode", 32},
                {"text", std::string(type) == "keyDown" ? " " : ""}},
               session_);
  }
  // The whole page, beyond the viewport, at `scale`.
  std::string screenshot_png(double scale = 1.0) {
    const json size = eval("[document.documentElement.scrollWidth, document.documentElement.scrollHeight]");
    if (!size.is_array() || size.size() != 2) return "";
    const json clip = {{"x", 0}, {"y", 0}, {"width", size[0]}, {"height", size[1]}, {"scale", scale}};
    const json r = dt_.call("Page.captureScreenshot",
                            {{"format", "png"}, {"captureBeyondViewport", true}, {"clip", clip}}, session_);
    return r.is_object() ? r.value("data", "") : "";
  }

 private:
  DevTools& dt_;
  std::string session_;
};

// For every strip chart: how many pixels carry a series' colour (saturated, unlike the grid, axes and
// labels, which are grey) and a checksum of all its pixels.
const char* kChartPixels = R"js((() => {
  const out = {};
  for (const c of document.querySelectorAll('canvas.chart')) {
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let coloured = 0, sum = 0;
    for (let i = 0; i < d.length; i += 4) {
      const r = d[i], g = d[i + 1], b = d[i + 2];
      if (Math.max(r, g, b) - Math.min(r, g, b) > 80) ++coloured;
      sum = (sum * 31 + r * 7 + g * 13 + b) % 1000000007;
    }
    out[c.id] = {coloured, sum, width: c.width, height: c.height};
  }
  return out;
})())js";

std::string base64_decode(const std::string& in) {
  static const std::string chars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  // Unsigned: the accumulator keeps shifting left past 32 bits on a long input; only its low bits are read.
  std::uint32_t value = 0;
  int bits = -8;
  for (char c : in) {
    const std::size_t k = chars.find(c);
    if (k == std::string::npos) break;  // '=' padding
    value = (value << 6) | static_cast<std::uint32_t>(k);
    bits += 6;
    if (bits >= 0) {
      out.push_back(static_cast<char>((value >> bits) & 0xFF));
      bits -= 8;
    }
  }
  return out;
}

// The console's one start-up line: "rehab-console: listening on http://127.0.0.1:PORT/".
std::optional<int> console_port(const std::string& log) {
  static const std::regex line(R"(rehab-console: listening on http://127\.0\.0\.1:(\d+)/)");
  std::smatch m;
  if (!std::regex_search(log, m, line)) return std::nullopt;
  return std::stoi(m[1]);
}

// The DevTools port and browser path Chromium writes into its profile once it listens.
std::optional<std::string> devtools_url(const fs::path& profile) {
  std::ifstream in(profile / "DevToolsActivePort");
  std::string port, path;
  if (!std::getline(in, port) || !std::getline(in, path) || port.empty() || path.empty()) return std::nullopt;
  return "ws://127.0.0.1:" + port + path;
}

class ConsoleBrowser : public ::testing::Test {
 protected:
  ConsoleBrowser()
      : dir_(fs::temp_directory_path() / ("rehab_console_browser_" + std::to_string(getpid()))),
        children_((fs::remove_all(dir_), fs::create_directories(dir_), dir_), 170s) {
    load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
    participant_ = std::make_unique<Participant>(kDomain, "rehab_loopback", ParticipantSettings{},
                                                 "rehab/console_browser_test");
    safety_ = std::make_unique<SafetyWatch>(*participant_);
  }
  ~ConsoleBrowser() override {
    // Chromium runs in a process group of its own (every Child does, harness.hpp): its renderer and helpers
    // go with it.
    if (chromium_pid_ > 0) kill(-chromium_pid_, SIGKILL);
    std::error_code ec;
    if (!::testing::Test::HasFailure()) fs::remove_all(dir_, ec);
  }

  std::string dom() const { return std::to_string(kDomain); }
  std::optional<Safety> latest() { return safety_->latest(); }
  // The latest safety message satisfies `pred`, within `timeout`.
  bool wait_safety(const std::function<bool(const Safety&)>& pred, std::chrono::milliseconds timeout,
                   const std::string& what) {
    return children_.wait_until(
        [&] {
          const auto l = latest();
          return l && pred(*l);
        },
        timeout, what);
  }
  // The page's state as read by `read`, within `timeout` (the page is polled every 100 ms).
  bool wait_page(Tab& tab, const std::string& expression, std::chrono::milliseconds timeout,
                 const std::string& what) {
    const auto end = SteadyClock::now() + timeout;
    json last;
    while (SteadyClock::now() < end) {
      last = tab.eval(expression, true);
      if (last.is_boolean() && last.get<bool>()) return true;
      if (::testing::Test::HasFatalFailure()) return false;
      std::this_thread::sleep_for(100ms);
    }
    ADD_FAILURE() << "the page did not show " << what << " within " << timeout.count() << " ms ("
                  << expression << " gave " << last.dump() << ")\nactuator panel: "
                  << tab.eval("document.getElementById('actuator-panel').innerText").dump()
                  << "\ncommand log: " << tab.eval("document.getElementById('command-log').innerText").dump();
    return false;
  }

  // The walk tracked for 1.5 s. A stream stop meanwhile (a stream late on a machine loaded by Chromium) is
  // not this test's subject: it is re-armed with the CLI (counted, printed), at most twice.
  bool walk_tracked(const std::string& when) {
    for (int attempt = 0;; ++attempt) {
      if (!wait_safety(
              [&](const Safety& s) {
                return safety_->tracked_for(150) ||
                       (s.state() == SC::STOPPED && is_stream_cause(s.cause()) && attempt < 2);
              },
              60s, "the actuator tracking the walk " + when))
        return false;
      if (safety_->tracked_for(150)) return true;
      std::printf("[ figures  ] a stream stop %s (%s), re-armed\n", when.c_str(),
                  latest()->cause_name().c_str());
      Child rearm("rearm", {kBin + "/rehab", "rearm", "--domain", dom()}, dir_ / "rearm.log");
      (void)rearm.wait_for_exit(30s);
    }
  }

  fs::path dir_;
  ChildSet children_;
  std::unique_ptr<Participant> participant_;
  std::unique_ptr<SafetyWatch> safety_;
  pid_t chromium_pid_ = -1;
};

TEST_F(ConsoleBrowser, PageDrawsTheSessionEStopsOnAClickAndReArmsWithTheToken) {
  ASSERT_TRUE(fs::exists(kChromium)) << kChromium
                                     << " is missing: `tools/rig test` installs it (Debian package chromium)";
  // The live session: the loopback rig of the fault tests (a short soft start, real-time priority where
  // granted). The setpoint deadline is 0.1 s (the DDS deadline's backstop) instead of the rig's 30 ms: this
  // test is about the page, and a machine loaded by Chromium must not stop the walk by a late stream (the
  // fault tests own the deadline).
  const fs::path model = seven_walk_model(dir_ / "model.yaml");
  children_.start(
      "actuator_bridge",
      realtime({kBin + "/rehab-actuator-bridge", "--domain", dom(), "--param", "soft_start.ramp_in_s=0.5",
                "--param", "sim.initial.knee_deg=5", "--param", "protective_stop.setpoint_deadline_s=0.1"}));
  children_.start("mapper", realtime({kBin + "/rehab-mapper", "--domain", dom(), "--model", model.string()}));
  children_.start("sensor_bridge", realtime({kBin + "/rehab-sensor-bridge", "--domain", dom(), "--file",
                                             bandai(8), "--loop", "--param", "replay.publish_leg=true"}));
  children_.start("calibration", {kBin + "/rehab-calibration", "--domain", dom(), "--model",
                                  (dir_ / "fitted.yaml").string()});
  Child& console = children_.start(
      "console", {kBin + "/rehab-console", "--domain", dom(), "--param", "listen.port=0", "--param",
                  "operator_token=" + kToken, "--param", std::string("web_root=") + REHAB_CONSOLE_WEB_DIR});
  std::optional<int> port;
  ASSERT_TRUE(children_.wait_until([&] { return (port = console_port(console.log())).has_value(); }, 30s,
                                   "the console's listening line"));
  ASSERT_TRUE(walk_tracked("before the page is opened"));

  // Headless Chromium with a DevTools port of its choosing, in a session (process group) of its own.
  const fs::path profile = dir_ / "chromium-profile";
  Child& chromium = children_.start(
      "chromium", {kChromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                   "--disable-background-networking", "--disable-component-update", "--disable-sync",
                   "--no-first-run", "--log-level=3", "--remote-debugging-port=0",
                   "--user-data-dir=" + profile.string(), "--window-size=1400,1000", "about:blank"});
  chromium_pid_ = chromium.pid();
  std::optional<std::string> url;
  ASSERT_TRUE(children_.wait_until([&] { return (url = devtools_url(profile)).has_value(); }, 60s,
                                   "Chromium's DevToolsActivePort"));
  DevTools devtools(*url);
  const json target = devtools.call("Target.createTarget", {{"url", "about:blank"}});
  ASSERT_TRUE(target.contains("targetId"));
  const json attached =
      devtools.call("Target.attachToTarget", {{"targetId", target["targetId"]}, {"flatten", true}});
  ASSERT_TRUE(attached.contains("sessionId"));
  const std::string session = attached["sessionId"];
  Tab tab(devtools, session);
  // Keyboard input goes to the focused element of a focused page: a headless tab is focused only so.
  devtools.call("Page.bringToFront", json::object(), session);
  devtools.call("Emulation.setFocusEmulationEnabled", {{"enabled", true}}, session);
  devtools.call("Emulation.setDeviceMetricsOverride",
                {{"width", 1400}, {"height", 1150}, {"deviceScaleFactor", 1}, {"mobile", false}}, session);
  const std::string page = "http://127.0.0.1:" + std::to_string(*port) + "/";
  devtools.call("Page.navigate", {{"url", page}}, session);

  // Connected, and every chart draws its series: coloured pixels now, and other ones a second later.
  ASSERT_TRUE(
      wait_page(tab, "document.getElementById('connection').textContent === 'connected'", 15s, "connected"));
  ASSERT_TRUE(walk_tracked("while Chromium starts"));
  ASSERT_TRUE(wait_page(tab, "document.getElementById('actuator-state').textContent === 'tracking'", 10s,
                        "the actuator tracking"));
  ASSERT_TRUE(wait_page(tab, "document.getElementById('training-cycle').textContent !== ''", 20s,
                        "a restored cycle on the training view"));
  std::this_thread::sleep_for(1s);  // the strip charts fill a second of the window
  const json before = tab.eval(kChartPixels);
  std::this_thread::sleep_for(1s);
  const json after = tab.eval(kChartPixels);
  ASSERT_TRUE(before.is_object() && after.is_object());
  for (const char* chart : {"chart-arm", "chart-hip", "chart-knee", "chart-train-hip", "chart-train-knee"}) {
    ASSERT_TRUE(before.contains(chart) && after.contains(chart)) << chart;
    const int area = before[chart]["width"].get<int>() * before[chart]["height"].get<int>();
    const int a = before[chart]["coloured"].get<int>(), b = after[chart]["coloured"].get<int>();
    std::printf("[ figures  ] %s: %d and %d coloured pixels of %d\n", chart, a, b, area);
    EXPECT_NE(before[chart]["sum"], after[chart]["sum"]) << chart << " did not change in a second";
    // A strip chart always holds seconds of trace; the training view restarts with each cycle (about a
    // second; its reference is drawn dark), so it is looked at until the cycle's trace has grown.
    if (std::string(chart).find("train") == std::string::npos) {
      EXPECT_GT(a, area / 400) << chart << " draws no series";
      EXPECT_GT(b, area / 400) << chart << " draws no series";
    } else {
      EXPECT_TRUE(wait_page(
          tab,
          std::string("(") + kChartPixels + ")['" + chart + "'].coloured > " + std::to_string(area / 200), 3s,
          std::string(chart) + " drawing the cycle's series"));
    }
  }

  // A calibration session from the page, with the token typed in: running, 15 s of the looped walk
  // (arm and leg), stopped and fitted; the page shows the fitted model's Table I. The mapper takes the new
  // model at a cycle boundary and warms up on it: the walk is tracked again before the E-stop.
  tab.click("token");
  tab.type(kToken);
  ASSERT_EQ(tab.eval("document.getElementById('token').value"), kToken);
  tab.click("session-start");
  ASSERT_TRUE(wait_page(tab,
                        "document.getElementById('session-result').classList.contains('ok') && "
                        "document.getElementById('calibration-session').textContent === 'running'",
                        10s, "the calibration session running"));
  // While it collects, the page counts the walk's samples and its one source trial (the looped replay).
  ASSERT_TRUE(wait_page(tab,
                        "document.getElementById('calibration-trials').textContent === '1' && "
                        "Number(document.getElementById('calibration-samples').textContent) > 100",
                        10s, "the session's trials and samples counted while collecting"));
  std::this_thread::sleep_for(15s);  // the fit needs 10 usable cycles (about a second each)
  tab.click("session-stop");
  ASSERT_TRUE(wait_page(tab, "document.querySelectorAll('#table1 tbody tr').length >= 4", 60s,
                        "the fitted model's Table I"))
      << children_.logs();
  std::printf("[ figures  ] calibration from the page: %s trials, %s cycles\n",
              tab.text("calibration-trials").c_str(), tab.text("calibration-cycles").c_str());
  // The swap: the actuator holds while the new mapper warms up (within a few cycles; none if the mapper
  // refused the model), then ramps in again.
  for (const auto end = SteadyClock::now() + 5s; SteadyClock::now() < end;) {
    const auto l = latest();
    if (l && l->state() != SC::TRACKING) break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(walk_tracked("with the fitted model"));

  // The screenshot of a tracking session, for people (docs/img/console.png).
  const std::string png = base64_decode(tab.screenshot_png());
  ASSERT_GT(png.size(), 10000u) << "no screenshot";
  EXPECT_EQ(png.substr(1, 3), "PNG");
  // Kept for the docs at three quarters of the size (the PNG then stays under 300 KB).
  if (const char* keep = std::getenv("REHAB_KEEP_SCREENSHOT"))
    std::ofstream(keep, std::ios::binary) << base64_decode(tab.screenshot_png(0.75));

  // E-stop by a real mouse click: latched with cause estop on the actuator's own topic, shown in red.
  const std::uint64_t estops_before = latest()->estop_commands();
  tab.click("estop");
  ASSERT_TRUE(wait_safety(
      [&](const Safety& s) {
        return s.state() == SC::STOPPED && s.cause() == SC::CAUSE_ESTOP && s.estop_latched() &&
               s.estop_commands() > estops_before;
      },
      5s, "the E-stop latched after the click"));
  ASSERT_TRUE(wait_page(tab,
                        "document.getElementById('actuator-state').textContent === 'stopped' && "
                        "document.getElementById('actuator-panel').classList.contains('state-stopped') && "
                        "document.getElementById('actuator-cause').textContent.includes('estop')",
                        5s, "the latched E-stop"));
  EXPECT_TRUE(tab.eval("document.getElementById('estop-result').classList.contains('ok')").get<bool>())
      << tab.text("estop-result");

  // Latched: a second later nothing has moved.
  const Safety stopped = *latest();
  std::this_thread::sleep_for(1s);
  const Safety still = *latest();
  EXPECT_EQ(still.state(), SC::STOPPED);
  ASSERT_EQ(still.command_position().size(), 2u);
  for (std::size_t j = 0; j < 2; ++j)
    EXPECT_EQ(still.command_position()[j], stopped.command_position()[j]) << "joint " << j << " moved";

  // Re-arm: with no token it is not sent, with a wrong one the console refuses it (and the bridge never
  // hears of it), with the right one typed in the actuator ramps in and tracks again.
  const std::uint64_t rearms_before = latest()->rearm_commands();
  tab.eval("document.getElementById('token').value = ''; sessionStorage.clear(); true");
  tab.click("rearm");
  ASSERT_TRUE(wait_page(tab, "document.getElementById('rearm-result').textContent.includes('token')", 3s,
                        "re-arm not sent without a token"));
  tab.click("token");
  tab.type("wrong-token");
  tab.click("rearm");
  ASSERT_TRUE(wait_page(tab,
                        "document.getElementById('rearm-result').textContent.includes('operator token "
                        "refused')",
                        5s, "the wrong token refused"));
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(latest()->rearm_commands(), rearms_before) << "a re-arm with a wrong token reached the bridge";
  EXPECT_EQ(latest()->state(), SC::STOPPED);

  tab.click("token");
  tab.eval("document.getElementById('token').select(); true");
  tab.type(kToken);
  EXPECT_EQ(tab.eval("sessionStorage.getItem('rehab.console.token')"), kToken);
  const auto rearm_clicked = SteadyClock::now();
  tab.click("rearm");
  ASSERT_TRUE(wait_safety(
      [&](const Safety& s) { return s.rearm_commands() > rearms_before && s.last_rearm_accepted(); }, 5s,
      "the re-arm accepted by the bridge"));
  ASSERT_TRUE(
      wait_safety([&](const Safety& s) { return s.state() == SC::RAMPING_IN || s.state() == SC::TRACKING; },
                  5s, "the actuator ramping in after the re-arm"));
  ASSERT_TRUE(wait_page(tab, "document.getElementById('rearm-result').classList.contains('ok')", 5s,
                        "the re-arm's result"));
  ASSERT_TRUE(wait_safety([&](const Safety&) { return safety_->tracked_for(100); }, 15s,
                          "a second of tracking after the re-arm"));
  ASSERT_TRUE(wait_page(tab, "document.getElementById('actuator-state').textContent === 'tracking'", 5s,
                        "tracking again"));
  std::printf("[ figures  ] re-arm click to a second of tracking: %.2f s\n",
              std::chrono::duration<double>(SteadyClock::now() - rearm_clicked).count());
  // Motion resumed: the commanded knee over the last second spans degrees, and the charts move again.
  {
    const auto periods = per_period(safety_->all());
    ASSERT_GE(periods.size(), 100u);
    double lo = 1e9, hi = -1e9;
    for (std::size_t k = periods.size() - 100; k < periods.size(); ++k) {
      lo = std::min(lo, periods[k].command_position()[1]);
      hi = std::max(hi, periods[k].command_position()[1]);
    }
    std::printf("[ figures  ] commanded knee over the last second after the re-arm: %.1f deg\n", hi - lo);
    EXPECT_GT(hi - lo, 2.0) << "the knee does not move after the re-arm";
    const json a = tab.eval(kChartPixels);
    std::this_thread::sleep_for(1s);
    const json b = tab.eval(kChartPixels);
    for (const char* chart : {"chart-hip", "chart-knee"})
      EXPECT_NE(a[chart]["sum"], b[chart]["sum"]) << chart << " did not change after the re-arm";
  }

  // The Space key is the E-stop, even with Re-arm focused (whose own Space activation it takes away).
  const Safety armed = *latest();
  tab.eval("document.getElementById('rearm').focus(); true");
  tab.press_space();
  ASSERT_TRUE(wait_safety(
      [&](const Safety& s) {
        return s.state() == SC::STOPPED && s.cause() == SC::CAUSE_ESTOP &&
               s.estop_commands() > armed.estop_commands();
      },
      5s, "the E-stop latched by the Space key"));
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(latest()->rearm_commands(), armed.rearm_commands()) << "Space on the focused Re-arm re-armed";
  EXPECT_TRUE(latest()->estop_latched());

  // The token from the URL fragment fills the field and leaves the address bar; this tab only. The same page
  // with a new fragment is not reloaded: the page takes it on hashchange.
  devtools.call("Page.navigate", {{"url", page + "#token=from-the-link"}}, session);
  ASSERT_TRUE(
      wait_page(tab,
                "document.getElementById('token').value === 'from-the-link' && location.hash === '' && "
                "sessionStorage.getItem('rehab.console.token') === 'from-the-link'",
                10s, "the token from the link"));
  // A reload keeps the token (this tab's sessionStorage), reconnects, and sends nothing: still latched, no
  // re-arm, no further E-stop.
  const Safety latched = *latest();
  devtools.call("Page.reload", json::object(), session);
  ASSERT_TRUE(wait_page(tab,
                        "document.getElementById('token').value === 'from-the-link' && "
                        "document.getElementById('actuator-state').textContent === 'stopped'",
                        10s, "the reloaded page with its token, connected"));
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(latest()->rearm_commands(), latched.rearm_commands());
  EXPECT_EQ(latest()->estop_commands(), latched.estop_commands());
  EXPECT_EQ(latest()->state(), SC::STOPPED);

  devtools.send("Browser.close");
  EXPECT_TRUE(chromium.wait_for_exit(20s).has_value()) << "Chromium did not close";
  EXPECT_FALSE(console.poll().has_value()) << "the console exited\n" << children_.logs();
}

}  // namespace
}  // namespace rehab::components
