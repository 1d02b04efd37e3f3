// A UDP/IPv4 socket for the rig's datagrams (docs/UDP.md): bound to receive with a timeout (so that a receive
// loop can notice a stop request without spinning), or aimed at one destination to send.
//
//   auto rx = rehab::components::UdpSocket::bind("127.0.0.1", 0, 0.1);  // port 0: the kernel picks one
//   std::uint16_t port = rx.local_port();
//   std::vector<std::uint8_t> buf;
//   if (rx.receive(buf)) { ... }                                       // false: timed out
//   auto tx = rehab::components::UdpSocket::sender("127.0.0.1", port);
//   bool sent = tx.send(bytes);                                        // false: counted by the caller
//
// A bad address or a port that cannot be bound is an InputError naming it; any other socket failure a
// std::runtime_error naming the call and errno's text.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace rehab::components {

class UdpSocket final {
 public:
  static UdpSocket bind(const std::string& address, std::uint16_t port, double receive_timeout_s);
  static UdpSocket sender(const std::string& address, std::uint16_t port);
  ~UdpSocket();
  UdpSocket(UdpSocket&& other) noexcept;
  UdpSocket& operator=(UdpSocket&& other) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  std::uint16_t local_port() const;
  // Waits at most the receive timeout for one datagram; its bytes (whole, up to 64 KiB) go to `out`.
  // False on timeout or interruption. Other failures throw.
  bool receive(std::vector<std::uint8_t>& out);
  // One datagram to the sender's destination; false when the kernel refused it.
  bool send(const std::vector<std::uint8_t>& bytes);
  std::string describe() const { return describe_; }  // "127.0.0.1:7311"

 private:
  UdpSocket(int fd, std::string describe) : fd_(fd), describe_(std::move(describe)) {}
  int fd_ = -1;
  std::string describe_;
};

}  // namespace rehab::components
