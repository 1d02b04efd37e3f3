#include "rehab/bag/audit.hpp"

#include <algorithm>
#include <sstream>

namespace rehab::bag {

void SeqAudit::add(std::optional<std::uint64_t> seq) {
  ++received_;
  if (!seq) return;
  if (numbered_ == 0) {
    first_ = max_ = *seq;
  } else if (seen_.count(*seq) != 0) {
    ++duplicates_;
    return;
  } else if (*seq < max_) {
    ++out_of_order_;
  }
  ++numbered_;
  seen_.insert(*seq);
  first_ = std::min(first_, *seq);
  max_ = std::max(max_, *seq);
}

std::uint64_t SeqAudit::missing() const {
  if (numbered_ == 0) return 0;
  return (max_ - first_ + 1) - static_cast<std::uint64_t>(seen_.size());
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
