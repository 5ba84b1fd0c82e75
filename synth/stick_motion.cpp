#include "synth/stick_motion.h"

#include <cmath>
#include <stdexcept>

namespace sb::synth {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Slope of a simply supported beam of span L, unit load at a (from the left support), at x, for
// unit EI: the derivative of the classic three-point deflection. Outside the span the beam
// continues straight with the end slope.
double three_point_slope(double L, double a, double x) {
  x = std::clamp(x, 0.0, L);
  const double b = L - a;
  if (x <= a) return b * (L * L - b * b - 3 * x * x) / (6 * L);
  const double xr = L - x;  // the mirror image about the load
  return -a * (L * L - a * a - 3 * xr * xr) / (6 * L);
}

// Slope of a cantilever of length L clamped at 0 with a unit load at L, at x, for unit EI: flat
// before the clamp, straight past the end.
double cantilever_slope(double L, double x) {
  x = std::clamp(x, 0.0, L);
  return L * x - 0.5 * x * x;
}

// The shaft's tangent angle field for a given A-C angle: theta(s) = k * g(s).
struct BendField {
  BendModel model;
  double support_top;  // s of the top hand
  double span;         // top hand to the end of the shaft (the blade on the ice)
  double load;         // bottom hand, from the top hand
  double scale;        // k

  double theta(double s) const {
    const double x = s - support_top;
    return scale * (model == BendModel::cantilever ? cantilever_slope(span, x) : three_point_slope(span, load, x));
  }
};

BendField bend_field(const TemplateLabels& labels, const ShotPreset& preset, double angle_ac_rad) {
  if (labels.markers.size() < 3) throw std::invalid_argument("bend: the template needs marker frames A, B and C");
  BendField f;
  f.model = preset.bend_model;
  f.support_top = preset.top_hand * labels.shaft_length;
  f.span = labels.shaft_length - f.support_top;
  f.load = preset.bottom_hand * labels.shaft_length - f.support_top;
  f.scale = 1.0;
  const double sa = labels.markers[0].fraction * labels.shaft_length;
  const double sc = labels.markers[2].fraction * labels.shaft_length;
  const double unit = f.theta(sc) - f.theta(sa);
  f.scale = angle_ac_rad / unit;
  return f;
}

// Centre line point at s by integrating the tangent (midpoint rule, fine steps); frame axes:
// x = labels.axis_direction, z = -plane_normal (the direction the shaft bows).
struct CentreLine {
  const TemplateLabels& labels;
  const BendField& field;

  Vec3 tangent(double s) const {
    const double t = field.theta(s);
    return std::cos(t) * labels.axis_direction - std::sin(t) * labels.plane_normal;
  }
  Vec3 normal(double s) const {  // bent image of plane_normal
    const double t = field.theta(s);
    return std::sin(t) * labels.axis_direction + std::cos(t) * labels.plane_normal;
  }
  Vec3 point(double s) const {
    const int steps = std::max(1, static_cast<int>(std::abs(s) / 0.002));
    const double h = s / steps;
    Vec3 p = labels.butt_end;
    for (int i = 0; i < steps; ++i) p += h * tangent((i + 0.5) * h);
    return p;
  }
};

}  // namespace

BendModel bend_model_from_string(const std::string& name) {
  if (name == "three-point") return BendModel::three_point;
  if (name == "cantilever") return BendModel::cantilever;
  throw std::invalid_argument("unknown bend model '" + name + "' (use three-point or cantilever)");
}

const char* to_string(BendModel model) { return model == BendModel::cantilever ? "cantilever" : "three-point"; }

ShotPreset shot_preset(const std::string& name) {
  ShotPreset p;
  p.name = name;
  if (name == "slapshot") return p;
  if (name == "wristshot") {
    p.peak_bend_ac_deg = 21.5;
    p.rise_s = 0.09;
    p.release_s = 0.03;
    p.back_bend = 0.05;
    p.bottom_hand = 0.5;
    p.swing_deg = 18;
    p.swing_time_s = 0.12;
    return p;
  }
  throw std::invalid_argument("unknown shot preset '" + name + "' (use slapshot or wristshot)");
}

double bend_angle_ac_at(const ShotPreset& preset, double t) {
  const double peak = preset.peak_bend_ac_deg * kPi / 180;
  if (t <= -preset.rise_s) return 0;
  if (t <= 0) return peak * std::pow(std::sin(0.5 * kPi * (t + preset.rise_s) / preset.rise_s), 2);
  const double r = preset.release_s;
  const double decay = -std::log(std::max(preset.back_bend, 1e-3)) / (2 * r);
  return peak * std::exp(-decay * t) * std::cos(0.5 * kPi * t / r);
}

double swing_angle_at(const ShotPreset& preset, double t) {
  return 0.5 * preset.swing_deg * kPi / 180 * std::tanh(t / preset.swing_time_s);
}

std::vector<Vec3> bend_stick(const std::vector<Vec3>& rest, const TemplateLabels& labels,
                             const ShotPreset& preset, double angle_ac_rad) {
  const BendField field = bend_field(labels, preset, angle_ac_rad);
  const CentreLine line{labels, field};
  const double s_end = labels.shaft_length;
  // Tabulate the centre line once; vertices interpolate it.
  const double step = 0.002;
  const int n = static_cast<int>(std::ceil(s_end / step)) + 1;
  std::vector<Vec3> table(static_cast<std::size_t>(n));
  table[0] = labels.butt_end;
  for (int i = 1; i < n; ++i) {
    const double s0 = (i - 1) * step, s1 = std::min(i * step, s_end);
    table[static_cast<std::size_t>(i)] = table[static_cast<std::size_t>(i - 1)] + (s1 - s0) * line.tangent(0.5 * (s0 + s1));
  }
  const auto centre = [&](double s) -> Vec3 {
    if (s <= 0) return labels.butt_end + s * line.tangent(0);
    const double k = std::min(s / step, static_cast<double>(n - 1));
    const auto i = std::min(static_cast<int>(k), n - 2);
    const double t = k - i;
    return (1 - t) * table[static_cast<std::size_t>(i)] + t * table[static_cast<std::size_t>(i + 1)];
  };
  const Vec3 end_point = centre(s_end);
  const Vec3 end_tangent = line.tangent(s_end), end_normal = line.normal(s_end);

  std::vector<Vec3> out(rest.size());
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const Vec3 d = rest[i] - labels.butt_end;
    const double s = d.dot(labels.axis_direction);
    const double across = d.dot(labels.blade_direction);
    const double depth = d.dot(labels.plane_normal);
    if (s < s_end) {
      out[i] = centre(s) + across * labels.blade_direction + depth * line.normal(s);
    } else {  // hosel and blade: rigid with the shaft's end section
      out[i] = end_point + (s - s_end) * end_tangent + across * labels.blade_direction + depth * end_normal;
    }
  }
  return out;
}

ShaftFrame bent_shaft_frame(const TemplateLabels& labels, const ShotPreset& preset, double angle_ac_rad, double s) {
  const BendField field = bend_field(labels, preset, angle_ac_rad);
  const CentreLine line{labels, field};
  ShaftFrame f;
  f.point = line.point(s);
  f.rotation.col(0) = line.tangent(s);
  f.rotation.col(1) = labels.blade_direction;
  f.rotation.col(2) = line.normal(s);
  return f;
}

}  // namespace sb::synth
