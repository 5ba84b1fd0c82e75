// The axes that analysis's PNG plots share: a rectangle mapping data to pixels, its grid and
// tick labels. Internal to analysis/.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace sb::plot {

inline const cv::Scalar kInk(60, 60, 60), kGrid(225, 225, 225);

void text(cv::Mat& image, const std::string& s, cv::Point at, const cv::Scalar& colour, double scale = 0.5);

// Data [x0, x1] x [y0, y1] drawn into `area`.
struct Axes {
  cv::Rect area;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;

  cv::Point at(double x, double y) const;
  // The frame, a labelled grid line every `y_step` (labels printed with `y_format`) and
  // `x_ticks` + 1 labels along x, the data value times `x_scale` printed with `x_format`.
  void draw(cv::Mat& image, double y_step, const char* y_format, int x_ticks, double x_scale,
            const char* x_format) const;
};

// A limit that is a whole number of `step` at or above `value` (at least one step).
double round_up(double value, double step);

// Written atomically as PNG.
void write_png(const std::string& path, const cv::Mat& image);

}  // namespace sb::plot
