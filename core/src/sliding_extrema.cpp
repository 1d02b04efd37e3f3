#include "rehab/core/sliding_extrema.hpp"

namespace rehab {

void SlidingExtrema::Ring::reserve(std::size_t capacity) {
  if (capacity <= buffer_.size()) return;
  std::vector<Sample> grown(capacity);
  for (std::size_t k = 0; k < size_; ++k) grown[k] = buffer_[(head_ + k) % buffer_.size()];
  buffer_.swap(grown);
  head_ = 0;
}

void SlidingExtrema::Ring::push_back(const Sample& s) {
  if (size_ == buffer_.size()) reserve(buffer_.empty() ? 64 : 2 * buffer_.size());
  buffer_[(head_ + size_) % buffer_.size()] = s;
  ++size_;
}

void SlidingExtrema::Ring::pop_front() {
  head_ = (head_ + 1) % buffer_.size();
  --size_;
}

void SlidingExtrema::push(double t, double value) {
  // A sample that a newer one is at least as low (high) as can never be the window's minimum (maximum) again.
  while (min_wedge_.size() > 0 && min_wedge_.back().value >= value) min_wedge_.pop_back();
  while (max_wedge_.size() > 0 && max_wedge_.back().value <= value) max_wedge_.pop_back();
  min_wedge_.push_back({t, value});
  max_wedge_.push_back({t, value});
}

void SlidingExtrema::expire_before(double t_min) {
  while (min_wedge_.size() > 0 && min_wedge_.front().t < t_min) min_wedge_.pop_front();
  while (max_wedge_.size() > 0 && max_wedge_.front().t < t_min) max_wedge_.pop_front();
}

void SlidingExtrema::reserve(std::size_t samples) {
  min_wedge_.reserve(samples);
  max_wedge_.reserve(samples);
}

void SlidingExtrema::clear() {
  min_wedge_.clear();
  max_wedge_.clear();
}

}  // namespace rehab
