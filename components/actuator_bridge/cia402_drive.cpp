#include "cia402_drive.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <future>
#include <iostream>
#include <thread>

#include "rehab/canopen/canopen_frames.hpp"
#include "rehab/canopen/transport_spec.hpp"
#include "rehab/core/error.hpp"

namespace rehab::components {
namespace {

using cia402::DriveState;

// The start-up and release loops' periods on absolute deadlines (a relative sleep after each step would
// stretch every period by the step and the oversleep).
class PeriodSchedule final {
 public:
  explicit PeriodSchedule(double period_s)
      : period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(period_s))),
        next_(std::chrono::steady_clock::now()) {}
  void sleep_to_next() {
    next_ += period_;
    const auto now = std::chrono::steady_clock::now();
    if (next_ < now) next_ = now;  // late: the next period from now, no burst
    std::this_thread::sleep_until(next_);
  }

 private:
  std::chrono::steady_clock::duration period_;
  std::chrono::steady_clock::time_point next_;
};
using cia402::MasterFault;

std::string hex(std::uint32_t v, int digits) {
  static const char* kDigits = "0123456789ABCDEF";
  std::string s = "0x";
  for (int i = digits - 1; i >= 0; --i) s += kDigits[(v >> (4 * i)) & 0xF];
  return s;
}

std::string joint_label(std::size_t joint, std::uint8_t node) {
  return std::string(safety::kJointNames[joint]) + " drive (node " + std::to_string(node) + ")";
}

std::vector<std::uint8_t> le_bytes(std::uint32_t v, std::size_t n) {
  std::vector<std::uint8_t> b(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
  return b;
}

}  // namespace

CanBus::CanBus(const std::string& interface_spec, const std::string& trace_path) {
  try {
    inner_ = can::open_transport(can::parse_transport_spec(interface_spec));
  } catch (const InputError& e) {
    throw InputError(std::string("parameter can.interface: ") + e.what());
  }
  if (trace_path.empty()) return;
  try {
    writer_ = std::make_unique<can::CanTraceWriter>(trace_path, can::trace_format_of(trace_path));
  } catch (const InputError& e) {
    throw InputError(std::string("parameter can.trace: ") + e.what());
  }
  traced_ = std::make_unique<can::TracingTransport>(*inner_, *writer_);
}

void check_cia402_drive_options(const Cia402DriveOptions& o) {
  require(std::isfinite(o.boot_timeout_s) && o.boot_timeout_s > 0, "cia402: boot_timeout_s must be > 0");
  require(std::isfinite(o.master_heartbeat_period_s) && o.master_heartbeat_period_s > 0,
          "cia402: master heartbeat period must be > 0");
  require(o.drive_heartbeat_ms > 0, "cia402: drive heartbeat (0x1017) must be > 0 ms");
  require(
      std::isfinite(o.drive_heartbeat_timeout_s) && o.drive_heartbeat_timeout_s > o.drive_heartbeat_ms * 1e-3,
      "cia402: the drive heartbeat timeout must be longer than the drive heartbeat (0x1017)");
  require(o.master_heartbeat_timeout_ms == 0 ||
              o.master_heartbeat_timeout_ms * 1e-3 > o.master_heartbeat_period_s,
          "cia402: the drives' consumer time for the bridge (0x1016) must be longer than its heartbeat");
  require(std::isfinite(o.sdo_timeout_s) && o.sdo_timeout_s > 0, "cia402: sdo_timeout_s must be > 0");
  require(o.tpdo_timeout_periods >= 0 && o.tpdo_timeout_periods <= 1000,
          "cia402.tpdo_timeout_periods: " + std::to_string(o.tpdo_timeout_periods) +
              " is outside 0..1000 (0: off)");
}

