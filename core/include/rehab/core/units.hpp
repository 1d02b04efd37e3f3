// Degrees, the method's unit, and radians, the unit of every ROS-typed topic (REP 103): one place for the
// two factors, so that a value converted out and back is converted by the same two multiplications
// everywhere (the DDS components at the wire, the bag reader, the comparison of a recorded session).
//
//   const double rad = rehab::deg_to_rad(30.0);     // 0.5235987755982988
//   const double deg = rehab::rad_to_deg(rad);      // 30 within an ulp
//   rehab::deg_via_rad(x) == rehab::rad_to_deg(rehab::deg_to_rad(x))   // always, bit for bit
#pragma once

namespace rehab {

inline constexpr double kRadiansPerDegree = 0.017453292519943295;  // pi / 180
inline constexpr double kDegreesPerRadian = 57.295779513082323;    // 180 / pi

constexpr double deg_to_rad(double deg) { return deg * kRadiansPerDegree; }
constexpr double rad_to_deg(double rad) { return rad * kDegreesPerRadian; }
// What a degree value reads back as after one trip through radians.
constexpr double deg_via_rad(double deg) { return rad_to_deg(deg_to_rad(deg)); }

}  // namespace rehab
