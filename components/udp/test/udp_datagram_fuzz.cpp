// libFuzzer target of the UDP datagram decoders (docs/UDP.md). Built with -DREHAB_FUZZ=ON and clang:
//   build/tests/rehab_udp_datagram_fuzz -max_total_time=60
#include "udp_datagram_fuzz.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rehab::components::udp::fuzz_decode(data, size);
}