Cia402Drive::Cia402Drive(const safety::JointLimitSet& limits, const cia402::DriveSet& drives,
                         can::CanTransport& bus, Cia402DriveOptions options)
    : limits_(limits),
      drives_(drives),
      options_((check_cia402_drive_options(options), std::move(options))),
      bus_(bus),
      master_(bus, canopen::CanopenMaster::Config{127, options_.master_heartbeat_period_s,
                                                  options_.sdo_timeout_s}),
      profiles_{cia402::MasterProfile(drives.master), cia402::MasterProfile(drives.master)} {
  safety::check_joint_limits(limits_, "cia402 backend");
  for (std::size_t j = 0; j < kActuatedJoints; ++j)
    (void)cia402::software_position_limits(drives_.joints[j], limits_[j]);
  fault_.reserve(512);
}

Cia402Drive::~Cia402Drive() { stop_sync_thread(); }

double Cia402Drive::now() const {
  if (options_.now_s) return options_.now_s();
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void Cia402Drive::configure_joint(std::size_t j) {
  const cia402::JointDrive& d = drives_.joints[j];
  const std::uint8_t node = d.node_id;
  const std::string who = joint_label(j, node);
  auto log = [&](const std::string& line) {
    if (options_.log)
      options_.log(line);
    else
      std::cerr << "rehab-actuator-bridge: " << line << "\n";
  };
  try {
    master_.reset_and_wait_boot(node, options_.boot_timeout_s);
    identities_[j] = master_.read_identity(node);
    const canopen::DeviceIdentity& id = identities_[j];
    log(who + ": '" + id.name + "', device type " + hex(id.device_type, 8) + ", vendor " +
        hex(id.vendor_id, 8) + ", product " + hex(id.product_code, 8) + ", revision " + hex(id.revision, 8) +
        ", serial " + std::to_string(id.serial));
    // Cyclic synchronous position, confirmed by the drive's mode display.
    master_.write_checked(node, 0x6060, 0,
                          {static_cast<std::uint8_t>(cia402::kModeCyclicSynchronousPosition)});
    const std::vector<std::uint8_t> display = master_.read(0x6061, 0, node);
    if (display.size() != 1 || static_cast<std::int8_t>(display[0]) != cia402::kModeCyclicSynchronousPosition)
      throw InputError(
          "0x6061 (modes of operation display) is " +
          (display.empty() ? std::string("empty") : std::to_string(static_cast<std::int8_t>(display[0]))) +
          " after 0x6060 = 8: the drive does not run cyclic synchronous position");
    // 0x60C2 interpolation time period: value (ms) and index -3 (10^-3 s): the SYNC period.
    master_.write_u8(node, 0x60C2, 1, drives_.interpolation_period_ms);
    master_.write_checked(node, 0x60C2, 2, {static_cast<std::uint8_t>(static_cast<std::int8_t>(-3))});
    const auto [lo, hi] = cia402::software_position_limits(d, limits_[j]);
    master_.write_checked(node, 0x607D, 1, le_bytes(static_cast<std::uint32_t>(lo), 4));
    master_.write_checked(node, 0x607D, 2, le_bytes(static_cast<std::uint32_t>(hi), 4));
    master_.write_u32(node, 0x6065, 0, d.following_error_window_counts);
    master_.write_u16(node, 0x6066, 0, d.following_error_timeout_ms);
    master_.write_checked(node, 0x605A, 0, le_bytes(static_cast<std::uint16_t>(d.quick_stop_option), 2));
    master_.write_checked(node, 0x6007, 0,
                          le_bytes(static_cast<std::uint16_t>(d.abort_connection_option), 2));
    master_.write_u16(node, 0x6072, 0, d.max_torque_permille);
    canopen::DriveSetup setup = canopen::reference_drive_setup(node);
    setup.drive_heartbeat_ms = options_.drive_heartbeat_ms;
    // 0x1016 is written in start() once every drive is configured: a drive watching the bridge's heartbeat
    // while the next drive is configured (no heartbeat sent meanwhile) would take the bridge for gone.
    setup.master_heartbeat_timeout_ms = 0;
    setup.heartbeat_timeout_s = options_.drive_heartbeat_timeout_s;
    master_.configure(setup);
  } catch (const InputError& e) {
    throw InputError(who + ": " + e.what());
  }
}

void Cia402Drive::start() {
  for (std::size_t j = 0; j < kActuatedJoints; ++j) configure_joint(j);
  // The drives' consumer of the bridge's heartbeat (0x1016:1, node 127), each followed at once by a
  // heartbeat; from here on step() sends it every master_heartbeat_period_s.
  if (options_.master_heartbeat_timeout_ms > 0)
    for (std::size_t j = 0; j < kActuatedJoints; ++j) {
      const std::uint8_t node = drives_.joints[j].node_id;
      try {
        master_.write_u32(node, 0x1016, 1, (std::uint32_t{127} << 16) | options_.master_heartbeat_timeout_ms);
      } catch (const InputError& e) {
        throw InputError(joint_label(j, node) + ": " + e.what());
      }
      (void)master_.heartbeat(now());
    }
  for (std::size_t j = 0; j < kActuatedJoints; ++j)
    master_.nmt(canopen::NmtCommand::kStart, drives_.joints[j].node_id);
  started_ = true;
  // The first TPDOs: the measured posture (the drives disabled: controlword 0, target ignored).
  const double deadline = now() + options_.boot_timeout_s;
  PeriodSchedule schedule(drives_.interpolation_period_ms * 1e-3);
  while (io_[0].tpdos == 0 || io_[1].tpdos == 0) {
    step(drives_.interpolation_period_ms * 1e-3);
    if (now() > deadline)
      throw InputError(
          joint_label(io_[0].tpdos == 0 ? 0 : 1, drives_.joints[io_[0].tpdos == 0 ? 0 : 1].node_id) +
          ": no TPDO1 (statusword, position actual) within " + std::to_string(options_.boot_timeout_s) +
          " s of NMT start");
    schedule.sleep_to_next();
  }
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    command_deg_[j] = measured_[j].position_deg;
    command_deg_s_[j] = 0.0;
  }
}

