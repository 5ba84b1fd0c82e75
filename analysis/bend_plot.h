// bend.png: both bend angles over time, the maxima marked, doubtful frames shaded.
#pragma once

#include <filesystem>
#include <vector>

namespace sb {

struct BendSample {
  int frame = 0;
  double time_s = 0;
  double angle_ab_deg = 0, angle_ac_deg = 0;
  bool doubtful = false;  // rated doubtful (pipeline/frame_quality.h)
};

// Written atomically. With no samples the plot says so.
void write_bend_plot(const std::filesystem::path& path, const std::vector<BendSample>& samples);

}  // namespace sb
