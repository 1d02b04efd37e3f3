// DDS-Security of the rig (label security, docs/DEPLOYMENT.md "Secure rig"): keys made with `rehab keys`,
// the real component processes with --secure, and what outsiders get:
//   a secure session (started by `rehab launch --secure`) moves the actuator, the operator's E-stop stops it;
//   a participant without a certificate discovers no endpoint and its writes reach nobody; a valid
//   certificate without the right to publish setpoints cannot move the actuator (nor can another rig's
//   mapper, nor a certificate with another identity's permissions); expired,
//   not-yet-valid and foreign-CA certificates are refused; a recorder without read permission records
//   nothing; and packets captured on the wire (tcpdump in a network namespace of the test's own) carry the
//   joint names and angles in a plain session and none of them in a secure one.
// Domains (harness.hpp): 98 the session, 99 the actuator against intruders, 100 the refused certificates; the
// capture runs in namespaces rr-sec-<pid>-* with only `lo` (domain 7 inside, the UDP-only loopback profile).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "harness.hpp"
#include "model_fixture.hpp"
#include "rehab/bag/bag.hpp"
#include "rehab/components/dds.hpp"
#include "rehab/components/secure_dir.hpp"
#include "rehab_msgs/msg/ActuatorSafetyPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace rehab::components {
namespace {

using namespace dds_test;
using Safety = rehab_msgs::msg::ActuatorSafety;
using SafetyP = rehab_msgs::msg::ActuatorSafetyPubSubType;
using JS = sensor_msgs::msg::JointState;
using JSP = sensor_msgs::msg::JointStatePubSubType;
namespace SC = rehab_msgs::msg::ActuatorSafety_Constants;

const std::string kBin = REHAB_BIN_DIR;
const std::string kIdentities[] = {"sensor_bridge",   "mapper",   "calibration",
                                   "actuator_bridge", "recorder", "operator"};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// One test's directory, children, and `rehab` runs.
class SecureRig {
 public:
  SecureRig(int domain, const std::string& name)
      : domain_(domain),
        dir_(fs::temp_directory_path() / ("rehab_security_" + name + "_" + std::to_string(getpid()))),
        children_((fs::remove_all(dir_), fs::create_directories(dir_), dir_), 150s) {
    load_profiles(std::string(REHAB_COMPONENTS_CONFIG_DIR) + "/qos_profiles.xml");
  }
  ~SecureRig() {
    children_.all().clear();
    if (!::testing::Test::HasFailure()) fs::remove_all(dir_);
  }

  std::string dom() const { return std::to_string(domain_); }
  int domain() const { return domain_; }
  const fs::path& dir() const { return dir_; }
  ChildSet& children() { return children_; }

  // A `rehab` run to its end: exit status and output.
  std::pair<int, std::string> rehab(const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), kBin + "/rehab");
    args.insert(args.begin(), prefix_.begin(), prefix_.end());
    Child c(name, args, dir_ / (name + ".log"));
    const auto rc = c.wait_for_exit(60s);
    return {rc.value_or(-1), c.log()};
  }
  // A key directory with every identity of the table, made with the CLI.
  std::string keys(const std::string& name = "keys", const std::vector<std::string>& init_extra = {}) {
    const std::string k = (dir_ / name).string();
    std::vector<std::string> init = {"keys", "init", k};
    init.insert(init.end(), init_extra.begin(), init_extra.end());
    const auto r = rehab("keys_init_" + name, init);
    EXPECT_EQ(r.first, 0) << r.second;
    for (const std::string& id : kIdentities) {
      const auto i = rehab("keys_issue_" + name + "_" + id, {"keys", "issue", k, id, "--host", "rig-pc"});
      EXPECT_EQ(i.first, 0) << i.second;
    }
    return k;
  }
  fs::path model() { return seven_walk_model(dir_ / "model.yaml"); }
  // Every child and `rehab` run from now on runs with this prefix (ip netns exec NS).
  void run_in(std::vector<std::string> prefix) { prefix_ = std::move(prefix); }
  Child& start(const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), prefix_.begin(), prefix_.end());
    return children_.start(name, args);
  }
  std::vector<std::string> secure(const std::string& keys) const {
    return keys.empty() ? std::vector<std::string>{} : std::vector<std::string>{"--secure", keys};
  }
  Child& actuator(const std::string& keys) {
    std::vector<std::string> a = {kBin + "/rehab-actuator-bridge", "--domain", dom(), "--param",
                                  "soft_start.ramp_in_s=0.5"};
    for (const auto& s : secure(keys)) a.push_back(s);
    return start("actuator_bridge", a);
  }
  Child& mapper(const std::string& keys, const fs::path& model) {
    std::vector<std::string> a = {kBin + "/rehab-mapper", "--domain", dom(), "--model", model.string()};
    for (const auto& s : secure(keys)) a.push_back(s);
    return start("mapper", a);
  }
  Child& sensor(const std::string& keys) {
    std::vector<std::string> a = {
        kBin + "/rehab-sensor-bridge", "--domain", dom(), "--file", bandai(8), "--loop"};
    for (const auto& s : secure(keys)) a.push_back(s);
    return start("sensor_bridge", a);
  }

 private:
  int domain_;
  fs::path dir_;
  ChildSet children_;
  std::vector<std::string> prefix_;
};

