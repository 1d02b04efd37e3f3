// The minimum and maximum of the samples of a sliding time window, in O(1) amortised time per sample and
// without allocating once its buffers have grown to the window's length (monotonic wedges: D. Lemire,
// "Streaming maximum-minimum filter using no more than three comparisons per element", 2006). The online
// segmenter calls it on every arm sample, on the rig's real-time path.
//
//   SlidingExtrema w;
//   w.push(t, value);                     // t never decreases
//   w.expire_before(t - window_s);        // forget samples older than the window
//   double range = w.max() - w.min();     // over the samples left (at least the one just pushed)
#pragma once

#include <cstddef>
#include <vector>

namespace rehab {

class SlidingExtrema final {
 public:
  // `t` must not be below the last pushed `t`; `value` must be finite (the caller filters gaps).
  void push(double t, double value);
  void expire_before(double t_min);
  bool empty() const { return min_wedge_.size() == 0; }
  // Of the samples pushed and not expired; only when !empty().
  double min() const { return min_wedge_.front().value; }
  double max() const { return max_wedge_.front().value; }
  void clear();
  // Room for `samples` in the window without allocating (a window of more still works: it grows).
  void reserve(std::size_t samples);

 private:
  struct Sample {
    double t;
    double value;
  };
  // A double-ended queue on one growable ring: pushes allocate only when it is full (capacity doubles), so a
  // window of steady length stops allocating after its first fill, or never with reserve().
  class Ring final {
   public:
    std::size_t size() const { return size_; }
    const Sample& front() const { return buffer_[head_]; }
    const Sample& back() const { return buffer_[(head_ + size_ - 1) % buffer_.size()]; }
    void push_back(const Sample& s);
    void pop_front();
    void pop_back() { --size_; }
    void clear() { head_ = size_ = 0; }
    void reserve(std::size_t capacity);

   private:
    std::vector<Sample> buffer_;
    std::size_t head_ = 0;
    std::size_t size_ = 0;
  };
  Ring min_wedge_;  // values increasing from front to back: the front is the window's minimum
  Ring max_wedge_;  // values decreasing from front to back: the front is the window's maximum
};

}  // namespace rehab
