#include "rehab/components/messages.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace rehab::components {

std::optional<builtin_interfaces::msg::Time> to_stamp(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0 || seconds >= 2147483647.0) return std::nullopt;
  return stamp_from_ns(std::llround(seconds * 1e9));
}

std::optional<builtin_interfaces::msg::Time> stamp_from_ns(std::int64_t ns) {
  if (ns < 0 || ns >= 2147483647LL * 1000000000LL) return std::nullopt;
  builtin_interfaces::msg::Time t;
  t.sec(static_cast<std::int32_t>(ns / 1000000000LL));
  t.nanosec(static_cast<std::uint32_t>(ns % 1000000000LL));
  return t;
}

double to_seconds(const builtin_interfaces::msg::Time& stamp) {
  const long long ns =
      static_cast<long long>(stamp.sec()) * 1000000000LL + static_cast<long long>(stamp.nanosec());
  return static_cast<double>(ns) / 1e9;
}

std::string seq_frame_id(std::uint64_t seq) { return "seq=" + std::to_string(seq); }

std::optional<std::uint64_t> parse_seq_frame_id(const std::string& frame_id) {
  if (frame_id.size() < 5 || frame_id.compare(0, 4, "seq=") != 0) return std::nullopt;
  const char* begin = frame_id.c_str() + 4;
  if (*begin < '0' || *begin > '9') return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(begin, &end, 10);
  if (errno != 0 || end == nullptr || *end != '\0') return std::nullopt;
  return static_cast<std::uint64_t>(v);
}

}  // namespace rehab::components
