#include "pipeline/frame_quality.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sb {

const char* to_string(FrameQuality quality) {
  switch (quality) {
    case FrameQuality::ok: return "ok";
    case FrameQuality::doubtful: return "doubtful";
    case FrameQuality::failed: return "failed";
  }
  return "failed";
}

namespace {

// "<what> <value><unit> (<bound>)", e.g. "pose jumped 46 mm RMS from the last frame's motion (at most 40)".
std::string reason(const char* what, double value, const char* unit, const char* bound_text, double bound) {
  char text[200];
  std::snprintf(text, sizeof text, "%s %.4g%s (%s %.4g)", what, value, unit, bound_text, bound);
  return text;
}

}  // namespace

FrameAssessment assess_frame(const FrameChecks& c, const FrameQualityOptions& o) {
  FrameAssessment a;
  auto& r = a.reasons;
  if (c.curve_coverage < o.min_curve_coverage)
    r.push_back(reason("shaft curve fitted over", c.curve_coverage, " of the shaft", "at least", o.min_curve_coverage));
  if (std::abs(c.curve_length_ratio - 1) > o.max_curve_stretch)
    r.push_back(reason("shaft curve length", c.curve_length_ratio, " of the shaft's", "off 1 by at most", o.max_curve_stretch));
  if (c.line_residual_mm > o.max_line_residual_mm)
    r.push_back(reason("constraint line off the curve by", c.line_residual_mm, " mm RMS", "at most", o.max_line_residual_mm));
  if (c.last_pass_change_mm > o.max_last_pass_change_mm)
    r.push_back(reason("bend still moving: the last pass moved the shaft", c.last_pass_change_mm, " mm", "at most",
                       o.max_last_pass_change_mm));
  if (c.blade_drop_mm < o.min_blade_drop_mm)
    r.push_back(reason("upside down? the blade's centre below the butt end by", c.blade_drop_mm, " mm in camera 0",
                       "at least", o.min_blade_drop_mm));
  if (c.pose_jump_mm > o.max_pose_jump_mm)
    r.push_back(reason("pose jumped from the last frame's motion by", c.pose_jump_mm, " mm RMS", "at most", o.max_pose_jump_mm));
  if (c.bend_rate_deg_s > o.max_bend_rate_deg_s)
    r.push_back(reason("bend turned since the last good frame at", c.bend_rate_deg_s, " deg/s", "at most",
                       o.max_bend_rate_deg_s));
  static const char* const kThirds[3] = {"butt", "middle", "hosel"};
  for (std::size_t t = 0; t < 3; ++t)
    if (c.shaft_thirds_covered[t] < o.min_shaft_third_covered)
      r.push_back(reason((std::string("shaft's ") + kThirds[t] + " third off the cloud: covered").c_str(),
                         c.shaft_thirds_covered[t], " of its vertices facing the camera", "at least",
                         o.min_shaft_third_covered));
  if (c.blade_covered < o.min_blade_covered)
    r.push_back(reason("blade off the cloud: covered", c.blade_covered, " of its vertices facing the camera", "at least",
                       o.min_blade_covered));
  if (c.covered_start_fitness > 0) {
    // Not wrong as far as the checks see, but started on less than the usual evidence.
    char text[160];
    std::snprintf(text, sizeof text, "track started on the stick's coverage at ICP fitness %.3g, under the global alignment's bound",
                  c.covered_start_fitness);
    r.push_back(text);
  }
  a.quality = r.empty() ? FrameQuality::ok : FrameQuality::doubtful;
  return a;
}

double curve_length_ratio(const ShaftCurve& curve, double shaft_length) {
  // Midpoint rule on 1 mm steps: the curve bends a few degrees over a 1.3 m shaft, so the
  // error is far under the bound's 3%.
  const int steps = std::max(1, static_cast<int>(std::lround(shaft_length * 1000)));
  const double h = shaft_length / steps;
  double length = 0;
  for (int i = 0; i < steps; ++i) length += curve.tangent((i + 0.5) * h).norm() * h;
  return length / shaft_length;
}

double blade_drop_mm(const StickTemplate& stick, const std::vector<Vec3>& positions) {
  // The butt end: the shaft vertices within 30 mm of it along the rest axis.
  const Vec3 d = stick.labels.axis_direction.normalized();
  Vec3 butt = Vec3::Zero(), blade = Vec3::Zero();
  int butt_count = 0;
  for (const std::int32_t v : stick.labels.shaft_vertices) {
    const auto i = static_cast<std::size_t>(v);
    if ((stick.surface.vertices[i] - stick.labels.butt_end).dot(d) > 0.03) continue;
    butt += positions[i];
    ++butt_count;
  }
  for (const std::int32_t v : stick.labels.blade_vertices) blade += positions[static_cast<std::size_t>(v)];
  if (butt_count == 0 || stick.labels.blade_vertices.empty()) return 0;
  butt /= butt_count;
  blade /= static_cast<double>(stick.labels.blade_vertices.size());
  return 1000 * (blade.y() - butt.y());
}

}  // namespace sb