// The actuator's safety messages, read with the recorder's identity.
class SafetyWatch {
 public:
  SafetyWatch(int domain, const std::string& keys)
      : participant_(domain, "rehab_loopback", ParticipantSettings::secured(keys, "recorder"),
                     "rehab/security_test"),
        reader_(participant_, topics::kActuatorSafety, [this](Safety&& m) { msgs_.add(std::move(m)); }) {}
  std::vector<Safety> all() { return msgs_.items(); }
  std::size_t size() { return msgs_.size(); }
  // Control periods tracking, in all.
  std::size_t tracking() {
    std::size_t n = 0;
    for (const Safety& m : msgs_.items()) n += m.state() == SC::TRACKING ? 1 : 0;
    return n;
  }
  bool ever_moved() {
    for (const Safety& m : msgs_.items())
      if (m.state() == SC::RAMPING_IN || m.state() == SC::TRACKING) return true;
    return false;
  }

 private:
  Participant participant_;
  Collector<Safety> msgs_;
  Reader<Safety, SafetyP> reader_;
};

JS setpoint(std::uint64_t seq, double hip, double knee) {
  JS m;
  m.header().frame_id("seq=" + std::to_string(seq));
  m.header().stamp().sec(static_cast<std::int32_t>(seq / 100));
  m.header().stamp().nanosec(static_cast<std::uint32_t>((seq % 100) * 10000000));
  m.name({"left_hip_flexion", "left_knee_flexion"});
  m.position({deg_to_wire(hip), deg_to_wire(knee)});
  return m;
}

// Writes 100 Hz setpoints for `seconds`; returns the most readers the writer ever matched.
int write_setpoints(Writer<JS, JSP>& w, double seconds) {
  int most = 0;
  const auto end = SteadyClock::now() +
                   std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(seconds));
  for (std::uint64_t seq = 0; SteadyClock::now() < end; ++seq) {
    JS m = setpoint(seq, 20.0, 30.0);
    (void)w.write(m);
    most = std::max(most, w.matched());
    std::this_thread::sleep_for(10ms);
  }
  return most;
}

