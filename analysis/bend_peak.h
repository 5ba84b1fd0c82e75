// When a shot's bend has passed its peak, judged frame by frame as the frames are processed in
// order (the early peak of `live`): both angles have fallen well below their maxima so far, so
// the stick is springing back. The peak it gives is then the maximum of the frames so far; a
// later, higher bend (none on the six synthetic shots, benchmarks/README.md) would make it
// differ from the full result's, which the live loop reports at the end as well. Given the
// frames that failed too, it names those where the bend may have peaked unseen.
#pragma once

#include <vector>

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
  // A frame that failed, in order with those added.
  void add_failed(int frame);
  bool passed() const { return passed_; }
  const BendPeak& peak() const { return peak_; }  // the maxima so far

  // The failed frames that may hold a larger bend than peak(): each run of them at the start or
  // the end of the frames so far, or next to a reconstructed frame within fall_fraction of
  // either maximum (a shot's bend stays that high for a few frames about its peak). A shot
  // recorded from its peak whose first frames fail reads a small maximum without them.
  std::vector<int> failed_frames_that_may_hold_the_peak() const;

 private:
  struct Seen {
    int frame;
    bool ok;
    double angle_ab_deg, angle_ac_deg;
  };
  BendPeakOptions options_;
  BendPeak peak_;
  bool passed_ = false;
  std::vector<Seen> seen_;  // every frame added, in order
};

}  // namespace sb
