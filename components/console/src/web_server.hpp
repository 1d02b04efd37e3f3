// The console's one port: HTTP GETs and WebSocket clients of either subprotocol (protocol.hpp), served by
// websocketpp on a thread of its own. Nothing the clients do can block the caller: frames for a client go
// into its bounded queue (the oldest dropped and counted when full), and are handed to the socket only while
// less than `max_buffered_bytes` wait there, so a client that never reads costs a bounded amount of memory.
//
//   WebServer::Handlers h;
//   h.http = [](const std::string& target) { return WebServer::Http{200, "text/plain", "hi"}; };
//   h.text = [](WebServer::ClientId id, const std::string& text) { ... };   // on the server thread
//   WebServer server({"127.0.0.1", 0, 64, 256 << 10}, h);                     // listening once built
//   std::cout << server.port();  server.send_text(id, "{...}");               // any thread
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rehab/console/protocol.hpp"

namespace rehab::console {

class WebServer final {
 public:
  using ClientId = std::uint64_t;
  struct Http {
    int status = 200;
    std::string content_type;
    std::string body;
  };
  // Called on the server thread; none may block for long.
  struct Handlers {
    std::function<void(ClientId, Subprotocol, const std::string& peer)> opened;
    std::function<void(ClientId, const std::string& text)> text;
    std::function<void(ClientId)> closed;
    std::function<Http(const std::string& target)> http;  // GET or HEAD of a non-WebSocket request
  };
  struct Options {
    std::string address = "127.0.0.1";
    std::uint16_t port = 8765;  // 0: any free port (port() says which)
    std::size_t queue_frames = 64;
    // Bytes per client waiting in websocketpp before its queue holds the frames back; the kernel's send
    // buffer of the connection (SO_SNDBUF) is set to half of it.
    std::size_t max_buffered_bytes = 256u * 1024u;
  };

  // Listens at once; an address that does not parse or a port that cannot be had is an InputError naming
  // them (parameters listen.address / listen.port).
  WebServer(const Options& options, Handlers handlers);
  ~WebServer();  // closes every client (going away) and joins the thread
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  std::uint16_t port() const;

  // Queue a frame for one client (nothing when it is gone), or for every client of `to`. Any thread.
  void send_text(ClientId client, std::string text);
  void send_binary(ClientId client, std::string bytes);
  void broadcast_text(Subprotocol to, const std::string& text);
  // Closes a client's connection (normal closure, with `reason`).
  void close(ClientId client, const std::string& reason);

  std::size_t clients() const;
  std::size_t clients(Subprotocol of) const;
  std::uint64_t frames_dropped() const;  // by full queues, every client since start
  std::uint64_t frames_sent() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rehab::console
