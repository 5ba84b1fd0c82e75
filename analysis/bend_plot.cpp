#include "analysis/bend_plot.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis/plot.h"

namespace sb {

namespace {
const cv::Scalar kDoubtful(170, 220, 250);  // BGR: light amber
}  // namespace

void write_bend_plot(const std::filesystem::path& path, const std::vector<BendSample>& samples) {
  const int width = 900, height = 450;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar colours[2] = {cv::Scalar(200, 110, 20), cv::Scalar(30, 30, 200)};  // BGR: blue A-B, red A-C
  plot::text(image, "bend angles (deg) over time (ms)", {70, 25}, plot::kInk, 0.6);
  if (samples.empty()) {
    plot::text(image, "no frame was reconstructed", {width / 3, height / 2}, colours[1], 0.8);
  } else {
    plot::Axes axes{{70, 40, width - 70 - 40, height - 40 - 50}, samples.front().time_s, samples.back().time_s, 0, 1};
    for (const BendSample& s : samples) axes.y1 = std::max({axes.y1, s.angle_ab_deg, s.angle_ac_deg});
    axes.y1 = plot::round_up(axes.y1, 5.0);
    if (axes.x1 <= axes.x0) axes.x1 = axes.x0 + 1e-3;
    axes.draw(image, 5.0, "%.0f", 5, 1000.0, "%.1f");
    // Each doubtful frame shaded over the half-intervals to its neighbours, under the lines.
    bool any_doubtful = false;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (!samples[i].doubtful) continue;
      any_doubtful = true;
      const double t = samples[i].time_s;
      const double before = i > 0 ? 0.5 * (t + samples[i - 1].time_s) : t;
      const double after = i + 1 < samples.size() ? 0.5 * (t + samples[i + 1].time_s) : t;
      const cv::Point top = axes.at(before, axes.y1), bottom = axes.at(after, axes.y0);
      cv::rectangle(image, cv::Point(top.x - 1, top.y), cv::Point(bottom.x + 1, bottom.y), kDoubtful, cv::FILLED);
    }
    if (any_doubtful) plot::text(image, "shaded: doubtful frames (report.json)", {width - 330, 40 + 20 + 40}, plot::kInk);
    for (int series = 0; series < 2; ++series) {
      const auto value = [&](const BendSample& s) { return series == 0 ? s.angle_ab_deg : s.angle_ac_deg; };
      std::size_t best = 0;
      for (std::size_t i = 0; i < samples.size(); ++i) {
        if (value(samples[i]) > value(samples[best])) best = i;
        if (i > 0 && samples[i].frame == samples[i - 1].frame + 1)
          cv::line(image, axes.at(samples[i - 1].time_s, value(samples[i - 1])),
                   axes.at(samples[i].time_s, value(samples[i])), colours[series], 2, cv::LINE_AA);
      }
      cv::circle(image, axes.at(samples[best].time_s, value(samples[best])), 6, colours[series], 2, cv::LINE_AA);
      char label[96];
      std::snprintf(label, sizeof label, "%s max %.2f deg (frame %d%s)", series == 0 ? "A-B" : "A-C",
                    value(samples[best]), samples[best].frame, samples[best].doubtful ? ", doubtful" : "");
      plot::text(image, label, {width - 330, 40 + 20 + 20 * series}, colours[series]);
    }
  }
  plot::write_png(path.string(), image);
}

}  // namespace sb
