#include "analysis/bend_peak.h"

namespace sb {

bool BendPeakWatch::add(int frame, double ab, double ac) {
  seen_.push_back({frame, true, ab, ac});
  if (peak_.frame_ab < 0 || ab > peak_.angle_ab_deg) {
    peak_.frame_ab = frame;
    peak_.angle_ab_deg = ab;
  }
  if (peak_.frame_ac < 0 || ac > peak_.angle_ac_deg) {
    peak_.frame_ac = frame;
    peak_.angle_ac_deg = ac;
  }
  if (passed_ || peak_.angle_ab_deg < options_.min_peak_deg) return false;
  passed_ = ab < options_.fall_fraction * peak_.angle_ab_deg && ac < options_.fall_fraction * peak_.angle_ac_deg;
  return passed_;
}

void BendPeakWatch::add_failed(int frame) { seen_.push_back({frame, false, 0, 0}); }

std::vector<int> BendPeakWatch::failed_frames_that_may_hold_the_peak() const {
  std::vector<int> out;
  if (peak_.frame_ab < 0) return out;  // no reconstructed frame at all: no maximum to doubt
  const auto near_peak = [&](const Seen& f) {
    return f.angle_ab_deg >= options_.fall_fraction * peak_.angle_ab_deg ||
           f.angle_ac_deg >= options_.fall_fraction * peak_.angle_ac_deg;
  };
  for (std::size_t begin = 0; begin < seen_.size();) {
    if (seen_[begin].ok) {
      ++begin;
      continue;
    }
    std::size_t end = begin;
    while (end < seen_.size() && !seen_[end].ok) ++end;
    const bool at_an_end = begin == 0 || end == seen_.size();
    if (at_an_end || near_peak(seen_[begin - 1]) || near_peak(seen_[end]))
      for (std::size_t i = begin; i < end; ++i) out.push_back(seen_[i].frame);
    begin = end;
  }
  return out;
}

}  // namespace sb