// A whole secure session moves the actuator; outsiders without a certificate see and reach nothing; the
// recorder records; an identity without read permission records nothing.
TEST(Security, SecureSessionMovesActuatorOutsidersSeeNothing) {
  SecureRig rig(98, "session");
  const std::string keys = rig.keys();
  const auto check = rig.rehab("keys_check", {"keys", "check", keys});
  ASSERT_EQ(check.first, 0) << check.second;
  const fs::path model = rig.model();
  SafetyWatch watch(rig.domain(), keys);
  // The three components from a launch file, every one made secure by `rehab launch --secure`.
  const fs::path launch = rig.dir() / "session.launch.yaml";
  std::ofstream(launch)
      << "domain: " << rig.dom() << "\nnodes:\n"
      << "  - name: actuator_bridge\n    executable: rehab-actuator-bridge\n"
      << "    args: [--param, soft_start.ramp_in_s=0.5, --param, protective_stop.setpoint_deadline_s=0.09]\n"
      << "  - name: mapper\n    executable: rehab-mapper\n    args: [--model, " << model.string() << "]\n"
      << "  - name: sensor_bridge\n    executable: rehab-sensor-bridge\n    args: [--file, " << bandai(8)
      << ", --loop]\n";
  const auto not_a_dir =
      rig.rehab("launch_bad", {"launch", launch.string(), "--secure", "/nonexistent/keys"});
  EXPECT_EQ(not_a_dir.first, 2) << not_a_dir.second;
  EXPECT_NE(not_a_dir.second.find("/nonexistent/keys is not a directory"), std::string::npos)
      << not_a_dir.second;
  Child& launched = rig.start("launch", {kBin + "/rehab", "launch", launch.string(), "--secure", keys});
  // This test is not about timing (the fault tests are): the bridge's own setpoint deadline is relaxed to
  // 90 ms, and a stop of a busy machine's late setpoint is re-armed (by the operator), at most twice.
  for (int attempt = 0;; ++attempt) {
    const auto stopped = [&] {
      const auto all = watch.all();
      return !all.empty() && all.back().state() == SC::STOPPED;
    };
    ASSERT_TRUE(rig.children().wait_until(
        [&] { return watch.tracking() >= 100 || (stopped() && attempt < 2); }, 60s, "secure tracking"));
    if (watch.tracking() >= 100) break;
    std::printf("[ figures  ] a stop before tracking (%s), re-armed\n", watch.all().back().detail().c_str());
    const auto rearm = rig.rehab("rearm_" + std::to_string(attempt),
                                 {"rearm", "--domain", rig.dom(), "--secure", keys, "--timeout", "10"});
    EXPECT_EQ(rearm.first, 0) << rearm.second;
  }
  for (const char* id : {"actuator_bridge", "mapper", "sensor_bridge"})
    EXPECT_NE(launched.log().find(std::string("secure as ") + id + " (keys " + keys + ")"), std::string::npos)
        << launched.log();
  const auto msgs = watch.all();
  double travel = 0;
  for (std::size_t i = 1; i < msgs.size(); ++i)
    if (msgs[i].command_position().size() == 2 && msgs[i - 1].command_position().size() == 2)
      travel += wire_to_deg(std::abs(msgs[i].command_position()[1] - msgs[i - 1].command_position()[1]));
  EXPECT_GT(travel, 10.0) << "the knee moved with the walk (deg of travel)";
  std::printf("[ figures  ] secure session: %zu safety messages, knee travel %.0f deg\n", msgs.size(),
              travel);

  // Without a certificate: no endpoint matched, nothing read, nothing written reaches anybody.
  {
    Participant plain(rig.domain(), "rehab_loopback", ParticipantSettings{}, "rehab/outsider");
    Collector<JS> arm;
    Reader<JS, JSP> arm_reader(plain, topics::kArmJointStates, [&](JS&& m) { arm.add(std::move(m)); });
    Reader<Safety, SafetyP> safety_reader(plain, topics::kActuatorSafety, [](Safety&&) {});
    Writer<JS, JSP> forged(plain, topics::kLegSetpoints);
    const int matched = write_setpoints(forged, 3.0);
    EXPECT_EQ(matched, 0);
    EXPECT_EQ(arm_reader.matched(), 0);
    EXPECT_EQ(arm.size(), 0u);
    EXPECT_EQ(safety_reader.received(), 0u);
  }
  const auto plain_list =
      rig.rehab("topic_list_plain", {"topic", "list", "--domain", rig.dom(), "--duration", "3"});
  EXPECT_EQ(plain_list.first, 1) << "nothing seen, and said so\n" << plain_list.second;
  EXPECT_EQ(plain_list.second.find("/rehab/"), std::string::npos) << plain_list.second;
  EXPECT_NE(plain_list.second.find("no topics seen"), std::string::npos) << plain_list.second;
  const auto secure_list = rig.rehab(
      "topic_list_secure", {"topic", "list", "--domain", rig.dom(), "--duration", "3", "--secure", keys});
  EXPECT_NE(secure_list.second.find("/rehab/leg/setpoints\n"), std::string::npos) << secure_list.second;

  // The recorder records; an identity without read permission on the arm stream records nothing.
  const fs::path bag = rig.dir() / "bag";
  const auto rec = rig.rehab("record", {"record", "--domain", rig.dom(), "--secure", keys, "-o", bag.string(),
                                        "--count", "100", "--allow-loss", "/rehab/arm/joint_states"});
  ASSERT_EQ(rec.first, 0) << rec.second;
  EXPECT_EQ(bag::BagReader(bag.string()).messages().size(), 100u);
  const fs::path refused_bag = rig.dir() / "refused_bag";
  const auto refused = rig.rehab(
      "record_refused", {"record", "--domain", rig.dom(), "--secure", keys, "--identity", "sensor_bridge",
                         "-o", refused_bag.string(), "--duration", "3", "/rehab/arm/joint_states"});
  EXPECT_EQ(refused.first, 3) << refused.second;
  EXPECT_NE(refused.second.find("DDS-Security refused a reader on 'rt/rehab/arm/joint_states' to identity "
                                "'sensor_bridge'"),
            std::string::npos)
      << refused.second;
  EXPECT_FALSE(fs::exists(refused_bag));

  // The operator's E-stop reaches the actuator (and is confirmed on its safety topic).
  const auto estop =
      rig.rehab("estop", {"estop", "--domain", rig.dom(), "--secure", keys, "--timeout", "10"});
  EXPECT_EQ(estop.first, 0) << estop.second;
  EXPECT_NE(estop.second.find("E-stop latched"), std::string::npos) << estop.second;
  EXPECT_TRUE(watch.all().back().estop_latched());
  for (auto& c : rig.children().all()) c->signal(SIGINT);
  for (auto& c : rig.children().all()) EXPECT_EQ(c->wait_for_exit(10s), 0) << c->name() << "\n" << c->log();
}

