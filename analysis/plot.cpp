#include "analysis/plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "geometry/files.h"

namespace sb::plot {

void text(cv::Mat& image, const std::string& s, cv::Point at, const cv::Scalar& colour, double scale) {
  cv::putText(image, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

cv::Point Axes::at(double x, double y) const {
  const double fx = x1 > x0 ? (x - x0) / (x1 - x0) : 0.0;
  const double fy = y1 > y0 ? (y - y0) / (y1 - y0) : 0.0;
  return {area.x + static_cast<int>(fx * area.width), area.y + area.height - static_cast<int>(fy * area.height)};
}

void Axes::draw(cv::Mat& image, double y_step, const char* y_format, int x_ticks, double x_scale,
                const char* x_format) const {
  char label[32];
  for (double y = y0; y <= y1 + 1e-9 * std::max(1.0, std::abs(y1)); y += y_step) {
    cv::line(image, at(x0, y), at(x1, y), kGrid);
    std::snprintf(label, sizeof label, y_format, y);
    text(image, label, at(x0, y) + cv::Point(-35, 5), kInk);
  }
  for (int i = 0; x_ticks > 0 && i <= x_ticks; ++i) {
    const double x = x0 + (x1 - x0) * i / x_ticks;
    std::snprintf(label, sizeof label, x_format, x_scale * x);
    text(image, label, at(x, y0) + cv::Point(-15, 22), kInk);
  }
  cv::rectangle(image, at(x0, y1), at(x1, y0), kInk);
}

double round_up(double value, double step) { return std::max(step, std::ceil(value / step) * step); }

void write_png(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw FileError(path, "PNG encoding failed");
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

}  // namespace sb::plot
