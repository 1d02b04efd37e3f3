// The CANopen master (CiA 301) for one drive per joint: NMT, boot-up detection, the drive's identity
// (0x1018) and name (0x1008) read at start, SDO reads and writes (every write read back), the PDO mapping
// written at start with the disable-count-remap-enable sequence, the SYNC producer at the control rate with
// the RPDOs sent before each SYNC, the heartbeat consumer (a node silent for its heartbeat time is
// reported), the master's own heartbeat, and EMCY frames decoded.
//
//   rehab::canopen::CanopenMaster master(bus, {});                  // master heartbeat id 127, 100 ms
//   master.reset_and_wait_boot(5, 2.0);                              // NMT reset communication, boot-up
//   rehab::canopen::DeviceIdentity id = master.read_identity(5);     // 0x1018:1..4, 0x1000, 0x1008
//   master.configure(rehab::canopen::reference_drive_setup(5));      // heartbeats, PDOs (read back)
//   master.nmt(NmtCommand::kStart, 5);
//   // each control period (real time: no allocation, errors as return values):
//   master.poll(now);                                                // TPDOs, heartbeats, EMCY in
//   const TpdoSample* s = master.tpdo(5, 1);                         // statusword, position actual
//   master.set_rpdo(5, 1, values);                                   // controlword, target position
//   can::Status st = master.cycle(now);                              // RPDOs, then SYNC, heartbeat
//
// Start-up calls (reset_and_wait_boot, read_identity, read, write_checked, configure) throw rehab::InputError
// naming the node, the object and the SDO abort; the real-time calls never throw. Every `now` is
// steady-clock seconds (std::chrono::steady_clock since its epoch): configure() starts a drive's heartbeat
// deadline on that clock.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rehab/canopen/canopen_frames.hpp"
#include "rehab/canopen/canopen_slave.hpp"
#include "rehab/canopen/pdo.hpp"
#include "rehab/canopen/sdo.hpp"

namespace rehab::canopen {

struct DriveSetup {
  std::uint8_t node = 0;
  std::vector<PdoConfig> rpdos;                     // master -> drive
  std::vector<PdoConfig> tpdos;                     // drive -> master
  std::uint16_t drive_heartbeat_ms = 100;           // written to the drive's 0x1017
  std::uint16_t master_heartbeat_timeout_ms = 300;  // the drive's 0x1016:1 for the master (0: not watched)
  double heartbeat_timeout_s = 0.3;                 // the master reports the drive lost after this silence
};

// The reference drive's PDOs (the CiA 402 objects the profile exchanges each period), synchronous:
//   RPDO1 0x6040 controlword (16) + 0x607A target position (32)     6 bytes
//   RPDO2 0x60B1 velocity offset (32)                                4 bytes
//   TPDO1 0x6041 statusword (16) + 0x6064 position actual (32)      6 bytes
//   TPDO2 0x606C velocity actual (32) + 0x6077 torque actual (16)   6 bytes
// (the three RPDO objects are 80 bits and the four TPDO objects 96: more than one PDO's 64 each).
DriveSetup reference_drive_setup(std::uint8_t node);

struct TpdoSample {
  std::array<std::uint32_t, 8> values{};  // by mapping entry (sign_extend for INTEGER objects)
  double time = 0;                        // when it came (the caller's clock)
  std::size_t count = 0;                  // TPDOs of this number received so far
};

struct NodeStatus {
  std::optional<NmtState> state;  // from the last heartbeat or boot-up
  double last_heartbeat = 0;
  double heartbeat_timeout_s = 0;  // 0: not watched
  bool heartbeat_lost = false;
  std::size_t boot_ups = 0;
  std::size_t emcys = 0;
  Emcy last_emcy;
};

class CanopenMaster final {
 public:
  struct Config {
    std::uint8_t node_id = 127;       // the id of the master's own heartbeat (0x700 + id)
    double heartbeat_period_s = 0.1;  // the master's heartbeat (0: none)
    double sdo_timeout_s = 0.5;
  };

  CanopenMaster(can::CanTransport& bus, Config config);

