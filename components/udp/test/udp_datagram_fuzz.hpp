// The fuzz body of the UDP datagram decoders (sensor sample, drive command, drive state), shared by the unit
// test (random and mutated bytes) and the libFuzzer target rehab_fuzz_udp_datagram (tests/fuzz, CMake option
// REHAB_FUZZ with clang):
//   any bytes decode to a datagram or an error, without a crash or a read past the end (ASan, libFuzzer),
//   and whatever decodes re-encodes to the very same bytes (no field is silently dropped or altered).
#pragma once

#include <cstdlib>
#include <cstring>

#include "rehab/components/udp_datagram.hpp"

namespace rehab::components::udp {

// 0 when the invariants hold; aborts (a fuzzer finding) when they do not.
inline int fuzz_decode(const std::uint8_t* data, std::size_t size) {
  const auto same = [&](const std::vector<std::uint8_t>& re) {
    return re.size() == size && (size == 0 || std::memcmp(re.data(), data, size) == 0);
  };
  const Decoded<SensorDatagram> s = decode_sensor(data, size);
  if (s && !same(encode(s.datagram))) std::abort();
  const Decoded<DriveDatagram> d = decode_drive(data, size);
  if (d && !same(encode(d.datagram))) std::abort();
  const Decoded<DriveStateDatagram> f = decode_drive_state(data, size);
  if (f && !same(encode(f.datagram))) std::abort();
  if (int(bool(s)) + int(bool(d)) + int(bool(f)) > 1) std::abort();  // the kind byte tells them apart
  return 0;
}

}  // namespace rehab::components::udp