// The actuator bridge alone, setpoints from intruders: a valid certificate without the right (its writer is
// refused), a certificate with another identity's permissions (refused), another rig's mapper (never
// matched). Then, so that this test can fail, the rig's own mapper identity moves it.
TEST(Security, NoSetpointPermissionCannotMoveActuator) {
  SecureRig rig(99, "intruders");
  const std::string keys = rig.keys();
  SafetyWatch watch(rig.domain(), keys);
  rig.actuator(keys);
  ASSERT_TRUE(
      rig.children().wait_until([&] { return watch.size() > 0; }, 30s, "the actuator's safety state"));

  {
    Participant op(rig.domain(), "rehab_loopback", ParticipantSettings::secured(keys, "operator"),
                   "rehab/operator_intruder");
    try {
      Writer<JS, JSP> w(op, topics::kLegSetpoints);
      ADD_FAILURE() << "the operator identity got a setpoint writer";
    } catch (const DdsError& e) {
      EXPECT_NE(
          std::string(e.what()).find("refused a writer on 'rt/rehab/leg/setpoints' to identity 'operator'"),
          std::string::npos)
          << e.what();
    }
  }
  // The operator's certificate and key with the mapper's (validly signed) permissions.
  const std::string stolen = (rig.dir() / "stolen").string();
  fs::copy(keys, stolen, fs::copy_options::recursive);
  fs::copy_file(secure_files(keys, "mapper").permissions, secure_files(stolen, "operator").permissions,
                fs::copy_options::overwrite_existing);
  EXPECT_THROW(Participant(rig.domain(), "rehab_loopback", ParticipantSettings::secured(stolen, "operator"),
                           "rehab/stolen"),
               DdsError);

  // Another rig's mapper: valid in its own rig, a stranger here.
  const std::string other = rig.keys("other_rig", {"--name", "other-rig"});
  {
    Participant foreign(rig.domain(), "rehab_loopback", ParticipantSettings::secured(other, "mapper"),
                        "rehab/foreign_mapper");
    Writer<JS, JSP> w(foreign, topics::kLegSetpoints);
    EXPECT_EQ(write_setpoints(w, 3.0), 0);
  }
  EXPECT_FALSE(watch.ever_moved()) << "an intruder moved the actuator";
  for (const Safety& m : watch.all()) EXPECT_EQ(m.state(), SC::HOLDING) << m.state_name();

  // The control: the same setpoints with the rig's mapper identity move it.
  {
    Participant mapper(rig.domain(), "rehab_loopback", ParticipantSettings::secured(keys, "mapper"),
                       "rehab/test_mapper");
    Writer<JS, JSP> w(mapper, topics::kLegSetpoints);
    ASSERT_TRUE(
        rig.children().wait_until([&] { return w.matched() > 0; }, 20s, "the mapper identity matched"));
    EXPECT_GT(write_setpoints(w, 3.0), 0);
  }
  EXPECT_TRUE(watch.ever_moved()) << "the rig's own mapper identity did not move the actuator";
}

