#include "analysis/bend_peak.h"

namespace sb {

bool BendPeakWatch::add(int frame, double ab, double ac) {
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

}  // namespace sb
