#include "rehab/core/cycles.hpp"

#include <cmath>

namespace rehab {

std::array<std::vector<unsigned char>, kChannelCount> usable_masks(
    const Trial& trial, const std::array<RateBounds, kChannelCount>& bounds, const RateFilterParams& params) {
  std::array<std::vector<unsigned char>, kChannelCount> masks;
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    RateGate gate(bounds[c], params.max_hold_s);
    masks[c].resize(trial.size());
    for (std::size_t i = 0; i < trial.size(); ++i)
      masks[c][i] = gate.accept(trial.time_s[i], trial.angles_deg[c][i]);
  }
  return masks;
}

Extremes arm_extremes(const double* shoulder, const unsigned char* shoulder_ok, const double* elbow,
                      const unsigned char* elbow_ok, std::size_t size, int smoothing_samples) {
  return arm_features(smoothed_min_max({shoulder, shoulder_ok, size}, smoothing_samples),
                      smoothed_min_max({elbow, elbow_ok, size}, smoothing_samples));
}

namespace {

bool any_usable(const unsigned char* mask, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i)
    if (mask[i]) return true;
  return false;
}

bool all_finite(const double* v, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

}  // namespace

std::vector<CycleRecord> extract_cycles(const Trial& trial, const MethodParams& params,
                                        const std::array<RateBounds, kChannelCount>& bounds, bool with_leg,
                                        std::size_t* wiggles) {
  const auto masks = usable_masks(trial, bounds, params.rate_filter);
  const auto& sh = trial.angle(Channel::kShoulder);
  const auto& el = trial.angle(Channel::kElbow);
  const auto& hip = trial.angle(Channel::kHip);
  const auto& knee = trial.angle(Channel::kKnee);
  const auto& sh_ok = masks[0];
  const auto& el_ok = masks[1];

  CycleSegmenter segmenter(params.segmentation);
  std::vector<CycleRecord> cycles;
  for (std::size_t i = 0; i < trial.size(); ++i) {
    auto span = segmenter.push(trial.time_s[i], sh[i], sh_ok[i] && el_ok[i]);
    if (!span) continue;
    CycleRecord rec;
    rec.span = *span;
    const std::size_t b = span->begin, n = span->end - span->begin;
    if (rec.span.reject == CycleReject::kNone && (!any_usable(&sh_ok[b], n) || !any_usable(&el_ok[b], n))) {
      rec.span.reject = CycleReject::kDisturbed;
    }
    if (rec.span.reject == CycleReject::kNone &&
        (!time_normalise(&sh[b], n, params.reference.curve_samples, rec.shoulder_curve) ||
         !time_normalise(&el[b], n, params.reference.curve_samples, rec.elbow_curve))) {
      rec.span.reject = CycleReject::kGap;  // an elbow gap the shoulder-driven segmenter did not see
    }
    if (rec.span.reject == CycleReject::kNone) {
      rec.arm = arm_extremes(&sh[b], &sh_ok[b], &el[b], &el_ok[b], n, params.features.smoothing_samples);
      if (with_leg) {
        const int count = params.reference.curve_samples;
        const bool leg_ok = all_finite(&hip[b], n) && all_finite(&knee[b], n) &&
                            any_usable(&masks[2][b], n) && any_usable(&masks[3][b], n) &&
                            time_normalise(&hip[b], n, count, rec.hip_curve) &&
                            time_normalise(&knee[b], n, count, rec.knee_curve);
        if (leg_ok) {
          const int w = params.features.smoothing_samples;
          rec.leg = leg_features(smoothed_min_max({&hip[b], &masks[2][b], n}, w),
                                 smoothed_min_max({&knee[b], &masks[3][b], n}, w));
          rec.leg_valid = true;
        } else {
          rec.span.reject = CycleReject::kLegGap;
        }
      }
    }
    cycles.push_back(std::move(rec));
  }
  if (wiggles) *wiggles = segmenter.wiggles();
  return cycles;
}

}  // namespace rehab