// Expired, not-yet-valid and foreign-CA certificates: the component refuses to start (exit 3, the reason and
// what to run), and `rehab keys check` names the file. A missing identity: exit 2 naming the file.
TEST(Security, BadCertificatesRefused) {
  SecureRig rig(100, "refused");
  const std::string keys = rig.keys();
  const fs::path model = rig.model();
  struct Case {
    std::string name;
    std::vector<std::string> issue;
    std::string check_says;
  };
  const std::string other = rig.keys("other_rig", {"--name", "other-rig"});
  const std::vector<Case> cases = {
      {"expired", {"--not-before", "2020-01-01", "--not-after", "2021-01-01"}, "certificate has expired"},
      {"not_yet_valid",
       {"--not-before", "2099-01-01", "--not-after", "2100-01-01"},
       "certificate is not yet valid"},
      {"foreign_ca", {}, "not issued by this rig's identity CA"},
  };
  for (const Case& c : cases) {
    const std::string k = (rig.dir() / c.name).string();
    fs::copy(keys, k, fs::copy_options::recursive);
    if (c.name == "foreign_ca") {
      fs::remove_all(identity_dir(k, "mapper"));
      fs::copy(identity_dir(other, "mapper"), identity_dir(k, "mapper"));
    } else {
      std::vector<std::string> args = {"keys", "issue", k, "mapper", "--force"};
      args.insert(args.end(), c.issue.begin(), c.issue.end());
      const auto r = rig.rehab("issue_" + c.name, args);
      ASSERT_EQ(r.first, 0) << r.second;
    }
    Child& m = rig.mapper(k, model);
    const auto rc = m.wait_for_exit(30s);
    EXPECT_EQ(rc, 3) << c.name << "\n" << m.log();
    EXPECT_NE(m.log().find("DDS-Security refused the participant 'rehab/mapper'"), std::string::npos)
        << c.name << "\n"
        << m.log();
    EXPECT_NE(m.log().find("rehab keys check " + k), std::string::npos) << m.log();
    rig.children().forget_last();
    const auto check = rig.rehab("check_" + c.name, {"keys", "check", k});
    EXPECT_EQ(check.first, 1) << check.second;
    EXPECT_NE(check.second.find(secure_files(k, "mapper").certificate + ": refused: "), std::string::npos)
        << check.second;
    EXPECT_NE(check.second.find(c.check_says), std::string::npos) << check.second;
  }
  const std::string missing = (rig.dir() / "missing").string();
  fs::copy(keys, missing, fs::copy_options::recursive);
  fs::remove_all(identity_dir(missing, "mapper"));
  Child& m = rig.mapper(missing, model);
  EXPECT_EQ(m.wait_for_exit(30s), 2) << m.log();
  EXPECT_NE(m.log().find("the identity certificate " + secure_files(missing, "mapper").certificate +
                         " cannot be read"),
            std::string::npos)
      << m.log();
  rig.children().forget_last();
}

// A network namespace with only `lo` up, deleted when this goes (also when the test fails); stale ones of
// an aborted run (prefix rr-sec-) are deleted first.
class Netns final {
 public:
  explicit Netns(const std::string& name) : name_(name) {
    (void)std::system(
        "for n in $(ip netns list | awk '{print $1}' | grep '^rr-sec-'); do ip netns del $n; done");
    if (std::system(("ip netns add " + name_).c_str()) != 0)
      throw std::runtime_error("ip netns add " + name_);
    if (std::system(("ip netns exec " + name_ + " ip link set lo up").c_str()) != 0)
      throw std::runtime_error("lo up in " + name_);
  }
  ~Netns() { (void)std::system(("ip netns del " + name_).c_str()); }
  Netns(const Netns&) = delete;
  Netns& operator=(const Netns&) = delete;
  std::vector<std::string> exec() const { return {"/usr/sbin/ip", "netns", "exec", name_}; }

 private:
  std::string name_;
};

struct Capture {
  std::string packets;                            // the pcap file's bytes
  std::vector<std::vector<std::uint8_t>> angles;  // each recorded arm sample's two positions (CDR bytes)
};

