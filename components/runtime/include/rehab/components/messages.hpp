// Conventions of the rehab-rig topics on top of the ROS 2 layouts (docs/TOPICS.md):
//   - header.stamp of sample streams is the trial time: seconds since the first sample of the replayed trial
//     (plus one trial length and one sample period per completed --loop);
//   - header.frame_id carries the sample's sequence number as "seq=<n>" (n counts from 0, +1 per arm sample);
//   - angles are degrees, flexion positive (docs/ANGLES.md), not ROS radians: the method's own numbers
//     travel unchanged.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "builtin_interfaces/msg/Time.h"

namespace rehab::components {

// Whole nanoseconds, rounded to nearest. NaN, infinite, negative or beyond 2^31 s: nullopt.
std::optional<builtin_interfaces::msg::Time> to_stamp(double seconds);
// The same from whole nanoseconds (a UDP sample's time, docs/UDP.md): negative or beyond 2^31 s: nullopt.
std::optional<builtin_interfaces::msg::Time> stamp_from_ns(std::int64_t ns);
// Total nanoseconds / 1e9, one rounding: the stamp of k/rate (rate dividing 1e9 into whole ns, e.g. 100 Hz)
// reads back as exactly the double k/rate.
double to_seconds(const builtin_interfaces::msg::Time& stamp);

std::string seq_frame_id(std::uint64_t seq);
std::optional<std::uint64_t> parse_seq_frame_id(const std::string& frame_id);

}  // namespace rehab::components
