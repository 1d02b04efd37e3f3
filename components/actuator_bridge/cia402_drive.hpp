// The CiA 402 backend of rehab-actuator-bridge (`backend: cia402`, docs/DRIVES.md): one CiA 402 drive per
// joint over CANopen (CiA 301). At start (start(), throws InputError naming the node and object): NMT reset
// communication and boot-up, identity (0x1018) and name (0x1008) read and logged, the SDO configuration
// with every write read back (0x6060 = 8 checked on 0x6061, 0x60C2 = the control period, 0x607D from
// joint_limits.yaml, 0x6065/0x6066, 0x605A, 0x6007, 0x6072, heartbeats 0x1017/0x1016), the PDO mapping,
// NMT start. Each control period (step(), real time: no throw, no allocation while nothing fails): the
// drives' TPDOs in (statusword, position, velocity, torque, converted to degrees), the CiA 402 power state
// machine's next controlword from what the safety state machine wants (set_safety), the envelope's command
// converted to counts, the RPDOs, then the SYNC and the bridge's own heartbeat.
//
//   rehab::can::CannelloniTransport bus(...);                       // or SocketCAN, the in-process bus
//   Cia402Drive drive(limits, cia402::load_drive_config(path), bus, {});
//   drive.start();                                                  // InputError: the bridge exits 2
//   drive.await_enabled(1.0, 0.01);                                 // on activate: the drives powered
//   drive.set_safety(supervisor.state());                           // each period, before command()
//   drive.command(envelope.command(), flags);  drive.step(0.01);
//   drive.fault();                                                  // "" or what latches drive_fault
//   drive.request_fault_reset();                                    // on rehab rearm only
//
// fault() names the joint and node: a heartbeat lost (the drive silent for its heartbeat time), a drive in
// Fault (with the EMCY that came: error code and error register named), a master-profile timeout, a target
// outside the drive's count range, a CAN send error. A fault in the drive is reset (the rising edge of
// controlword bit 7) only after request_fault_reset(), i.e. by `rehab rearm`: the first re-arm resets the
// drive (and is refused while the drive is still in Fault), a second one is accepted once the cause is gone.
//
// The SYNC on its own clock (start_sync_thread, what the bridge does once the drives are enabled): a thread
// sleeps to absolute deadlines on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME, so no drift and no
// relative-sleep error piles up) and at each one sends the RPDOs the last step() packed, then the SYNC;
// nothing it does can block (the hand-over is a try_lock, a failed one resends the previous RPDOs), and it
// runs SCHED_FIFO when that is permitted. step() then only packs the RPDOs and sends the bridge's heartbeat:
// a control loop that stalls stops the heartbeat (the drives' 0x1016 reacts, as before), and after
// kMaxStaleSyncPeriods SYNC periods with no new RPDOs the thread sends nothing more until step() runs again
// (the drives then step on their own clock and hold, as when the bridge stops).
//
//   drive.start_sync_thread(next_tick + period / 2, period, 40);   // SYNC half a period after each step
//   drive.sync_thread_report();   // "SCHED_FIFO priority 40" or why not ("... not permitted (EPERM) ...")
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "actuator_backend.hpp"
#include "rehab/canopen/can_trace.hpp"
#include "rehab/canopen/canopen_master.hpp"
#include "rehab/cia402/drive_config.hpp"
#include "rehab/cia402/master_profile.hpp"
#include "rehab/safety/safety_supervisor.hpp"

namespace rehab::components {

// The bus a `--param can.interface` names (socketcan:IFACE | cannelloni:LOCALPORT:HOST:REMOTEPORT), wrapped
// in the trace `--param can.trace` names (*.pcap or *.log; empty: none). InputError naming the parameter.
class CanBus final {
 public:
  CanBus(const std::string& interface_spec, const std::string& trace_path);
  can::CanTransport& get() { return traced_ ? static_cast<can::CanTransport&>(*traced_) : *inner_; }

