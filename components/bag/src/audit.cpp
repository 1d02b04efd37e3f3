#include "rehab/bag/audit.hpp"

#include <algorithm>
#include <sstream>

namespace rehab::bag {

void SeqAudit::add_missing(std::uint64_t lo, std::uint64_t hi) {
  missing_.emplace(lo, hi);
  missing_count_ += hi - lo + 1;
}

bool SeqAudit::fill(std::uint64_t seq) {
  auto it = missing_.upper_bound(seq);
  if (it == missing_.begin()) return false;
  --it;
  const std::uint64_t lo = it->first, hi = it->second;
  if (seq > hi) return false;
  missing_.erase(it);
  --missing_count_;
  if (lo < seq) missing_.emplace(lo, seq - 1);
  if (seq < hi) missing_.emplace(seq + 1, hi);
  return true;
}

void SeqAudit::add(std::optional<std::uint64_t> seq) {
  ++received_;
  if (!seq) return;
  const std::uint64_t s = *seq;
  if (numbered_ == 0) {
    first_ = max_ = s;
  } else if (s > max_) {
    if (s > max_ + 1) add_missing(max_ + 1, s - 1);
    max_ = s;
  } else if (s < first_) {
    // Below everything so far: late (out of order), and what lies between it and the first is missing.
    ++out_of_order_;
    if (s + 1 < first_) add_missing(s + 1, first_ - 1);
    first_ = s;
  } else if (fill(s)) {
    ++out_of_order_;
  } else {
    ++duplicates_;
    return;
  }
  ++numbered_;
}

std::string SeqAudit::yaml() const {
  std::ostringstream y;
  y << "- topic: " << topic_ << "\n  received: " << received_ << "\n  numbered: " << numbered_ << "\n";
  if (numbered_ > 0) y << "  first_seq: " << first_ << "\n  last_seq: " << max_ << "\n";
  y << "  missing: " << missing() << "\n  duplicates: " << duplicates_
    << "\n  out_of_order: " << out_of_order_ << "\n  middleware_lost: " << middleware_lost_
    << "\n  lost: " << (lost_any() ? "true" : "false") << "\n";
  return y.str();
}

std::string SeqAudit::line() const {
  std::ostringstream s;
  s << topic_ << ": " << received_ << " received";
  if (numbered_ > 0)
    s << ", seq " << first_ << ".." << max_ << ", " << missing() << " missing, " << duplicates_
      << " duplicates, " << out_of_order_ << " out of order";
  else
    s << " (not numbered)";
  if (middleware_lost_ > 0) s << ", " << middleware_lost_ << " lost by the middleware";
  s << (lost_any() ? "  LOST SAMPLES" : "  ok");
  return s.str();
}

}  // namespace rehab::bag
