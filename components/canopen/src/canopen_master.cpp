#include "rehab/canopen/canopen_master.hpp"

#include <chrono>
#include <cstdio>

#include "rehab/core/error.hpp"

namespace rehab::canopen {
namespace {

constexpr std::uint32_t kPdoInvalid = 0x80000000u;

std::string object_name(std::uint16_t index, std::uint8_t sub) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%04X:%02X", index, sub);
  return text;
}

std::string hex_bytes(const std::vector<std::uint8_t>& b) {
  std::string s;
  for (std::uint8_t x : b) {
    char t[4];
    std::snprintf(t, sizeof t, "%02X", x);
    s += (s.empty() ? "" : " ") + std::string(t);
  }
  return s.empty() ? "(none)" : s;
}

std::vector<std::uint8_t> le(std::uint32_t v, std::size_t n) {
  std::vector<std::uint8_t> b(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
  return b;
}

double steady_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

std::string visible_string(const std::vector<std::uint8_t>& bytes) {
  std::string s(bytes.begin(), bytes.end());
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

std::uint32_t le_value(const std::vector<std::uint8_t>& bytes) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < bytes.size() && i < 4; ++i) v |= std::uint32_t{bytes[i]} << (8 * i);
  return v;
}

DriveSetup reference_drive_setup(std::uint8_t node) {
  DriveSetup s;
  s.node = node;
  s.rpdos = {{1, 1, make_mapping({{0x6040, 0, 16}, {0x607A, 0, 32}})},
             {2, 1, make_mapping({{0x60B1, 0, 32}})}};
  s.tpdos = {{1, 1, make_mapping({{0x6041, 0, 16}, {0x6064, 0, 32}})},
             {2, 1, make_mapping({{0x606C, 0, 32}, {0x6077, 0, 16}})}};
  return s;
}

CanopenMaster::CanopenMaster(can::CanTransport& bus, Config config) : bus_(bus), config_(config) {
  require(is_node_id(config.node_id),
          "CANopen master: node id " + std::to_string(config.node_id) + " is outside 1..127");
  drives_.reserve(16);
}

void CanopenMaster::nmt(NmtCommand command, std::uint8_t node) {
  const can::Status s = bus_.send(nmt_frame(command, node));
  require(s.ok(), "NMT " + std::string(to_string(command)) + " to node " + std::to_string(node) + ": " +
                      can::describe(s));
}

void CanopenMaster::reset_and_wait_boot(std::uint8_t node, double timeout_s) {
  require(is_node_id(node), "node id " + std::to_string(node) + " is outside 1..127");
  nmt(NmtCommand::kResetCommunication, node);
  const double end = steady_now() + timeout_s;
  while (steady_now() < end) {
    const auto f = bus_.receive(0.01);
    if (!f) continue;
    process(*f, steady_now());
    const auto hb = decode_heartbeat(*f);
    if (hb && hb->node == node && hb->state == NmtState::kBootUp) return;
  }
  char text[32];
  std::snprintf(text, sizeof text, "%.3g s", timeout_s);
  char id[8];
  std::snprintf(id, sizeof id, "0x%03X", kHeartbeatBase + node);
  throw InputError("node " + std::to_string(node) + ": no boot-up (" + id + " [1] 00) within " + text +
                   " after NMT reset communication");
}

SdoResult CanopenMaster::sdo_read(std::uint8_t node, std::uint16_t index, std::uint8_t sub) {
  return sdo_upload(bus_, node, index, sub, config_.sdo_timeout_s,
                    [this](const CanFrame& f) { process(f, steady_now()); });
}

std::vector<std::uint8_t> CanopenMaster::read(std::uint16_t index, std::uint8_t sub, std::uint8_t node) {
  SdoResult r = sdo_read(node, index, sub);
  require(r.ok, r.error);
  return r.data;
}

DeviceIdentity CanopenMaster::read_identity(std::uint8_t node) {
  DeviceIdentity id;
  id.device_type = le_value(read(0x1000, 0, node));
  id.vendor_id = le_value(read(0x1018, 1, node));
  id.product_code = le_value(read(0x1018, 2, node));
  id.revision = le_value(read(0x1018, 3, node));
  id.serial = le_value(read(0x1018, 4, node));
  id.name = visible_string(read(0x1008, 0, node));
  return id;
}

void CanopenMaster::write_checked(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                  const std::vector<std::uint8_t>& bytes) {
  const SdoResult w = sdo_download(bus_, node, index, sub, bytes, config_.sdo_timeout_s,
                                   [this](const CanFrame& f) { process(f, steady_now()); });
  require(w.ok, w.error);
  const std::vector<std::uint8_t> back = read(index, sub, node);
  require(back == bytes, "node " + std::to_string(node) + " " + object_name(index, sub) + ": wrote " +
                             hex_bytes(bytes) + ", read back " + hex_bytes(back));
}

void CanopenMaster::write_u8(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint8_t v) {
  write_checked(node, index, sub, le(v, 1));
}
void CanopenMaster::write_u16(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint16_t v) {
  write_checked(node, index, sub, le(v, 2));
}
void CanopenMaster::write_u32(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t v) {
  write_checked(node, index, sub, le(v, 4));
}

void CanopenMaster::configure_pdo(std::uint8_t node, const PdoConfig& pdo, bool rpdo) {
  require(pdo.number >= 1 && pdo.number <= 4,
          "node " + std::to_string(node) + ": PDO number " + std::to_string(pdo.number) + " is outside 1..4");
  const auto k = static_cast<std::uint16_t>(pdo.number - 1);
  const std::uint16_t comm = static_cast<std::uint16_t>((rpdo ? 0x1400 : 0x1800) + k);
  const std::uint16_t map = static_cast<std::uint16_t>((rpdo ? 0x1600 : 0x1A00) + k);
  const std::uint32_t cob = rpdo ? rpdo_cob_id(pdo.number, node) : tpdo_cob_id(pdo.number, node);
  // CiA 301 7.2.2.5: disable the PDO (COB-ID bit 31), count 0, the mapping, the count, enable.
  write_u32(node, comm, 1, kPdoInvalid | cob);
  write_u8(node, map, 0, 0);
  for (std::uint8_t i = 0; i < pdo.mapping.count; ++i)
    write_u32(node, map, static_cast<std::uint8_t>(i + 1), mapping_value(pdo.mapping.entries[i]));
  write_u8(node, map, 0, pdo.mapping.count);
  write_u8(node, comm, 2, pdo.transmission_type);
  write_u32(node, comm, 1, cob);
}

void CanopenMaster::configure(const DriveSetup& setup) {
  const std::uint8_t node = setup.node;
  require(is_node_id(node), "drive setup: node id " + std::to_string(node) + " is outside 1..127");
  write_u16(node, 0x1017, 0, setup.drive_heartbeat_ms);
  if (setup.master_heartbeat_timeout_ms > 0)
    write_u32(node, 0x1016, 1, (std::uint32_t{config_.node_id} << 16) | setup.master_heartbeat_timeout_ms);
  Drive d;
  d.setup = setup;
  for (const PdoConfig& p : setup.rpdos) {
    configure_pdo(node, p, true);
    const auto k = static_cast<std::size_t>(p.number - 1);
    d.rpdo_configured[k] = true;
    d.rpdo_mappings[k] = p.mapping;
    d.rpdo_frames[k].id = rpdo_cob_id(p.number, node);
    const std::array<std::uint32_t, 8> zeros{};
    pack_pdo(p.mapping, zeros.data(), d.rpdo_frames[k]);
  }
  for (const PdoConfig& p : setup.tpdos) {
    configure_pdo(node, p, false);
    const auto k = static_cast<std::size_t>(p.number - 1);
    d.tpdo_mappings[k] = p.mapping;
    d.tpdo_cob_ids[k] = tpdo_cob_id(p.number, node);
  }
  for (Drive& existing : drives_)
    if (existing.setup.node == node) {
      existing = d;
      nodes_[node].heartbeat_timeout_s = setup.heartbeat_timeout_s;
      return;
    }
  drives_.push_back(d);
  nodes_[node].heartbeat_timeout_s = setup.heartbeat_timeout_s;
  nodes_[node].last_heartbeat = steady_now();
}

CanopenMaster::Drive* CanopenMaster::drive(std::uint8_t node) {
  for (Drive& d : drives_)
    if (d.setup.node == node) return &d;
  return nullptr;
}

const TpdoSample* CanopenMaster::tpdo(std::uint8_t node, int n) const {
  if (n < 1 || n > 4) return nullptr;
  for (const Drive& d : drives_)
    if (d.setup.node == node && d.tpdo_cob_ids[static_cast<std::size_t>(n - 1)] != 0)
      return &d.tpdo_samples[static_cast<std::size_t>(n - 1)];
  return nullptr;
}

const CanFrame* CanopenMaster::rpdo_frame(std::uint8_t node, int n) const {
  if (n < 1 || n > 4) return nullptr;
  for (const Drive& d : drives_)
    if (d.setup.node == node && d.rpdo_configured[static_cast<std::size_t>(n - 1)])
      return &d.rpdo_frames[static_cast<std::size_t>(n - 1)];
  return nullptr;
}

can::Status CanopenMaster::set_rpdo(std::uint8_t node, int n, const std::uint32_t* values) {
  Drive* d = drive(node);
  if (d == nullptr || n < 1 || n > 4 || !d->rpdo_configured[static_cast<std::size_t>(n - 1)])
    return {can::StatusCode::kInvalidFrame, 0};
  const auto k = static_cast<std::size_t>(n - 1);
  if (!pack_pdo(d->rpdo_mappings[k], values, d->rpdo_frames[k])) return {can::StatusCode::kInvalidFrame, 0};
  return {};
}

can::Status CanopenMaster::heartbeat(double now) {
  if (config_.heartbeat_period_s <= 0 || now < next_heartbeat_) return {};
  next_heartbeat_ = (now - next_heartbeat_ > config_.heartbeat_period_s)
                        ? now + config_.heartbeat_period_s
                        : next_heartbeat_ + config_.heartbeat_period_s;
  return bus_.send(heartbeat_frame(config_.node_id, NmtState::kOperational));
}

can::Status CanopenMaster::cycle(double now) {
  can::Status first;
  for (const Drive& d : drives_)
    for (std::size_t k = 0; k < 4; ++k)
      if (d.rpdo_configured[k]) {
        const can::Status s = bus_.send(d.rpdo_frames[k]);
        if (!s.ok() && first.ok()) first = s;
      }
  const can::Status s = bus_.send(sync_frame());
  if (s.ok()) ++syncs_;
  if (!s.ok() && first.ok()) first = s;
  const can::Status h = heartbeat(now);
  if (!h.ok() && first.ok()) first = h;
  return first;
}

void CanopenMaster::process(const CanFrame& frame, double now) {
  if (const auto hb = decode_heartbeat(frame)) {
    NodeStatus& n = nodes_[hb->node];
    n.state = hb->state;
    n.last_heartbeat = now;
    n.heartbeat_lost = false;
    if (hb->state == NmtState::kBootUp) {
      ++n.boot_ups;
      if (on_boot_up_) on_boot_up_(hb->node);
    }
    return;
  }
  if (const auto e = decode_emcy(frame)) {
    NodeStatus& n = nodes_[e->node];
    ++n.emcys;
    n.last_emcy = *e;
    if (on_emcy_) on_emcy_(*e);
    return;
  }
  for (Drive& d : drives_)
    for (std::size_t k = 0; k < 4; ++k)
      if (d.tpdo_cob_ids[k] != 0 && frame.id == d.tpdo_cob_ids[k]) {
        TpdoSample& s = d.tpdo_samples[k];
        if (unpack_pdo(d.tpdo_mappings[k], frame, s.values.data())) {
          s.time = now;
          ++s.count;
        } else {
          ++unknown_frames_;  // a TPDO shorter than its mapping
        }
        return;
      }
  // SDO answers outside a transfer, other nodes' PDOs, our own echo on a shared bus.
  ++unknown_frames_;
}

void CanopenMaster::poll(double now) {
  while (const auto f = bus_.receive(0.0)) process(*f, now);
  for (std::size_t node = 1; node < nodes_.size(); ++node) {
    NodeStatus& n = nodes_[node];
    if (n.heartbeat_timeout_s <= 0 || n.heartbeat_lost) continue;
    if (now - n.last_heartbeat > n.heartbeat_timeout_s) {
      n.heartbeat_lost = true;
      if (on_heartbeat_lost_) on_heartbeat_lost_(static_cast<std::uint8_t>(node));
    }
  }
}

}  // namespace rehab::canopen