bool Cia402Drive::await_enabled(double timeout_s, double dt_s) {
  const safety::SafetyState before = safety_;
  safety_ = safety::SafetyState::kHolding;
  const double deadline = now() + timeout_s;
  bool enabled = false;
  PeriodSchedule schedule(dt_s);
  while (!enabled && now() <= deadline) {
    for (std::size_t j = 0; j < kActuatedJoints; ++j) command_deg_[j] = measured_[j].position_deg;
    command_deg_s_ = {0.0, 0.0};
    step(dt_s);
    enabled = io_[0].state == DriveState::kOperationEnabled && io_[1].state == DriveState::kOperationEnabled;
    if (!fault_.empty() && !reset_requested_) break;
    if (!enabled) schedule.sleep_to_next();
  }
  if (!enabled) safety_ = before;
  return enabled;
}

void Cia402Drive::release(int periods, double dt_s) {
  stop_sync_thread();  // step() sends the last RPDOs and SYNCs itself, in order
  if (!started_) return;
  safety_ = safety::SafetyState::kInactive;
  PeriodSchedule schedule(dt_s);
  for (int k = 0; k < periods; ++k) {
    step(dt_s);
    schedule.sleep_to_next();
  }
  try {
    for (std::size_t j = 0; j < kActuatedJoints; ++j)
      master_.nmt(canopen::NmtCommand::kResetCommunication, drives_.joints[j].node_id);
  } catch (const InputError&) {
    // The bus is gone: the drives' own heartbeat consumer reacts (0x6007).
  }
  started_ = false;
}

void Cia402Drive::command(const safety::LimitedCommand& command, DriveFlags) {
  // The envelope's command is the only motion: hold and stop are in it (and in set_safety's state).
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    command_deg_[j] = command.motion()[j].position_deg;
    command_deg_s_[j] = command.motion()[j].velocity_deg_s;
  }
}

