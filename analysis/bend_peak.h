// When a shot's bend has passed its peak, judged frame by frame as the frames are processed in
// order (the early peak of `live`): both angles have fallen well below their maxima so far, so
// the stick is springing back. The peak it gives is then the maximum of the frames so far; a
// later, higher bend (none on the six synthetic shots, benchmarks/README.md) would make it
// differ from the full result's, which the live loop reports at the end as well.
#pragma once

namespace sb {

struct BendPeakOptions {
  double min_peak_deg = 5;     // a smaller bend is no shot yet (the stick at rest, or noise)
  // Passed once both angles are below this share of their maxima. A spring-back takes a slap
  // shot's angles from the peak to under 80% in 2 frames, under 60% in 3 to 4 (six synthetic
  // shots); along the rise no frame fell 20% below the maximum so far.
  double fall_fraction = 0.8;
};

struct BendPeak {
  int frame_ab = -1, frame_ac = -1;  // -1: no frame yet
  double angle_ab_deg = 0, angle_ac_deg = 0;
};

class BendPeakWatch {
 public:
  explicit BendPeakWatch(BendPeakOptions options = {}) : options_(options) {}
  // One reconstructed frame, in order; true on the frame that shows the peak has passed (once).
  bool add(int frame, double angle_ab_deg, double angle_ac_deg);
  bool passed() const { return passed_; }
  const BendPeak& peak() const { return peak_; }  // the maxima so far

 private:
  BendPeakOptions options_;
  BendPeak peak_;
  bool passed_ = false;
};

}  // namespace sb
