// libFuzzer entry point of one fuzz body: CMake builds it once per body with REHAB_FUZZ_BODY="name"
// (tests/fuzz/CMakeLists.txt). A broken invariant prints the problem and aborts: libFuzzer saves the input.
//   build-fuzz/fuzz/rehab_fuzz_bvh -max_total_time=60 build-fuzz/fuzz/corpus/bvh build-fuzz/fuzz/seeds/bvh
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz_bodies.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const rehab::fuzz::FuzzBody* const body = rehab::fuzz::find_body(REHAB_FUZZ_BODY);
  if (body == nullptr) std::abort();
  const std::string problem = body->run(std::string_view(reinterpret_cast<const char*>(data), size));
  if (!problem.empty()) {
    std::fprintf(stderr, "rehab_fuzz_%s: invariant broken: %s\n", body->name, problem.c_str());
    std::abort();
  }
  return 0;
}
