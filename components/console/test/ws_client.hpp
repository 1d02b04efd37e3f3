// WebSocket clients of the console's tests, on 127.0.0.1 only:
//   - TestWsClient: a websocketpp client on a thread of its own that keeps every frame it receives;
//   - StalledClient: a raw TCP socket that does the WebSocket handshake, sends text frames, then never reads
//     (a stalled browser), with a small receive buffer so that the console's side fills quickly.
//
//   TestWsClient fox(port, "foxglove.websocket.v1");
//   ASSERT_TRUE(fox.wait_open(5s));
//   fox.send(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})");
//   for (const WsFrame& f : fox.frames()) if (f.binary) ...;
//   fox.close();  ASSERT_TRUE(fox.wait_closed(5s));  EXPECT_EQ(fox.close_code(), 1000);
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

namespace rehab::console::test {

struct WsFrame {
  bool binary = false;
  std::string payload;
  std::chrono::steady_clock::time_point at;
};

class TestWsClient final {
 public:
  using Client = websocketpp::client<websocketpp::config::asio_client>;

  TestWsClient(int port, const std::string& subprotocol) {
    client_.clear_access_channels(websocketpp::log::alevel::all);
    client_.clear_error_channels(websocketpp::log::elevel::all);
    client_.init_asio();
    client_.set_open_handler([this](websocketpp::connection_hdl) { set_state(1); });
    client_.set_fail_handler([this](websocketpp::connection_hdl) { set_state(3); });
    client_.set_close_handler([this](websocketpp::connection_hdl h) {
      const auto con = client_.get_con_from_hdl(h);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        close_code_ = con->get_remote_close_code();
      }
      set_state(2);
    });
    client_.set_message_handler([this](websocketpp::connection_hdl, Client::message_ptr m) {
      std::lock_guard<std::mutex> lock(mutex_);
      frames_.push_back({m->get_opcode() == websocketpp::frame::opcode::binary, m->get_payload(),
                         std::chrono::steady_clock::now()});
    });
    websocketpp::lib::error_code ec;
    const auto con = client_.get_connection("ws://127.0.0.1:" + std::to_string(port) + "/", ec);
    if (ec) throw std::runtime_error("websocket client: " + ec.message());
    con->add_subprotocol(subprotocol, ec);
    if (ec) throw std::runtime_error("websocket client: " + ec.message());
    hdl_ = con->get_handle();
    client_.connect(con);
    thread_ = std::thread([this] { client_.run(); });
  }
  ~TestWsClient() {
    client_.stop();
    thread_.join();
  }
  TestWsClient(const TestWsClient&) = delete;
  TestWsClient& operator=(const TestWsClient&) = delete;

  bool wait_open(std::chrono::milliseconds timeout) { return wait_state(1, timeout); }
  bool wait_closed(std::chrono::milliseconds timeout) { return wait_state(2, timeout); }
  bool failed() {
    std::lock_guard<std::mutex> lock(mutex_);
    return state_ == 3;
  }
  std::string subprotocol() {
    websocketpp::lib::error_code ec;
    const auto con = client_.get_con_from_hdl(hdl_, ec);
    return ec ? "" : con->get_response_header("Sec-WebSocket-Protocol");
  }
  int close_code() {
    std::lock_guard<std::mutex> lock(mutex_);
    return close_code_;
  }

  void send(const std::string& text) {
    websocketpp::lib::error_code ec;
    client_.send(hdl_, text, websocketpp::frame::opcode::text, ec);
    if (ec) throw std::runtime_error("websocket send: " + ec.message());
  }
  void close() {
    websocketpp::lib::error_code ec;
    client_.close(hdl_, websocketpp::close::status::normal, "test done", ec);
  }

  std::vector<WsFrame> frames() {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_;
  }
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_.size();
  }
  // Text frames whose JSON "op" is `op`, parsed.
  std::vector<nlohmann::json> ops(const std::string& op) {
    std::vector<nlohmann::json> out;
    for (const WsFrame& f : frames()) {
      if (f.binary) continue;
      nlohmann::json j = nlohmann::json::parse(f.payload, nullptr, false);
      if (j.is_object() && j.value("op", "") == op) out.push_back(std::move(j));
    }
    return out;
  }

 private:
  void set_state(int s) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      state_ = s;
    }
    cv_.notify_all();
  }
  bool wait_state(int s, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return state_ == s; });
  }

  Client client_;
  websocketpp::connection_hdl hdl_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
  int state_ = 0;  // 0 connecting, 1 open, 2 closed, 3 failed
  int close_code_ = 0;
  std::vector<WsFrame> frames_;
};

class StalledClient final {
 public:
  // Connects with a `receive_buffer` byte SO_RCVBUF, does the handshake for `subprotocol` (reads the 101
  // answer), then sends each of `texts` as a masked text frame and reads nothing more.
  StalledClient(int port, const std::string& subprotocol, const std::vector<std::string>& texts,
                int receive_buffer = 4096) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd_ < 0) throw std::runtime_error("socket failed");
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof(receive_buffer));
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0)
      throw std::runtime_error("connect failed");
    const std::string req = "GET / HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                            "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                            "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                            "Sec-WebSocket-Protocol: " +
                            subprotocol + "\r\n\r\n";
    write_all(req);
    std::string answer;
    char c = 0;
    while (answer.find("\r\n\r\n") == std::string::npos && ::read(fd_, &c, 1) == 1) answer.push_back(c);
    status_line_ = answer.substr(0, answer.find("\r\n"));
    for (const std::string& t : texts) write_all(masked_text_frame(t));
  }
  ~StalledClient() { ::close(fd_); }
  StalledClient(const StalledClient&) = delete;
  StalledClient& operator=(const StalledClient&) = delete;
  const std::string& status_line() const { return status_line_; }

 private:
  static std::string masked_text_frame(const std::string& text) {
    std::string f;
    f.push_back(static_cast<char>(0x81));  // FIN, text
    const std::size_t n = text.size();
    if (n < 126) {
      f.push_back(static_cast<char>(0x80 | n));
    } else {
      f.push_back(static_cast<char>(0x80 | 126));
      f.push_back(static_cast<char>((n >> 8) & 0xff));
      f.push_back(static_cast<char>(n & 0xff));
    }
    const unsigned char mask[4] = {0x12, 0x34, 0x56, 0x78};
    for (unsigned char m : mask) f.push_back(static_cast<char>(m));
    for (std::size_t i = 0; i < n; ++i)
      f.push_back(static_cast<char>(static_cast<unsigned char>(text[i]) ^ mask[i % 4]));
    return f;
  }
  void write_all(const std::string& s) {
    std::size_t off = 0;
    while (off < s.size()) {
      const ssize_t w = ::write(fd_, s.data() + off, s.size() - off);
      if (w <= 0) throw std::runtime_error("write failed");
      off += static_cast<std::size_t>(w);
    }
  }
  int fd_ = -1;
  std::string status_line_;
};

}  // namespace rehab::console::test