 private:
  std::unique_ptr<can::CanTransport> inner_;
  std::unique_ptr<can::CanTraceWriter> writer_;
  std::unique_ptr<can::TracingTransport> traced_;
};

struct Cia402DriveOptions {
  double boot_timeout_s = 2.0;                      // per drive, after NMT reset communication
  double master_heartbeat_period_s = 0.05;          // the bridge's heartbeat (the drives' 0x1016 watches it)
  std::uint16_t drive_heartbeat_ms = 50;            // written to each drive's 0x1017
  std::uint16_t master_heartbeat_timeout_ms = 150;  // each drive's 0x1016:1 for the bridge (0: not watched)
  double drive_heartbeat_timeout_s = 0.15;          // the bridge latches drive_fault after this silence
  double sdo_timeout_s = 0.5;
  // A drive whose TPDO1 (its answer to every SYNC) has not come for this many steps in a row is silent:
  // drive_fault, within this many periods (the heartbeat timeout is seconds, 3 periods only at 100 Hz and
  // 30 ms). 0: off, the heartbeat alone (a drive simulator stalled on a loaded computer trips a short one).
  int tpdo_timeout_periods = 0;
  std::function<double()> now_s;                // steady-clock seconds; empty: std::chrono::steady_clock
  std::function<void(const std::string&)> log;  // start-up lines (identity, name); empty: std::cerr
};

// SYNC periods the SYNC thread goes on with the previous RPDOs when step() has packed none since; after
// that it sends nothing until step() runs again (the drive's own free run takes over, after 3 periods).
inline constexpr int kMaxStaleSyncPeriods = 3;

// Throws InputError naming the field for timeouts <= 0 or a heartbeat timeout not above the heartbeat.
void check_cia402_drive_options(const Cia402DriveOptions& options);

// The per-joint PDO values of the last period, for diagnostics and tests.
struct Cia402JointIo {
  std::uint16_t controlword = 0;
  std::int32_t target_counts = 0;
  std::int32_t velocity_offset_counts_s = 0;
  std::uint16_t statusword = 0;
  std::int32_t position_counts = 0;
  std::int32_t velocity_counts_s = 0;
  std::int16_t torque_permille = 0;
  std::size_t tpdos = 0;  // TPDO1 received so far
  cia402::DriveState state = cia402::DriveState::kUnknown;
  cia402::MasterFault master_fault = cia402::MasterFault::kNone;
};

class Cia402Drive final : public ActuatorBackend {
 public:
  // Throws InputError for bad limits, a drive set whose 0x607D counts leave int32, or bad options. The bus
  // must outlive the backend.
  Cia402Drive(const safety::JointLimitSet& limits, const cia402::DriveSet& drives, can::CanTransport& bus,
              Cia402DriveOptions options);
  ~Cia402Drive() override;
  Cia402Drive(const Cia402Drive&) = delete;
  Cia402Drive& operator=(const Cia402Drive&) = delete;

  // Boot-up, identity, SDO configuration (read back), PDOs, NMT start, then the first TPDOs (the measured
  // posture). Throws InputError naming the joint, node and object on any failure.
  void start();
  // Steps the drives (wanting them enabled) every dt_s of the real steady clock until both are in
  // Operation enabled; false after timeout_s (fault() says why).
  bool await_enabled(double timeout_s, double dt_s);

  // On deactivation: disable voltage for `periods` periods of dt_s (the drives unpowered, Switch on
  // disabled), then NMT reset communication: the drives' communication objects go back to their power-on
  // values (no heartbeat consumer, no PDOs), so an inactive bridge that sends nothing faults no drive. The
  // next activation makes a new backend and starts it again.
  void release(int periods, double dt_s);

  // The SYNC on its own thread (above): the first at `first_sync`, then every period_s; SCHED_FIFO at
  // fifo_priority (1..99; 0: normal scheduling) when permitted. After start() only; InputError for a
  // period <= 0 or a priority outside 0..99, or when already running. The bus must take send() from two
  // threads (every transport here does; a trace file's writes then happen on the SYNC thread too).
  void start_sync_thread(std::chrono::steady_clock::time_point first_sync, double period_s,
                         int fifo_priority);
  // Joins the thread (within one period); step() sends RPDOs and SYNC itself again. release() calls it.
  void stop_sync_thread();
  bool sync_thread_running() const { return sync_thread_.joinable(); }
  // How the SYNC thread is scheduled: "SCHED_FIFO priority N", or why not.
  const std::string& sync_thread_report() const { return sync_report_; }
  // When step() last sent a SYNC itself (start-up, before the thread): the thread's first SYNC one period
  // after it keeps the drives' SYNC period unbroken.
  std::chrono::steady_clock::time_point last_step_sync() const { return last_step_sync_; }
  // SYNCs sent in all (by step() and by the SYNC thread).
  std::size_t syncs_sent() const { return master_.syncs_sent() + thread_syncs_.load(); }
  // SYNC thread: periods sent with the previous period's RPDOs (step() late, or the hand-over busy).
  std::uint64_t stale_sync_periods() const { return stale_periods_.load(); }
  // SYNC thread: periods with nothing sent (no new RPDOs for more than kMaxStaleSyncPeriods).
  std::uint64_t withheld_sync_periods() const { return withheld_periods_.load(); }
  // SYNC thread: deadlines it woke past by more than a period (skipped, never sent in a burst).
  std::uint64_t sync_overruns() const { return sync_overruns_.load(); }

