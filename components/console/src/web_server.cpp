#include "web_server.hpp"

#include <algorithm>
#include <chrono>
#include <deque>
#include <map>
#include <mutex>
#include <thread>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "rehab/core/error.hpp"

namespace rehab::console {

namespace {

using Server = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
using Opcode = websocketpp::frame::opcode::value;

struct Frame {
  Opcode opcode;
  std::string payload;
};

struct Client {
  Hdl hdl;
  Subprotocol protocol = Subprotocol::kPage;
  std::deque<Frame> queue;
  bool pump_posted = false;
};

// Largest text frame a client may send (a command, a subscribe of every channel): more closes it.
constexpr std::size_t kMaxIncomingBytes = 64 * 1024;
// How often queues are offered to sockets again when nothing new arrives (a client whose socket was full).
constexpr auto kRepumpPeriod = std::chrono::milliseconds(20);

}  // namespace

class WebServer::Impl final {
 public:
  Impl(const Options& o, Handlers handlers) : options_(o), handlers_(std::move(handlers)) {
    server_.clear_access_channels(websocketpp::log::alevel::all);
    server_.clear_error_channels(websocketpp::log::elevel::all);
    server_.set_error_channels(websocketpp::log::elevel::fatal);
    server_.init_asio();
    server_.set_reuse_addr(true);
    server_.set_max_message_size(kMaxIncomingBytes);
    server_.set_validate_handler([this](Hdl h) { return validate(h); });
    server_.set_open_handler([this](Hdl h) { opened(h); });
    server_.set_close_handler([this](Hdl h) { closed(h); });
    server_.set_fail_handler([this](Hdl h) { closed(h); });
    server_.set_message_handler([this](Hdl h, Server::message_ptr m) { message(h, m); });
    server_.set_http_handler([this](Hdl h) { http(h); });
    // A fixed kernel send buffer per connection: what a client that stops reading can hold there is bounded
    // too (autotuning grows it to megabytes), and its queue starts dropping within seconds, not minutes.
    const int send_buffer = static_cast<int>(std::min<std::size_t>(o.max_buffered_bytes / 2, 1u << 24));
    server_.set_socket_init_handler([send_buffer](Hdl, asio::ip::tcp::socket& s) {
      asio::error_code ignored;
      s.set_option(asio::socket_base::send_buffer_size(send_buffer), ignored);
    });

    asio::error_code aec;
    const asio::ip::address address = asio::ip::make_address(o.address, aec);
    if (aec)
      throw InputError("parameter 'listen.address': '" + o.address + "' is not an IP address (" +
                       aec.message() + ")");
    websocketpp::lib::error_code ec;
    server_.listen(asio::ip::tcp::endpoint(address, o.port), ec);
    if (ec)
      throw InputError("parameters 'listen.address' / 'listen.port': cannot listen on " + o.address + ":" +
                       std::to_string(o.port) + ": " + ec.message());
    server_.start_accept(ec);
    if (ec) throw InputError("cannot accept connections on " + o.address + ": " + ec.message());
    const auto local = server_.get_local_endpoint(aec);
    if (aec) throw std::runtime_error("cannot read the listening port: " + aec.message());
    port_ = local.port();
    repump_ = std::make_unique<asio::steady_timer>(server_.get_io_service());
    schedule_repump();
    thread_ = std::thread([this] { server_.run(); });
  }

  ~Impl() {
    asio::post(server_.get_io_service(), [this] {
      stopping_ = true;
      websocketpp::lib::error_code ec;
      server_.stop_listening(ec);
      repump_->cancel();
      std::vector<Hdl> open;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const auto& [id, c] : clients_) open.push_back(c.hdl);
      }
      for (const Hdl& h : open)
        server_.close(h, websocketpp::close::status::going_away, "console stopping", ec);
    });
    // The closing handshakes get a moment; then the loop stops whatever is left.
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
    while (clients() > 0 && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    server_.stop();
    thread_.join();
  }

  std::uint16_t port() const { return port_; }

