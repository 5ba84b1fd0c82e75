#include "analysis/bend_plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "geometry/files.h"

namespace sb {

void write_bend_plot(const std::filesystem::path& path, const std::vector<BendSample>& samples) {
  const int width = 900, height = 450, left = 70, right = 40, top = 40, bottom = 50;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar axis_colour(60, 60, 60), grid(225, 225, 225);
  const cv::Scalar colours[2] = {cv::Scalar(200, 110, 20), cv::Scalar(30, 30, 200)};  // BGR: blue A-B, red A-C
  const auto text = [&](const std::string& s, cv::Point at, const cv::Scalar& c, double scale = 0.5) {
    cv::putText(image, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, c, 1, cv::LINE_AA);
  };
  text("bend angles (deg) over time (ms)", {left, 25}, axis_colour, 0.6);
  if (samples.empty()) {
    text("no frame was reconstructed", {width / 3, height / 2}, colours[1], 0.8);
  } else {
    double t0 = samples.front().time_s, t1 = samples.back().time_s, amax = 1.0;
    for (const BendSample& s : samples) amax = std::max({amax, s.angle_ab_deg, s.angle_ac_deg});
    amax = std::ceil(amax / 5.0) * 5.0;
    if (t1 <= t0) t1 = t0 + 1e-3;
    const auto px = [&](double t, double a) {
      return cv::Point(left + static_cast<int>((t - t0) / (t1 - t0) * (width - left - right)),
                       height - bottom - static_cast<int>(a / amax * (height - top - bottom)));
    };
    for (double a = 0; a <= amax + 1e-9; a += 5.0) {
      cv::line(image, px(t0, a), px(t1, a), grid);
      char label[32];
      std::snprintf(label, sizeof label, "%.0f", a);
      text(label, px(t0, a) + cv::Point(-35, 5), axis_colour);
    }
    for (int i = 0; i <= 5; ++i) {
      const double t = t0 + (t1 - t0) * i / 5.0;
      char label[32];
      std::snprintf(label, sizeof label, "%.1f", 1000 * t);
      text(label, px(t, 0) + cv::Point(-15, 22), axis_colour);
    }
    cv::rectangle(image, px(t0, amax), px(t1, 0), axis_colour);
    for (int series = 0; series < 2; ++series) {
      const auto value = [&](const BendSample& s) { return series == 0 ? s.angle_ab_deg : s.angle_ac_deg; };
      std::size_t best = 0;
      for (std::size_t i = 0; i < samples.size(); ++i) {
        if (value(samples[i]) > value(samples[best])) best = i;
        if (i > 0 && samples[i].frame == samples[i - 1].frame + 1)
          cv::line(image, px(samples[i - 1].time_s, value(samples[i - 1])), px(samples[i].time_s, value(samples[i])),
                   colours[series], 2, cv::LINE_AA);
      }
      const cv::Point peak = px(samples[best].time_s, value(samples[best]));
      cv::circle(image, peak, 6, colours[series], 2, cv::LINE_AA);
      char label[96];
      std::snprintf(label, sizeof label, "%s max %.2f deg (frame %d)", series == 0 ? "A-B" : "A-C", value(samples[best]),
                    samples[best].frame);
      text(label, {width - 330, top + 20 + 20 * series}, colours[series]);
    }
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw FileError(path, "PNG encoding failed");
  write_file_atomically(path, [&](std::ostream& out) { out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size())); });
}

}  // namespace sb