  // ---- start-up (throw InputError) ----
  void nmt(NmtCommand command, std::uint8_t node);  // node 0: every node
  // NMT reset communication, then waits for the node's boot-up (0x700+node [1] 00).
  void reset_and_wait_boot(std::uint8_t node, double timeout_s);
  DeviceIdentity read_identity(std::uint8_t node);
  std::vector<std::uint8_t> read(std::uint16_t index, std::uint8_t sub, std::uint8_t node);
  // Writes, then reads back and compares: a drive that accepts and keeps another value is an error.
  void write_checked(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                     const std::vector<std::uint8_t>& bytes);
  void write_u8(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint8_t v);
  void write_u16(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint16_t v);
  void write_u32(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t v);
  // The drive's heartbeats, then every PDO (disable, count 0, mapping, count, enable, transmission type),
  // every write read back; the node is then watched and cycled.
  void configure(const DriveSetup& setup);

  // ---- real time (never throw, never allocate) ----
  // The values of RPDO n of `node` for the next cycle (values by mapping entry). kInvalidFrame if that
  // RPDO is not configured.
  can::Status set_rpdo(std::uint8_t node, int n, const std::uint32_t* values);
  // Sends every configured RPDO, then the SYNC, then the master's heartbeat when due. The first error.
  can::Status cycle(double now);
  // Takes one frame (TPDO, heartbeat, boot-up, EMCY); unknown frames are counted (unknown_frames()).
  void process(const CanFrame& frame, double now);
  // Every frame already received (no wait), then the heartbeat deadlines.
  void poll(double now);
  // Sends the master's heartbeat when due (cycle() calls it).
  can::Status heartbeat(double now);

  const TpdoSample* tpdo(std::uint8_t node, int n) const;
  // The RPDO n of `node` as set_rpdo last packed it (what cycle() sends); nullptr if not configured. A
  // SYNC producer on its own thread (components/actuator_bridge/cia402_drive.hpp) copies it from here.
  const CanFrame* rpdo_frame(std::uint8_t node, int n) const;
  const NodeStatus& node_status(std::uint8_t node) const { return nodes_[node & 0x7F]; }
  std::size_t unknown_frames() const { return unknown_frames_; }
  std::size_t syncs_sent() const { return syncs_; }

  void on_emcy(std::function<void(const Emcy&)> f) { on_emcy_ = std::move(f); }
  void on_heartbeat_lost(std::function<void(std::uint8_t node)> f) { on_heartbeat_lost_ = std::move(f); }
  void on_boot_up(std::function<void(std::uint8_t node)> f) { on_boot_up_ = std::move(f); }

 private:
  struct Drive {
    DriveSetup setup;
    std::array<CanFrame, 4> rpdo_frames{};
    std::array<bool, 4> rpdo_configured{};
    std::array<PdoMapping, 4> rpdo_mappings{};
    std::array<PdoMapping, 4> tpdo_mappings{};
    std::array<std::uint32_t, 4> tpdo_cob_ids{};
    std::array<TpdoSample, 4> tpdo_samples{};
  };
  SdoResult sdo_read(std::uint8_t node, std::uint16_t index, std::uint8_t sub);
  Drive* drive(std::uint8_t node);
  void configure_pdo(std::uint8_t node, const PdoConfig& pdo, bool rpdo);

  can::CanTransport& bus_;
  Config config_;
  std::vector<Drive> drives_;  // filled by configure(), not in real time
  std::array<NodeStatus, 128> nodes_{};
  double next_heartbeat_ = 0;
  std::size_t unknown_frames_ = 0;
  std::size_t syncs_ = 0;
  std::function<void(const Emcy&)> on_emcy_;
  std::function<void(std::uint8_t)> on_heartbeat_lost_;
  std::function<void(std::uint8_t)> on_boot_up_;
};

// 0x1008 and other VISIBLE_STRINGs from their SDO bytes (a trailing NUL cut).
std::string visible_string(const std::vector<std::uint8_t>& bytes);
std::uint32_t le_value(const std::vector<std::uint8_t>& bytes);

}  // namespace rehab::canopen