  void send(ClientId id, Opcode op, std::string payload) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = clients_.find(id);
    if (it == clients_.end()) return;
    enqueue(id, it->second, Frame{op, std::move(payload)});
  }

  void broadcast(Subprotocol to, const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [id, c] : clients_)
      if (c.protocol == to) enqueue(id, c, Frame{websocketpp::frame::opcode::text, text});
  }

  void close(ClientId id, const std::string& reason) {
    asio::post(server_.get_io_service(), [this, id, reason] {
      Hdl h;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const auto it = clients_.find(id);
        if (it == clients_.end()) return;
        h = it->second.hdl;
      }
      websocketpp::lib::error_code ec;
      server_.close(h, websocketpp::close::status::normal, reason, ec);
    });
  }

  std::size_t clients() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return clients_.size();
  }
  std::size_t clients(Subprotocol of) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::size_t n = 0;
    for (const auto& [id, c] : clients_) n += c.protocol == of ? 1 : 0;
    return n;
  }
  std::uint64_t dropped() const { return dropped_.load(); }
  std::uint64_t sent() const { return sent_.load(); }

 private:
  // Under mutex_. The oldest frame goes when the queue is full: a late frame is worth less than a new one.
  void enqueue(ClientId id, Client& c, Frame f) {
    if (c.queue.size() >= options_.queue_frames) {
      c.queue.pop_front();
      ++dropped_;
    }
    c.queue.push_back(std::move(f));
    if (!c.pump_posted) {
      c.pump_posted = true;
      asio::post(server_.get_io_service(), [this, id] { pump(id); });
    }
  }

  // On the server thread: hands queued frames to the socket while little waits there.
  void pump(ClientId id) {
    std::vector<Frame> out;
    Hdl h;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = clients_.find(id);
      if (it == clients_.end()) return;
      Client& c = it->second;
      c.pump_posted = false;
      h = c.hdl;
      websocketpp::lib::error_code ec;
      const auto con = server_.get_con_from_hdl(h, ec);
      if (ec || con->get_state() != websocketpp::session::state::open) return;
      std::size_t buffered = con->get_buffered_amount();
      while (!c.queue.empty() && buffered < options_.max_buffered_bytes) {
        buffered += c.queue.front().payload.size();
        out.push_back(std::move(c.queue.front()));
        c.queue.pop_front();
      }
    }
    for (Frame& f : out) {
      websocketpp::lib::error_code ec;
      server_.send(h, f.payload, f.opcode, ec);
      if (ec) return;  // closing: the close handler forgets the client
      ++sent_;
    }
  }

  void schedule_repump() {
    repump_->expires_after(kRepumpPeriod);
    repump_->async_wait([this](const asio::error_code& ec) {
      if (ec || stopping_) return;
      std::vector<ClientId> pending;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const auto& [id, c] : clients_)
          if (!c.queue.empty() && !c.pump_posted) pending.push_back(id);
      }
      for (ClientId id : pending) pump(id);
      schedule_repump();
    });
  }

  bool validate(Hdl h) {
    const auto con = server_.get_con_from_hdl(h);
    const auto chosen = choose_subprotocol(con->get_requested_subprotocols());
    if (!chosen) {
      con->set_status(websocketpp::http::status_code::bad_request);
      con->set_body("offer the WebSocket subprotocol " + std::string(kFoxgloveSubprotocol) + " or " +
                    std::string(kPageSubprotocol) + "\n");
      return false;
    }
    con->select_subprotocol(
        std::string(*chosen == Subprotocol::kFoxglove ? kFoxgloveSubprotocol : kPageSubprotocol));
    return true;
  }

  void opened(Hdl h) {
    const auto con = server_.get_con_from_hdl(h);
    const Subprotocol p =
        con->get_subprotocol() == kFoxgloveSubprotocol ? Subprotocol::kFoxglove : Subprotocol::kPage;
    ClientId id = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      id = ++last_id_;
      ids_[h] = id;
      clients_[id] = Client{h, p, {}, false};
    }
    if (handlers_.opened) handlers_.opened(id, p, con->get_remote_endpoint());
  }

  void closed(Hdl h) {
    ClientId id = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = ids_.find(h);
      if (it == ids_.end()) return;  // a failed handshake: never opened
      id = it->second;
      ids_.erase(it);
      clients_.erase(id);
    }
    if (handlers_.closed) handlers_.closed(id);
  }

  void message(Hdl h, const Server::message_ptr& m) {
    ClientId id = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = ids_.find(h);
      if (it == ids_.end()) return;
      id = it->second;
    }
    if (m->get_opcode() != websocketpp::frame::opcode::text) return;  // neither subprotocol takes binary
    if (handlers_.text) handlers_.text(id, m->get_payload());
  }

  void http(Hdl h) {
    const auto con = server_.get_con_from_hdl(h);
    const std::string& method = con->get_request().get_method();
    if (method != "GET" && method != "HEAD") {
      con->set_status(websocketpp::http::status_code::method_not_allowed);
      con->append_header("Allow", "GET, HEAD");
      return;
    }
    Http r = handlers_.http ? handlers_.http(con->get_resource()) : Http{404, "text/plain", "not found\n"};
    con->set_status(static_cast<websocketpp::http::status_code::value>(r.status));
    if (!r.content_type.empty()) con->append_header("Content-Type", r.content_type);
    con->append_header("Cache-Control", "no-store");
    if (method == "GET") con->set_body(std::move(r.body));
  }

  Options options_;
  Handlers handlers_;
  Server server_;
  std::uint16_t port_ = 0;
  std::unique_ptr<asio::steady_timer> repump_;
  std::thread thread_;
  bool stopping_ = false;  // server thread only

  mutable std::mutex mutex_;
  ClientId last_id_ = 0;
  std::map<Hdl, ClientId, std::owner_less<Hdl>> ids_;
  std::map<ClientId, Client> clients_;
  std::atomic<std::uint64_t> dropped_{0}, sent_{0};
};

WebServer::WebServer(const Options& options, Handlers handlers)
    : impl_(std::make_unique<Impl>(options, std::move(handlers))) {}
WebServer::~WebServer() = default;
std::uint16_t WebServer::port() const { return impl_->port(); }
void WebServer::send_text(ClientId c, std::string text) {
  impl_->send(c, websocketpp::frame::opcode::text, std::move(text));
}
void WebServer::send_binary(ClientId c, std::string bytes) {
  impl_->send(c, websocketpp::frame::opcode::binary, std::move(bytes));
}
void WebServer::broadcast_text(Subprotocol to, const std::string& text) { impl_->broadcast(to, text); }
void WebServer::close(ClientId c, const std::string& reason) { impl_->close(c, reason); }
std::size_t WebServer::clients() const { return impl_->clients(); }
std::size_t WebServer::clients(Subprotocol of) const { return impl_->clients(of); }
std::uint64_t WebServer::frames_dropped() const { return impl_->dropped(); }
std::uint64_t WebServer::frames_sent() const { return impl_->sent(); }

}  // namespace rehab::console