// Sensor bridge, mapper and actuator bridge (plain, or secure with `keys`) in a namespace of their own,
// tcpdump on its `lo`, and `rehab record` of 200 arm samples there.
Capture capture(SecureRig& rig, const std::string& keys, const fs::path& model) {
  Capture out;
  Netns ns("rr-sec-" + std::to_string(getpid()) + (keys.empty() ? "-plain" : "-secure"));
  rig.run_in(ns.exec());
  const fs::path pcap = rig.dir() / "lo.pcap";
  Child& dump = rig.start("tcpdump", {"/usr/bin/tcpdump", "-i", "lo", "-n", "-U", "-B", "32768", "-Z", "root",
                                      "-w", pcap.string(), "udp"});
  if (!rig.children().wait_until([&] { return dump.log().find("listening on") != std::string::npos; }, 20s,
                                 "tcpdump"))
    return out;
  rig.actuator(keys);
  rig.mapper(keys, model);
  rig.sensor(keys);
  const fs::path bag = rig.dir() / "bag";
  std::vector<std::string> rec = {"record", "--domain",     rig.dom(),
                                  "-o",     bag.string(),   "--count",
                                  "200",    "--allow-loss", "/rehab/arm/joint_states"};
  for (const auto& s : rig.secure(keys)) rec.push_back(s);
  const auto r = rig.rehab("record", rec);
  EXPECT_EQ(r.first, 0) << r.second << rig.children().logs();
  for (auto& c : rig.children().all()) c->signal(SIGINT);
  for (auto& c : rig.children().all()) EXPECT_EQ(c->wait_for_exit(10s), 0) << c->name() << "\n" << c->log();
  if (r.first != 0) return out;
  out.packets = slurp(pcap);
  for (const bag::Message& m : bag::BagReader(bag.string()).messages()) {
    // JointState CDR ends with position (2 doubles), then the empty velocity and effort sequences (2 x 4 B).
    EXPECT_GE(m.data.size(), 24u);
    if (m.data.size() >= 24) out.angles.emplace_back(m.data.end() - 24, m.data.end() - 8);
  }
  return out;
}

std::size_t angles_found(const Capture& c) {
  std::size_t n = 0;
  for (const auto& a : c.angles)
    n += c.packets.find(std::string(a.begin(), a.end())) != std::string::npos ? 1 : 0;
  return n;
}

// On the wire: a plain session shows the joint names, topic names and the arm's angles; a secure one none.
TEST(Security, CapturedPacketsCarryNoPlaintext) {
  if (geteuid() != 0 || !fs::exists("/usr/bin/tcpdump") || !fs::exists("/usr/sbin/ip"))
    GTEST_SKIP() << "needs root (network namespaces), tcpdump and ip (tools/rig installs them)";
  SecureRig plain_rig(7, "capture_plain");
  const fs::path model = plain_rig.model();
  const Capture plain = capture(plain_rig, "", model);
  ASSERT_FALSE(HasFailure());
  SecureRig secure_rig(7, "capture_secure");
  const Capture secure = capture(secure_rig, secure_rig.keys(), model);
  ASSERT_FALSE(HasFailure());
  ASSERT_EQ(plain.angles.size(), 200u);
  ASSERT_EQ(secure.angles.size(), 200u);
  // The comparison can fail: in the plain capture every marker is there.
  for (const char* text : {"shoulder_flexion", "knee_flexion", "rt/rehab/arm/joint_states"})
    EXPECT_NE(plain.packets.find(text), std::string::npos) << text << " not in the plain capture";
  // tcpdump may drop packets when the machine is busy (kernel buffer): half of them is proof enough.
  EXPECT_GE(angles_found(plain), 100u) << "the plain capture holds the recorded angles";
  for (const char* text : {"shoulder_flexion", "knee_flexion", "hip_flexion"})
    EXPECT_EQ(secure.packets.find(text), std::string::npos) << text << " in the secure capture";
  // Topic names travel in the clear only inside the signed permissions documents of the authentication
  // handshake (DDS-Security sends them as they are): never in discovery or data.
  std::size_t topic_names = 0;
  for (std::size_t at = secure.packets.find("rt/rehab/"); at != std::string::npos;
       at = secure.packets.find("rt/rehab/", at + 1), ++topic_names)
    EXPECT_TRUE(at >= 7 && secure.packets.compare(at - 7, 7, "<topic>") == 0)
        << "a topic name outside a permissions document at byte " << at << " of the secure capture";
  EXPECT_GT(topic_names, 0u) << "the handshakes were captured";
  EXPECT_EQ(angles_found(secure), 0u) << "recorded angles in the secure capture";
  EXPECT_GT(secure.packets.size(), 100000u) << "the secure session's traffic was captured";
  std::printf("[ figures  ] capture: plain %zu B with %zu/200 arm samples' angles, secure %zu B with %zu\n",
              plain.packets.size(), angles_found(plain), secure.packets.size(), angles_found(secure));
}

}  // namespace
}  // namespace rehab::components

// Under LeakSanitizer (`tools/rig test --sanitize`): full stacks on every allocation in this binary, so that
// the suppression of Fast DDS's PKI-DH leaks (tools/sanitizer/lsan.supp) also matches what OpenSSL, which has
// no frame pointers, allocated for it. Never called in an ordinary build.
extern "C" const char* __lsan_default_options();
extern "C" const char* __lsan_default_options() { return "fast_unwind_on_malloc=0"; }