void Cia402Drive::take_tpdos(std::size_t j) {
  const cia402::JointDrive& d = drives_.joints[j];
  Cia402JointIo& io = io_[j];
  if (const canopen::TpdoSample* s1 = master_.tpdo(d.node_id, 1); s1 && s1->count > 0) {
    io.statusword = static_cast<std::uint16_t>(s1->values[0]);
    io.position_counts = canopen::sign_extend(s1->values[1], 32);
    io.tpdos = s1->count;
    measured_[j].position_deg = cia402::counts_to_degrees(d.units, io.position_counts);
  }
  if (const canopen::TpdoSample* s2 = master_.tpdo(d.node_id, 2); s2 && s2->count > 0) {
    io.velocity_counts_s = canopen::sign_extend(s2->values[0], 32);
    io.torque_permille = static_cast<std::int16_t>(canopen::sign_extend(s2->values[1], 16));
    measured_[j].velocity_deg_s =
        cia402::counts_to_radians_per_second(d.units, io.velocity_counts_s) * 180.0 / M_PI;
    measured_[j].torque_nm = cia402::permille_to_joint_nm(d.units, io.torque_permille);
  }
}

void Cia402Drive::take_inputs(double t) {
  master_.poll(t);
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    take_tpdos(j);
    // The watchdog counts from the first TPDO1 on (none is due before the drive is started and mapped).
    if (options_.tpdo_timeout_periods > 0 && io_[j].tpdos > 0) {
      tpdo_missed_[j] = io_[j].tpdos == tpdos_seen_[j] ? tpdo_missed_[j] + 1 : 0;
      tpdo_lost_[j] = tpdo_missed_[j] >= options_.tpdo_timeout_periods;
    }
    tpdos_seen_[j] = io_[j].tpdos;
  }
}

void Cia402Drive::refresh() {
  if (!started_) return;
  take_inputs(now());
  inputs_taken_ = true;
  update_fault(bus_status_);
}

void Cia402Drive::step(double) {
  if (!started_) return;
  const double t = now();
  if (!inputs_taken_) take_inputs(t);
  inputs_taken_ = false;
  const cia402::Wanted base = cia402::wanted_for(safety_, false);
  bool any_in_fault = false;
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    Cia402JointIo& io = io_[j];
    const DriveState shown = cia402::decode_state(io.statusword);
    const bool in_fault = shown == DriveState::kFault || shown == DriveState::kFaultReactionActive;
    any_in_fault = any_in_fault || in_fault;
    // Only a rearm's request resets a drive in Fault; the others keep what the safety state wants.
    const cia402::Wanted wanted = reset_requested_ && in_fault ? cia402::Wanted::kFaultReset : base;
    const cia402::MasterOutput out = profiles_[j].step(io.statusword, wanted);
    io.state = out.state;
    io.master_fault = out.fault;
    io.controlword = out.controlword;
    // An EMCY with an error names the fault until a rearm's reset has brought the drive out of Fault.
    if (reset_requested_ && !in_fault) emcy_latched_[j] = false;
    // The target: the envelope's command while the drive follows it, else where the joint is (a drive
    // enabled later starts from its own position, never from an old target).
    const cia402::JointDrive& d = drives_.joints[j];
    bool out_of_range = false;
    if (io.state == DriveState::kOperationEnabled && base == cia402::Wanted::kEnabled) {
      const std::optional<std::int32_t> c = cia402::degrees_to_counts(d.units, command_deg_[j]);
      const std::optional<std::int32_t> v =
          cia402::radians_per_second_to_counts(d.units, command_deg_s_[j] * M_PI / 180.0);
      out_of_range = !c || !v;
      io.target_counts = c ? *c : io.position_counts;
      io.velocity_offset_counts_s = v ? *v : 0;
    } else {
      io.target_counts = io.position_counts;
      io.velocity_offset_counts_s = 0;
      // Until the bridge commands again, the command is where the joint is: a drive enabled later holds
      // there, never at an old command.
      command_deg_[j] = measured_[j].position_deg;
      command_deg_s_[j] = 0.0;
    }
    const std::uint32_t rpdo1[2] = {io.controlword, static_cast<std::uint32_t>(io.target_counts)};
    const std::uint32_t rpdo2[1] = {static_cast<std::uint32_t>(io.velocity_offset_counts_s)};
    (void)master_.set_rpdo(d.node_id, 1, rpdo1);
    (void)master_.set_rpdo(d.node_id, 2, rpdo2);
    keys_[j].target_out_of_range = out_of_range;
  }
  if (reset_requested_ && !any_in_fault) reset_requested_ = false;  // every drive is out of Fault
  can::Status s;
  if (sync_thread_running()) {
    // The SYNC thread sends these RPDOs, then the SYNC, at its next deadline; the heartbeat stays here, so
    // a stalled control loop is a silent bridge to the drives (0x1016).
    hand_over_rpdos();
    const std::uint64_t thread_status = sync_status_.load();
    s = can::Status{static_cast<can::StatusCode>(thread_status >> 32),
                    static_cast<int>(thread_status & 0xFFFFFFFFu)};
    const can::Status h = master_.heartbeat(t);
    if (s.ok()) s = h;
  } else {
    s = master_.cycle(t);
    last_step_sync_ = std::chrono::steady_clock::now();
  }
  if (!s.ok()) last_bus_error_ = s;
  update_fault(s.code);
}

