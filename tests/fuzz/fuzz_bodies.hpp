// The bodies of the libFuzzer targets of every parser (docs/RELIABILITY.md), shared by the fuzz targets
// (fuzz_main.cpp, clang, `tools/rig fuzz`) and the regression test that runs every committed finding and
// seed through them (fuzz_regression_test.cpp, any compiler, `tools/rig test`).
//
//   const std::string problem = rehab::fuzz::find_body("bvh")->run(bytes);   // "" when the invariants hold
//
// The invariants, for any bytes: the parser returns or throws rehab::InputError whose message starts with
// the name it was given for the input (never another exception; crashes, hangs and sanitizer reports are the
// fuzzer's to catch); what parses and has a writer re-encodes to something that parses to the same.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace rehab::fuzz {

struct FuzzBody {
  const char* name;  // the target is rehab_fuzz_<name>
  std::string (*run)(std::string_view bytes);
};

// Every fuzz body, in a fixed order.
const std::vector<FuzzBody>& fuzz_bodies();
// nullptr when there is none of that name.
const FuzzBody* find_body(std::string_view name);

// Per-target bodies (trial_fuzz.cpp, config_fuzz.cpp, bag_fuzz.cpp).
std::string fuzz_c3d(std::string_view bytes);
std::string fuzz_bvh(std::string_view bytes);
// ASF skeleton, then kAsfAmcSeparator, then the AMC motion; without the separator the bytes are the AMC of
// the bundled CMU skeleton (data/cmu-gpmat/35.asf).
std::string fuzz_asf_amc(std::string_view bytes);
inline constexpr std::string_view kAsfAmcSeparator = "\n#--- amc ---\n";
std::string fuzz_csv(std::string_view bytes);
std::string fuzz_model_yaml(std::string_view bytes);
std::string fuzz_params_yaml(std::string_view bytes);
std::string fuzz_launch_yaml(std::string_view bytes);
std::string fuzz_bag_metadata(std::string_view bytes);
std::string fuzz_bag_database(std::string_view bytes);
std::string fuzz_bag_mcap(std::string_view bytes);
std::string fuzz_udp_datagram(std::string_view bytes);
// Length-prefixed (uint16 big-endian) MVN datagrams through one decoder (mvn_fuzz.cpp).
std::string fuzz_mvn_datagram(std::string_view bytes);
// The cannelloni datagram and the CANopen decoders, SDO server and client, slave (can_fuzz.cpp).
std::string fuzz_can_frames(std::string_view bytes);
// An IMU bag's database through the bag reader, the Imu CDR decoder and the joint angles (imu_bag_fuzz.cpp).
std::string fuzz_imu_bag(std::string_view bytes);

// The scratch folder `what` of a body that writes its input to a file (the bag reader takes a folder, the
// launch parser looks executables up in one): $REHAB_FUZZ_SCRATCH/what when that is set
// (tests/fuzz/ci_fuzz.sh sets it, so that the same path, of the same length, makes the fixed-seed exploration
// take the same course in every run), else <temp>/rehab-fuzz-<what>-<pid> (two processes never share one).
std::string scratch_path(const std::string& what);

// "" when `message` names `source` first (as every InputError of the project does), else the problem.
std::string message_names_source(const std::string& message, const std::string& source);

}  // namespace rehab::fuzz
