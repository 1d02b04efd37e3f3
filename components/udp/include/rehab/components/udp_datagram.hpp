// The rig's UDP datagram format, version 1 (docs/UDP.md): sensor samples from a motion-capture / IMU computer
// to rehab-sensor-bridge, and drive commands from rehab-actuator-bridge to a real drive. Pure: bytes in,
// bytes out, no sockets, no clock.
//
//   udp::SensorDatagram s;
//   s.seq = 0;  s.time_ns = 0;  s.arm_deg = {12.5, 40.1};
//   std::vector<std::uint8_t> bytes = udp::encode(s);
//   udp::Decoded<udp::SensorDatagram> d = udp::decode_sensor(bytes.data(), bytes.size());
//   if (!d) std::cerr << udp::to_string(d.error);   // never throws, never reads past `size`
//
// Little-endian, a fixed 32-byte header then float64 values:
//   off size  field
//     0    4  magic "RHUD"
//     4    1  version (1)
//     5    1  kind: 1 sensor sample, 2 drive command
//     6    2  flags: sensor 0; drive bit 0 HOLD, bit 1 STOP
//     8    4  stream_id: the sender's run; a new value means the sender restarted
//    12    1  joint_mask: bit 0 shoulder, 1 elbow, 2 hip, 3 knee
//    13    1  joint_count: number of bits set in joint_mask
//    14    2  reserved, 0
//    16    8  seq (u64): +1 per datagram of the stream
//    24    8  time_ns (i64): the sender's monotonic clock, nanoseconds
//    32       values, float64, joints in mask-bit order: sensor one angle (deg) per joint; drive all
//    positions
//             (deg) then all velocities (deg/s)
// Sensor joint_mask is 0x3 (arm) or 0xF (arm and leg); drive joint_mask is 0xC (hip, knee).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace rehab::components::udp {

inline constexpr std::array<std::uint8_t, 4> kMagic = {'R', 'H', 'U', 'D'};
inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::size_t kHeaderSize = 32;

enum class Kind : std::uint8_t { kSensorSample = 1, kDriveCommand = 2 };

inline constexpr std::uint8_t kShoulderBit = 0x1, kElbowBit = 0x2, kHipBit = 0x4, kKneeBit = 0x8;
inline constexpr std::uint8_t kArmMask = kShoulderBit | kElbowBit;
inline constexpr std::uint8_t kLegMask = kHipBit | kKneeBit;

inline constexpr std::uint16_t kHoldFlag = 0x1;  // drive: hold where you are (no setpoint)
inline constexpr std::uint16_t kStopFlag = 0x2;  // drive: protective stop latched in the bridge

struct SensorDatagram {
  std::uint32_t stream_id = 0;
  std::uint64_t seq = 0;
  std::int64_t time_ns = 0;
  std::array<double, 2> arm_deg{};  // shoulder, elbow; NaN: missing
  bool has_leg = false;
  std::array<double, 2> leg_deg{};  // hip, knee (only with has_leg)
};

struct DriveDatagram {
  std::uint32_t stream_id = 0;
  std::uint64_t seq = 0;
  std::int64_t time_ns = 0;
  std::uint16_t flags = 0;                 // kHoldFlag | kStopFlag
  std::array<double, 2> position_deg{};    // hip, knee
  std::array<double, 2> velocity_deg_s{};  // hip, knee
};

// Why a datagram was refused; every one is counted by name on the receiver's diagnostics.
enum class DecodeError : std::uint8_t {
  kNone,
  kTooShort,    // fewer than kHeaderSize bytes
  kBadMagic,    // not "RHUD"
  kBadVersion,  // version other than 1
  kBadKind,     // not the kind this receiver takes
  kBadFlags,    // flag bits this kind does not define
  kBadJoints,   // joint mask not one this kind allows, or joint_count != bits in the mask, or reserved != 0
  kBadLength,   // size is not header + the values the mask announces
  kBadValue,    // drive: a non-finite position or velocity
};
inline constexpr std::size_t kDecodeErrorCount = 9;
std::string_view to_string(DecodeError e);  // "too_short", "bad_magic", ...

template <class T>
struct Decoded {
  T datagram{};
  DecodeError error = DecodeError::kNone;
  explicit operator bool() const { return error == DecodeError::kNone; }
};

std::vector<std::uint8_t> encode(const SensorDatagram& d);
std::vector<std::uint8_t> encode(const DriveDatagram& d);
// Total functions: any bytes give a datagram or an error, never a crash or a read past `size`.
Decoded<SensorDatagram> decode_sensor(const std::uint8_t* data, std::size_t size);
Decoded<DriveDatagram> decode_drive(const std::uint8_t* data, std::size_t size);

}  // namespace rehab::components::udp
