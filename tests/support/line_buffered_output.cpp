// Linked into every test program (rehab_add_test): standard output line by line, so that a test killed at
// its CTest timeout still shows how far it got. A pipe is block-buffered by default, and the buffer of a
// killed process is lost with it: the CiA 402 test that hung to its timeout in two suite runs left no line.
#include <cstdio>

namespace {

const bool kLineBuffered = [] { return std::setvbuf(stdout, nullptr, _IOLBF, BUFSIZ) == 0; }();

}  // namespace