  // What the safety state machine wants of the drives this period (cia402::wanted_for).
  void set_safety(safety::SafetyState state) { safety_ = state; }
  // rehab rearm: drives in Fault get the fault reset edge (once per request).
  void request_fault_reset() { reset_requested_ = true; }

  // The drives' frames now (TPDOs, heartbeats, EMCY, the TPDO watchdog) and fault() from them: before the
  // safety decision of a period, so that a fault found now stops the drives in this period's RPDOs. The
  // next step() uses them (it polls itself when refresh() was not called). Real time: no throw.
  void refresh();

  void command(const safety::LimitedCommand& command, DriveFlags flags) override;
  void step(double dt_s) override;
  const JointStates& state() const override { return measured_; }
  std::string fault() const override { return fault_; }
  bool measures_torque() const override { return true; }

  const canopen::DeviceIdentity& identity(std::size_t joint) const { return identities_[joint]; }
  const Cia402JointIo& io(std::size_t joint) const { return io_[joint]; }
  const canopen::CanopenMaster& master() const { return master_; }
  bool fault_reset_requested() const { return reset_requested_; }

 private:
  // Per joint: what makes fault_; fault_ is rebuilt only when it changes (no allocation per period).
  struct FaultKey {
    bool heartbeat_lost = false;
    cia402::MasterFault master_fault = cia402::MasterFault::kNone;
    std::size_t emcys = 0;
    bool emcy_latched = false;
    bool target_out_of_range = false;
    bool tpdo_lost = false;
    bool operator==(const FaultKey& o) const {
      return heartbeat_lost == o.heartbeat_lost && master_fault == o.master_fault && emcys == o.emcys &&
             emcy_latched == o.emcy_latched && target_out_of_range == o.target_out_of_range &&
             tpdo_lost == o.tpdo_lost;
    }
  };
  void configure_joint(std::size_t joint);
  void take_tpdos(std::size_t joint);
  void take_inputs(double now);  // poll, TPDOs, the TPDO watchdog
  void update_fault(can::StatusCode bus_status);
  double now() const;
  void sync_loop(std::chrono::steady_clock::time_point first, std::chrono::nanoseconds period);
  void hand_over_rpdos();  // step(): the packed RPDOs to the SYNC thread

  safety::JointLimitSet limits_;
  cia402::DriveSet drives_;
  Cia402DriveOptions options_;
  can::CanTransport& bus_;
  canopen::CanopenMaster master_;
  std::array<cia402::MasterProfile, kActuatedJoints> profiles_;
  std::array<canopen::DeviceIdentity, kActuatedJoints> identities_{};
  std::array<Cia402JointIo, kActuatedJoints> io_{};
  std::array<FaultKey, kActuatedJoints> keys_{};
  std::array<bool, kActuatedJoints> emcy_latched_{};
  can::StatusCode bus_status_ = can::StatusCode::kOk;
  can::Status last_bus_error_{};
  JointStates measured_{};
  JointVector command_deg_{}, command_deg_s_{};  // the envelope's last command
  safety::SafetyState safety_ = safety::SafetyState::kInactive;
  bool reset_requested_ = false;
  bool started_ = false;
  std::chrono::steady_clock::time_point last_step_sync_{};
  bool inputs_taken_ = false;  // refresh() took this period's inputs: step() does not poll again
  std::array<std::size_t, kActuatedJoints> tpdos_seen_{};
  std::array<int, kActuatedJoints> tpdo_missed_{};
  std::array<bool, kActuatedJoints> tpdo_lost_{};
  std::string fault_;

  // The SYNC thread and what step() hands it (under handover_mutex_, which the thread only try_locks).
  struct Handover {
    std::array<can::CanFrame, 2 * 4 * kActuatedJoints> frames{};
    std::size_t count = 0;
    bool fresh = false;  // packed by a step() since the thread last took it
  };
  std::mutex handover_mutex_;
  Handover handover_;
  std::thread sync_thread_;
  std::atomic<bool> sync_stop_{false};
  std::string sync_report_;
  std::atomic<std::size_t> thread_syncs_{0};
  std::atomic<std::uint64_t> stale_periods_{0}, withheld_periods_{0}, sync_overruns_{0};
  // The SYNC thread's last send status (code << 32 | errno), folded into fault() by step().
  std::atomic<std::uint64_t> sync_status_{0};
};

}  // namespace rehab::components