void Cia402Drive::hand_over_rpdos() {
  std::lock_guard<std::mutex> lock(handover_mutex_);
  handover_.count = 0;
  for (std::size_t j = 0; j < kActuatedJoints; ++j)
    for (int n = 1; n <= 4; ++n)
      if (const can::CanFrame* f = master_.rpdo_frame(drives_.joints[j].node_id, n))
        handover_.frames[handover_.count++] = *f;
  handover_.fresh = true;
}

void Cia402Drive::start_sync_thread(std::chrono::steady_clock::time_point first_sync, double period_s,
                                    int fifo_priority) {
  require(started_, "cia402: the SYNC thread starts after start()");
  require(!sync_thread_running(), "cia402: the SYNC thread is already running");
  require(std::isfinite(period_s) && period_s > 0, "cia402: the SYNC period must be > 0");
  require(fifo_priority >= 0 && fifo_priority <= 99,
          "cia402.sync_priority: " + std::to_string(fifo_priority) + " is outside 0..99 (0: no SCHED_FIFO)");
  const auto period =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(period_s));
  hand_over_rpdos();  // what the last step() packed: the first SYNC has RPDOs before it
  sync_stop_ = false;
  sync_status_ = 0;
  std::promise<std::string> scheduled;
  std::future<std::string> report = scheduled.get_future();
  sync_thread_ = std::thread([this, first_sync, period, fifo_priority, &scheduled] {
    std::string how = "normal scheduling (cia402.sync_priority 0)";
    if (fifo_priority > 0) {
      sched_param p{};
      p.sched_priority = fifo_priority;
      const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
      how = rc == 0 ? "SCHED_FIFO priority " + std::to_string(fifo_priority)
                    : "SCHED_FIFO priority " + std::to_string(fifo_priority) + " not permitted (" +
                          std::strerror(rc) +
                          "): normal scheduling, so the SYNC period follows the machine's load (grant "
                          "CAP_SYS_NICE or an RLIMIT_RTPRIO, docs/DRIVES.md)";
    }
    // The kernel's default timer slack (50 us) would be added to every wake-up.
    (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    scheduled.set_value(how);
    sync_loop(first_sync, period);
  });
  sync_report_ = report.get();
}

void Cia402Drive::stop_sync_thread() {
  if (!sync_thread_.joinable()) return;
  sync_stop_ = true;
  sync_thread_.join();
}

