// The master against the fake slave on an in-process bus (the slave in a thread of its own): boot-up, the
// identity and name, the PDO configuration sequence (checked frame by frame against CiA 301's
// disable-count-remap-enable order, bytes by hand), every write read back, the cycle's order (RPDOs, then
// SYNC), the heartbeat consumer and EMCY decoding.
#include "rehab/canopen/canopen_master.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "fake_drive.hpp"
#include "rehab/canopen/in_process_bus.hpp"
#include "rehab/core/error.hpp"

namespace rehab::canopen {
namespace {

using can::make_frame;
constexpr std::uint8_t kNode = 5;

class MasterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    slave.on_sync([this] { test::follow_targets(od); });
    slave.power_on(test::steady_seconds());
    thread = std::thread([this] { test::run_slave(slave, *drive_port, stop); });
    boot_frames();  // the power-on boot-up, as the sniffer saw it
  }
  void TearDown() override {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  std::vector<can::CanFrame> boot_frames() {
    std::vector<can::CanFrame> frames;
    while (auto f = sniffer->receive(0)) frames.push_back(*f);
    return frames;
  }

  can::InProcessBus bus;
  std::unique_ptr<can::CanTransport> master_port = bus.connect("master", 4096);
  std::unique_ptr<can::CanTransport> drive_port = bus.connect("drive", 4096);
  std::unique_ptr<can::CanTransport> sniffer = bus.connect("sniffer", 8192);
  ObjectDictionary od = test::reference_drive_dictionary(kNode);
  CanopenSlave slave{od, kNode, *drive_port};
  CanopenMaster master{*master_port, {}};
  std::atomic<bool> stop{false};
  std::thread thread;
};

TEST_F(MasterTest, ResetWaitsForTheBootUpThenReadsIdentityAndName) {
  master.reset_and_wait_boot(kNode, 2.0);
  EXPECT_EQ(master.node_status(kNode).boot_ups, 1u);
  const DeviceIdentity id = master.read_identity(kNode);
  EXPECT_EQ(id.device_type, 0x00020192u);
  EXPECT_EQ(id.vendor_id, 0x000001E5u);
  EXPECT_EQ(id.product_code, 0x00402001u);
  EXPECT_EQ(id.revision, 0x00010002u);
  EXPECT_EQ(id.serial, 12345u);
  EXPECT_EQ(id.name, test::kFakeDriveName) << "a segmented upload of 0x1008";
}

TEST_F(MasterTest, ConfigureWritesThePdosInTheCia301OrderEachReadBack) {
  master.reset_and_wait_boot(kNode, 2.0);
  boot_frames();
  master.configure(reference_drive_setup(kNode));
  std::vector<can::CanFrame> requests;
  for (const can::CanFrame& f : boot_frames())
    if (f.id == 0x605) requests.push_back(f);
  // 0x1017 = 100 (2B 17 10 00 64 00), read back (40 17 10 00); 0x1016:1 = 0x007F012C; then RPDO1:
  const std::vector<can::CanFrame> expected_start = {
      make_frame(0x605, {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0x00, 0x00}),
      make_frame(0x605, {0x40, 0x17, 0x10, 0x00, 0, 0, 0, 0}),
      make_frame(0x605, {0x23, 0x16, 0x10, 0x01, 0x2C, 0x01, 0x7F, 0x00}),
      make_frame(0x605, {0x40, 0x16, 0x10, 0x01, 0, 0, 0, 0}),
      make_frame(0x605, {0x23, 0x00, 0x14, 0x01, 0x05, 0x02, 0x00, 0x80}),  // disable: 0x80000205
      make_frame(0x605, {0x40, 0x00, 0x14, 0x01, 0, 0, 0, 0}),
      make_frame(0x605, {0x2F, 0x00, 0x16, 0x00, 0x00, 0, 0, 0}),  // count 0
      make_frame(0x605, {0x40, 0x00, 0x16, 0x00, 0, 0, 0, 0}),
      make_frame(0x605, {0x23, 0x00, 0x16, 0x01, 0x10, 0x00, 0x40, 0x60}),  // 0x60400010 controlword
      make_frame(0x605, {0x40, 0x00, 0x16, 0x01, 0, 0, 0, 0}),
      make_frame(0x605, {0x23, 0x00, 0x16, 0x02, 0x20, 0x00, 0x7A, 0x60}),  // 0x607A0020 target position
      make_frame(0x605, {0x40, 0x00, 0x16, 0x02, 0, 0, 0, 0}),
      make_frame(0x605, {0x2F, 0x00, 0x16, 0x00, 0x02, 0, 0, 0}),  // count 2
      make_frame(0x605, {0x40, 0x00, 0x16, 0x00, 0, 0, 0, 0}),
      make_frame(0x605, {0x2F, 0x00, 0x14, 0x02, 0x01, 0, 0, 0}),  // synchronous
      make_frame(0x605, {0x40, 0x00, 0x14, 0x02, 0, 0, 0, 0}),
      make_frame(0x605, {0x23, 0x00, 0x14, 0x01, 0x05, 0x02, 0x00, 0x00}),  // enable: 0x00000205
      make_frame(0x605, {0x40, 0x00, 0x14, 0x01, 0, 0, 0, 0}),
  };
  ASSERT_GE(requests.size(), expected_start.size());
  for (std::size_t i = 0; i < expected_start.size(); ++i)
    EXPECT_EQ(requests[i], expected_start[i]) << i << ": " << can::to_string(requests[i]);
  // and the dictionary holds the reference mapping
  EXPECT_EQ(od.get_unsigned(0x1600, 0), 2u);
  EXPECT_EQ(od.get_unsigned(0x1601, 1), 0x60B10020u);
  EXPECT_EQ(od.get_unsigned(0x1A01, 2), 0x60770010u);
  EXPECT_EQ(od.get_unsigned(0x1801, 1), 0x285u);
}

TEST_F(MasterTest, CycleSendsRpdosThenSyncAndTheTpdosComeBack) {
  master.reset_and_wait_boot(kNode, 2.0);
  master.configure(reference_drive_setup(kNode));
  master.nmt(NmtCommand::kStart, kNode);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  boot_frames();
  const std::uint32_t rpdo1[2] = {0x000F, static_cast<std::uint32_t>(-1000)};
  const std::uint32_t rpdo2[1] = {static_cast<std::uint32_t>(-7)};
  ASSERT_TRUE(master.set_rpdo(kNode, 1, rpdo1).ok());
  ASSERT_TRUE(master.set_rpdo(kNode, 2, rpdo2).ok());
  EXPECT_EQ(master.set_rpdo(kNode, 3, rpdo2).code, can::StatusCode::kInvalidFrame)
      << "RPDO3 is not configured";
  // What set_rpdo packed, as a SYNC thread copies it (cia402_drive.hpp): the bytes of the sniffer's order
  // below, worked by hand (controlword 0x000F LE: 0F 00; -1000 = 0xFFFFFC18 LE: 18 FC FF FF).
  ASSERT_NE(master.rpdo_frame(kNode, 1), nullptr);
  EXPECT_EQ(*master.rpdo_frame(kNode, 1), make_frame(0x205, {0x0F, 0x00, 0x18, 0xFC, 0xFF, 0xFF}));
  ASSERT_NE(master.rpdo_frame(kNode, 2), nullptr);
  EXPECT_EQ(*master.rpdo_frame(kNode, 2), make_frame(0x305, {0xF9, 0xFF, 0xFF, 0xFF}));
  EXPECT_EQ(master.rpdo_frame(kNode, 3), nullptr) << "RPDO3 is not configured";
  EXPECT_EQ(master.rpdo_frame(kNode, 0), nullptr);
  EXPECT_EQ(master.rpdo_frame(kNode, 5), nullptr);
  EXPECT_EQ(master.rpdo_frame(static_cast<std::uint8_t>(kNode + 1), 1), nullptr) << "not a configured node";
  ASSERT_TRUE(master.cycle(test::steady_seconds()).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  master.poll(test::steady_seconds());
  // the sniffer's order: 205 [6] 0F 00 18 FC FF FF, 305 [4] F9 FF FF FF, 080 [0], the master heartbeat
  std::vector<can::CanFrame> seen;
  for (const can::CanFrame& f : boot_frames())
    if (f.id == 0x205 || f.id == 0x305 || f.id == 0x080 || f.id == 0x77F) seen.push_back(f);
  ASSERT_GE(seen.size(), 4u);
  EXPECT_EQ(seen[0], make_frame(0x205, {0x0F, 0x00, 0x18, 0xFC, 0xFF, 0xFF}));
  EXPECT_EQ(seen[1], make_frame(0x305, {0xF9, 0xFF, 0xFF, 0xFF}));
  EXPECT_EQ(seen[2], make_frame(0x080, {}));
  EXPECT_EQ(seen[3], make_frame(0x77F, {0x05}));
  const TpdoSample* t1 = master.tpdo(kNode, 1);
  const TpdoSample* t2 = master.tpdo(kNode, 2);
  ASSERT_NE(t1, nullptr);
  ASSERT_NE(t2, nullptr);
  EXPECT_EQ(t1->count, 1u);
  EXPECT_EQ(t1->values[0], 0x060Fu);
  EXPECT_EQ(sign_extend(t1->values[1], 32), -1000);
  EXPECT_EQ(sign_extend(t2->values[0], 32), -7);
  EXPECT_EQ(master.tpdo(kNode, 3), nullptr);
}

TEST_F(MasterTest, ASilentDriveIsReportedAfterItsHeartbeatTime) {
  master.reset_and_wait_boot(kNode, 2.0);
  master.configure(reference_drive_setup(kNode));
  std::vector<std::uint8_t> lost;
  master.on_heartbeat_lost([&](std::uint8_t n) { lost.push_back(n); });
  const double t0 = test::steady_seconds();
  while (test::steady_seconds() - t0 < 0.35) {
    master.poll(test::steady_seconds());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(lost.empty()) << "the drive beats every 100 ms";
  EXPECT_EQ(master.node_status(kNode).state, NmtState::kPreOperational);
  stop = true;
  thread.join();
  const double t1 = test::steady_seconds();
  master.poll(t1);
  master.poll(t1 + 0.31);
  EXPECT_EQ(lost, (std::vector<std::uint8_t>{kNode}));
  EXPECT_TRUE(master.node_status(kNode).heartbeat_lost);
}

TEST_F(MasterTest, AnEmcyIsDecodedAndNamed) {
  std::vector<std::string> emcys;
  master.on_emcy([&](const Emcy& e) { emcys.push_back(describe(e)); });
  master.process(make_frame(0x085, {0x10, 0x42, 0x09, 0, 0, 0, 0, 0}), 0);
  ASSERT_EQ(emcys.size(), 1u);
  EXPECT_EQ(emcys[0], "node 5 EMCY 0x4210 (device temperature), error register 0x09 (generic, temperature)");
  EXPECT_EQ(master.node_status(kNode).emcys, 1u);
}

TEST_F(MasterTest, SdoErrorsNameTheNodeObjectAndAbort) {
  try {
    master.read(0x2002, 0, kNode);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(
        e.what(),
        "node 5 SDO upload 0x2002:00: the drive answered abort 0x06020000 (object does not exist in the "
        "object dictionary)");
  }
  EXPECT_THROW(master.write_u32(kNode, 0x1018, 1, 7), InputError);
  try {
    master.read(0x1000, 0, 9);  // nobody is node 9
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("node 9 SDO upload 0x1000:00: no answer within 0.5 s"),
              std::string::npos)
        << e.what();
  }
}

TEST(Master, ItsOwnHeartbeatAtItsPeriod) {
  can::InProcessBus bus;
  auto port = bus.connect("master");
  auto sniffer = bus.connect("sniffer");
  CanopenMaster master(*port, {127, 0.1, 0.5});
  int beats = 0;
  for (int i = 0; i <= 100; ++i) {  // one second in 10 ms steps
    ASSERT_TRUE(master.heartbeat(i * 0.01).ok());
    while (const auto f = sniffer->receive(0)) {
      EXPECT_EQ(*f, make_frame(0x77F, {0x05}));  // 0x700 + 127, operational
      ++beats;
    }
  }
  EXPECT_EQ(beats, 11) << "at 0, 0.1, ..., 1.0 s";
  EXPECT_THROW(CanopenMaster(*port, {0, 0.1, 0.5}), InputError);
}

TEST(Master, NoBootUpIsAnInputErrorNamingTheNode) {
  can::InProcessBus bus;
  auto port = bus.connect("master");
  auto other = bus.connect("nobody");
  CanopenMaster master(*port, {});
  try {
    master.reset_and_wait_boot(7, 0.05);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("node 7: no boot-up (0x707 [1] 00)"), std::string::npos) << e.what();
  }
}

TEST(Master, AWriteTheDriveDoesNotKeepIsAnError) {
  // A liar: accepts every download (60 ...), answers every upload with 0 (43 ... 00 00 00 00).
  can::InProcessBus bus;
  auto port = bus.connect("master");
  auto liar = bus.connect("liar");
  std::atomic<bool> stop{false};
  std::thread t([&] {
    while (!stop) {
      const auto f = liar->receive(0.001);
      if (!f || f->id != 0x605) continue;
      can::CanFrame a = make_frame(0x585, {0x60, f->data[1], f->data[2], f->data[3], 0, 0, 0, 0});
      if ((f->data[0] >> 5) == 2) a.data[0] = 0x43;
      liar->send(a);
    }
  });
  CanopenMaster master(*port, {});
  try {
    master.write_u16(kNode, 0x1017, 0, 100);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "node 5 0x1017:00: wrote 64 00, read back 00 00 00 00");
  }
  stop = true;
  t.join();
}

}  // namespace
}  // namespace rehab::canopen
