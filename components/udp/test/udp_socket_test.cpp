// The UDP socket on loopback: a datagram lands in the caller's buffer with its exact size, a timeout is
// nullopt, receive_now never waits, and the receive buffer asked for is what the kernel grants up to its cap
// (net.core.rmem_max).
#include "rehab/components/udp_socket.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <vector>

namespace rehab::components {
namespace {

TEST(UdpSocket, ReceivesOneDatagramIntoTheCallersBuffer) {
  UdpSocket rx = UdpSocket::bind("127.0.0.1", 0, 0.05);
  UdpSocket tx = UdpSocket::sender("127.0.0.1", rx.local_port());
  std::vector<std::uint8_t> buffer(UdpSocket::kMaxDatagramBytes, 0xAA);
  EXPECT_FALSE(rx.receive(buffer.data(), buffer.size()).has_value());  // nothing sent yet: timeout
  const std::vector<std::uint8_t> first(48, 7), second = {1, 2, 3};
  ASSERT_TRUE(tx.send(first));
  ASSERT_TRUE(tx.send(second));
  std::optional<std::size_t> n;
  for (int k = 0; k < 100 && !n; ++k) n = rx.receive(buffer.data(), buffer.size());
  ASSERT_EQ(n, std::optional<std::size_t>(48));
  EXPECT_TRUE(std::equal(first.begin(), first.end(), buffer.begin()));
  n.reset();
  for (int k = 0; k < 100 && !n; ++k) n = rx.receive(buffer.data(), buffer.size());
  ASSERT_EQ(n, std::optional<std::size_t>(3));  // its own size, not the previous one's or the buffer's
  EXPECT_EQ(buffer[0], 1);
  EXPECT_EQ(buffer[3], 7);  // the rest of the buffer is left alone
  EXPECT_EQ(buffer.size(), UdpSocket::kMaxDatagramBytes);
}

TEST(UdpSocket, ReceiveNowNeverWaits) {
  UdpSocket rx = UdpSocket::bind("127.0.0.1", 0, 5.0);  // a long timeout receive_now must not take
  UdpSocket tx = UdpSocket::sender("127.0.0.1", rx.local_port());
  std::vector<std::uint8_t> buffer(UdpSocket::kMaxDatagramBytes);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(rx.receive_now(buffer.data(), buffer.size()).has_value());
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2)) << "it waited for the timeout";
  ASSERT_TRUE(tx.send({4, 5}));
  std::optional<std::size_t> n = rx.receive(buffer.data(), buffer.size());  // until it is queued
  ASSERT_EQ(n, std::optional<std::size_t>(2));
  ASSERT_TRUE(tx.send({6}));
  ASSERT_TRUE(tx.send({7}));
  (void)rx.receive(buffer.data(), buffer.size());
  EXPECT_EQ(rx.receive_now(buffer.data(), buffer.size()), std::optional<std::size_t>(1));  // queued: taken
  EXPECT_EQ(buffer[0], 7);
}

TEST(UdpSocket, AsksTheKernelForTheReceiveBuffer) {
  int cap = 0;
  std::ifstream("/proc/sys/net/core/rmem_max") >> cap;
  if (cap <= 0) GTEST_SKIP() << "net.core.rmem_max is not readable";
  const int asked = 1 << 20;
  UdpSocket rx = UdpSocket::bind("127.0.0.1", 0, 0.05, asked);
  EXPECT_EQ(rx.receive_buffer_bytes(), std::min(asked, cap));
}

}  // namespace
}  // namespace rehab::components