void Cia402Drive::sync_loop(std::chrono::steady_clock::time_point first, std::chrono::nanoseconds period) {
  using std::chrono::nanoseconds;
  using std::chrono::steady_clock;
  // steady_clock is CLOCK_MONOTONIC (libstdc++ on Linux): its epoch is the timespec's.
  auto to_timespec = [](steady_clock::time_point t) {
    const auto ns = std::chrono::duration_cast<nanoseconds>(t.time_since_epoch()).count();
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(ns / 1000000000);
    ts.tv_nsec = static_cast<long>(ns % 1000000000);
    return ts;
  };
  const can::CanFrame sync = canopen::sync_frame();
  Handover mine;                         // the last RPDOs taken: resent while step() packs none
  int stale = kMaxStaleSyncPeriods + 1;  // nothing sent until a hand-over came
  steady_clock::time_point deadline = first;
  while (!sync_stop_.load()) {
    const timespec ts = to_timespec(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    if (sync_stop_.load()) break;
    {
      std::unique_lock<std::mutex> lock(handover_mutex_, std::try_to_lock);
      if (lock.owns_lock() && handover_.fresh) {
        mine = handover_;
        handover_.fresh = false;
        stale = 0;
      } else {
        ++stale;
      }
    }
    if (stale <= kMaxStaleSyncPeriods) {
      if (stale > 0) stale_periods_.fetch_add(1);
      can::Status first_error;
      for (std::size_t k = 0; k < mine.count; ++k) {
        const can::Status s = bus_.send(mine.frames[k]);
        if (!s.ok() && first_error.ok()) first_error = s;
      }
      const can::Status s = bus_.send(sync);
      if (s.ok()) thread_syncs_.fetch_add(1);
      if (!s.ok() && first_error.ok()) first_error = s;
      sync_status_ = (std::uint64_t{static_cast<std::uint8_t>(first_error.code)} << 32) |
                     static_cast<std::uint32_t>(first_error.sys_errno);
    } else {
      withheld_periods_.fetch_add(1);
    }
    // The next deadline on the grid; one already past by more than a period is skipped (no burst of SYNCs).
    deadline += period;
    const steady_clock::time_point now = steady_clock::now();
    if (now - deadline > period) {
      const auto behind = (now - deadline) / period;
      deadline += behind * period;
      sync_overruns_.fetch_add(static_cast<std::uint64_t>(behind));
    }
  }
}

void Cia402Drive::update_fault(can::StatusCode bus_status) {
  bool changed = bus_status != bus_status_;
  bus_status_ = bus_status;
  std::array<FaultKey, kActuatedJoints> keys{};
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    const canopen::NodeStatus& n = master_.node_status(drives_.joints[j].node_id);
    if (n.emcys != keys_[j].emcys && n.last_emcy.error_code != 0) emcy_latched_[j] = true;
    keys[j].heartbeat_lost = n.heartbeat_lost;
    keys[j].master_fault = io_[j].master_fault;
    keys[j].emcys = n.emcys;
    keys[j].emcy_latched = emcy_latched_[j];
    keys[j].target_out_of_range = keys_[j].target_out_of_range;
    keys[j].tpdo_lost = tpdo_lost_[j];
    changed = changed || !(keys[j] == keys_[j]);
  }
  keys_ = keys;
  if (!changed) return;
  // Rebuilt only when a cause changed (allocates then, not every period).
  fault_.clear();
  auto add = [&](const std::string& part) {
    if (!fault_.empty()) fault_ += "; ";
    fault_ += part;
  };
  for (std::size_t j = 0; j < kActuatedJoints; ++j) {
    const std::uint8_t node = drives_.joints[j].node_id;
    const canopen::NodeStatus& n = master_.node_status(node);
    const std::string who = joint_label(j, node);
    const FaultKey& k = keys_[j];
    if (k.heartbeat_lost)
      add(who + ": heartbeat lost (silent for more than " +
          std::to_string(std::lround(options_.drive_heartbeat_timeout_s * 1e3)) + " ms)");
    if (k.master_fault != MasterFault::kNone || k.emcy_latched) {
      std::string part =
          who + ": " +
          std::string(cia402::to_string(k.master_fault == MasterFault::kNone ? MasterFault::kDriveFault
                                                                             : k.master_fault));
      if (k.emcy_latched) part += ", " + canopen::describe(n.last_emcy);
      add(part);
    }
    if (k.target_out_of_range) add(who + ": the command leaves the drive's 32-bit count range");
    if (k.tpdo_lost)
      add(who + ": silent: no TPDO1 for " + std::to_string(options_.tpdo_timeout_periods) +
          " periods (cia402.tpdo_timeout_periods)");
  }
  if (bus_status_ != can::StatusCode::kOk) add("CAN: " + can::describe(last_bus_error_));
}

}  // namespace rehab::components
