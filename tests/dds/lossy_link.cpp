// rehab-test-lossy-link: a cable that loses and delays frames, for the multi-host tests on a kernel without
// tc netem (sch_netem). Forwards every Ethernet frame between two interfaces of the switch namespace
// (AF_PACKET, both directions), dropping each with probability LOSS and holding each for DELAY_MS while the
// impairment is on. SIGUSR1 turns it on, SIGUSR2 off (off at start: a session is set up first);
// SIGTERM/SIGINT end it. Prints its counts at the end.
//
//   ip netns exec rr-mh-switch rehab-test-lossy-link rr-mh-control rr-mh-ctl-b 0.10 20
//
// UDP checksums of IPv4 frames are set to 0 ("none", allowed for IPv4): a veth hands frames over with the
// checksum left to the offload, which a frame re-sent through a packet socket does not get.
#include <arpa/inet.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <random>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

std::atomic<bool> g_impaired{false};
std::atomic<bool> g_stop{false};

int open_on(const char* name) {
  const int fd = socket(AF_PACKET, SOCK_RAW, htons(ETH_P_ALL));
  const unsigned index = if_nametoindex(name);
  if (fd < 0 || index == 0) {
    std::fprintf(stderr, "lossy-link: no packet socket on %s: %s\n", name, std::strerror(errno));
    std::exit(2);
  }
  sockaddr_ll addr{};
  addr.sll_family = AF_PACKET;
  addr.sll_protocol = htons(ETH_P_ALL);
  addr.sll_ifindex = static_cast<int>(index);
  packet_mreq promisc{};
  promisc.mr_ifindex = static_cast<int>(index);
  promisc.mr_type = PACKET_MR_PROMISC;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      setsockopt(fd, SOL_PACKET, PACKET_ADD_MEMBERSHIP, &promisc, sizeof promisc) != 0) {
    std::fprintf(stderr, "lossy-link: cannot bind %s: %s\n", name, std::strerror(errno));
    std::exit(2);
  }
  return fd;
}

void clear_udp_checksum(std::vector<std::uint8_t>& f) {
  if (f.size() < 14 + 20 + 8 || f[12] != 0x08 || f[13] != 0x00) return;  // IPv4
  const std::size_t ihl = static_cast<std::size_t>(f[14] & 0x0f) * 4;
  const bool first_fragment = ((f[14 + 6] & 0x1f) | f[14 + 7]) == 0;
  if (f[14 + 9] != 17 || !first_fragment || f.size() < 14 + ihl + 8) return;  // UDP, its header here
  f[14 + ihl + 6] = 0;
  f[14 + ihl + 7] = 0;
}

struct Held {
  Clock::time_point due;
  int out;
  std::vector<std::uint8_t> frame;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s IF_A IF_B LOSS DELAY_MS\n", argv[0]);
    return 2;
  }
  const double loss = std::atof(argv[3]);
  const auto delay = std::chrono::microseconds(static_cast<long>(std::atof(argv[4]) * 1000));
  std::signal(SIGUSR1, [](int) { g_impaired = true; });
  std::signal(SIGUSR2, [](int) { g_impaired = false; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  std::signal(SIGINT, [](int) { g_stop = true; });
  const int a = open_on(argv[1]), b = open_on(argv[2]);
  std::mt19937_64 random(20261216);
  std::bernoulli_distribution lost(loss);
  std::deque<Held> held;  // in order of arrival; the delay is the same for all, so also in order of due time
  std::uint64_t forwarded = 0, dropped = 0;
  std::vector<std::uint8_t> buf(65536);
  while (!g_stop) {
    int timeout_ms = 100;
    if (!held.empty())
      timeout_ms = static_cast<int>(std::max<long>(
          0, std::chrono::duration_cast<std::chrono::milliseconds>(held.front().due - Clock::now()).count()));
    pollfd fds[2] = {{a, POLLIN, 0}, {b, POLLIN, 0}};
    const int n = poll(fds, 2, timeout_ms);
    for (int k = 0; n > 0 && k < 2; ++k) {
      if (!(fds[k].revents & POLLIN)) continue;
      sockaddr_ll from{};
      socklen_t len = sizeof from;
      const ssize_t got =
          recvfrom(fds[k].fd, buf.data(), buf.size(), MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &len);
      if (got <= 0 || from.sll_pkttype == PACKET_OUTGOING) continue;  // our own sends come back too
      const bool impaired = g_impaired;
      if (impaired && lost(random)) {
        ++dropped;
        continue;
      }
      Held h{Clock::now() + (impaired ? delay : Clock::duration::zero()), k == 0 ? b : a,
             std::vector<std::uint8_t>(buf.begin(), buf.begin() + got)};
      clear_udp_checksum(h.frame);
      held.push_back(std::move(h));
    }
    const auto now = Clock::now();
    while (!held.empty() && held.front().due <= now) {
      if (send(held.front().out, held.front().frame.data(), held.front().frame.size(), 0) > 0) ++forwarded;
      held.pop_front();
    }
  }
  std::printf("lossy-link: %llu frames forwarded, %llu dropped\n", static_cast<unsigned long long>(forwarded),
              static_cast<unsigned long long>(dropped));
  return 0;
}
