#include "stick_template/procedural.h"

#include "geometry/files.h"
#include "geometry/json_errors.h"
#include "stick_template/surface.h"
#include "stick_template/template_error.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <string>
#include <utility>

namespace sb {

namespace {

// One table drives validation messages and both JSON directions.
struct DoubleField {
  const char* name;
  double StickParams::*member;
};
constexpr DoubleField kDoubleFields[] = {
    {"shaft_length", &StickParams::shaft_length},
    {"shaft_width", &StickParams::shaft_width},
    {"shaft_depth", &StickParams::shaft_depth},
    {"shaft_corner_radius", &StickParams::shaft_corner_radius},
    {"taper_length", &StickParams::taper_length},
    {"hosel_width", &StickParams::hosel_width},
    {"hosel_depth", &StickParams::hosel_depth},
    {"hosel_radius", &StickParams::hosel_radius},
    {"lie_angle_deg", &StickParams::lie_angle_deg},
    {"blade_length", &StickParams::blade_length},
    {"blade_height", &StickParams::blade_height},
    {"blade_thickness", &StickParams::blade_thickness},
    {"blade_corner_radius", &StickParams::blade_corner_radius},
    {"blade_curve", &StickParams::blade_curve},
    {"toe_round", &StickParams::toe_round},
    {"station_spacing", &StickParams::station_spacing},
};
constexpr const char* kSectionPoints = "section_points";

[[noreturn]] void bad_param(const std::string& what) {
  throw TemplateError("stick parameters: " + what);
}

// A rounded rectangle: half extents `a` (in the stick plane) and `b` (across it), corner
// radius `r`.
struct Section {
  double a;
  double b;
  double r;
};

Section lerp(const Section& x, const Section& y, double t) {
  return {x.a + (y.a - x.a) * t, x.b + (y.b - x.b) * t, x.r + (y.r - x.r) * t};
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// The point at fraction u in [0, 1) of the perimeter, counter-clockwise from (a, 0), as
// (in-plane, across) coordinates. Points at equal u correspond between sections, which is
// what lets the section morph without twisting.
Eigen::Vector2d section_point(const Section& s, double u) {
  const double r = std::min(s.r, 0.95 * std::min(s.a, s.b));
  const double sa = s.a - r, sb = s.b - r;  // straight half lengths
  const double quarter = std::numbers::pi * r / 2;
  const double perimeter = 4 * sa + 4 * sb + 4 * quarter;
  double d = u * perimeter;
  // Walk: right half side, then four (corner, side) pairs, the last side being the other half.
  if (d < sb) return {s.a, d};
  d -= sb;
  const Eigen::Vector2d corners[4] = {{sa, sb}, {-sa, sb}, {-sa, -sb}, {sa, -sb}};
  const double sides[4] = {2 * sa, 2 * sb, 2 * sa, sb};
  for (int k = 0; k < 4; ++k) {
    const double start_angle = std::numbers::pi / 2 * k;
    if (d < quarter) {
      const double phi = start_angle + d / r;
      return corners[k] + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    }
    d -= quarter;
    const double phi = start_angle + std::numbers::pi / 2;
    const Eigen::Vector2d side_start = corners[k] + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    const Eigen::Vector2d dir(-std::sin(phi), std::cos(phi));
    if (d < sides[k] || k == 3) return side_start + std::min(d, sides[k]) * dir;
    d -= sides[k];
  }
  return {s.a, 0};  // not reached
}

// The centre line: straight shaft along +x, a circular arc turning toward -y by
// (180 - lie) degrees, straight blade.
struct Path {
  double shaft_end;  // arc length where the hosel arc starts
  double heel;       // arc length where the blade starts
  double toe;        // total length
  double radius;
  double turn;  // radians

  Vec3 tangent(double s) const {
    const double phi = std::clamp((s - shaft_end) / radius, 0.0, turn);
    return {std::cos(phi), -std::sin(phi), 0};
  }
  Vec3 centre(double s) const {
    if (s <= shaft_end) return {s, 0, 0};
    const double phi = std::min((s - shaft_end) / radius, turn);
    const Vec3 on_arc(shaft_end + radius * std::sin(phi), -radius + radius * std::cos(phi), 0);
    return s <= heel ? on_arc : Vec3(on_arc + (s - heel) * tangent(s));
  }
};

}  // namespace

void validate(const StickParams& p) {
  for (const DoubleField& f : kDoubleFields) {
    const double v = p.*f.member;
    const bool may_be_zero = f.member == &StickParams::blade_curve;
    if (!std::isfinite(v) || v < 0 || (v == 0 && !may_be_zero))
      bad_param(std::string(f.name) + " must be a positive number, got " + std::to_string(v));
  }
  const auto corner_fits = [](double r, double width, double depth, const char* what) {
    if (r >= 0.5 * std::min(width, depth))
      bad_param(std::string(what) + "_corner_radius must be less than half the smaller of its width and depth");
  };
  corner_fits(p.shaft_corner_radius, p.shaft_width, p.shaft_depth, "shaft");
  corner_fits(p.blade_corner_radius, p.blade_height, p.blade_thickness, "blade");
  if (p.taper_length >= p.shaft_length) bad_param("taper_length must be shorter than shaft_length");
  if (p.lie_angle_deg <= 90 || p.lie_angle_deg >= 180)
    bad_param("lie_angle_deg must lie between 90 and 180 degrees");
  if (p.blade_height / 2 >= 0.9 * p.hosel_radius)
    bad_param("hosel_radius must exceed 0.55 x blade_height, or the hosel bend folds onto itself");
  if (p.toe_round >= p.blade_length) bad_param("toe_round must be shorter than blade_length");
  if (p.blade_curve > p.blade_length / 4) bad_param("blade_curve must be at most a quarter of blade_length");
  if (p.station_spacing > std::min(p.blade_thickness, p.toe_round / 4))
    bad_param("station_spacing must be at most blade_thickness and a quarter of toe_round");
  if (p.section_points < 8 || p.section_points > 1000) bad_param("section_points must be 8 to 1000");
}

nlohmann::json to_json(const StickParams& params) {
  nlohmann::json j = nlohmann::json::object();
  for (const DoubleField& f : kDoubleFields) j[f.name] = params.*f.member;
  j[kSectionPoints] = params.section_points;
  return j;
}

StickParams stick_params_from_json(const nlohmann::json& json) {
  if (!json.is_object()) bad_param("expected a JSON object of named numbers");
  StickParams p;
  for (const auto& item : json.items()) {
    const std::string& key = item.key();  // not a structured binding: clang 14 cannot capture one
    const nlohmann::json& value = item.value();
    if (key == kSectionPoints) {
      if (!value.is_number_integer()) bad_param(std::string(kSectionPoints) + " must be an integer");
      p.section_points = value.get<int>();
      continue;
    }
    const auto* field = std::find_if(std::begin(kDoubleFields), std::end(kDoubleFields),
                                     [&](const DoubleField& f) { return key == f.name; });
    if (field == std::end(kDoubleFields)) {
      std::string known;
      for (const DoubleField& f : kDoubleFields) known += std::string(" ") + f.name;
      bad_param("unknown key \"" + key + "\"; known keys:" + known + " " + kSectionPoints);
    }
    if (!value.is_number()) bad_param(key + " must be a number");
    p.*field->member = value.get<double>();
  }
  return p;
}

StickParams read_stick_params(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open");
  try {
    return stick_params_from_json(nlohmann::json::parse(in));
  } catch (const nlohmann::json::exception& e) {
    throw FileError(path, json_problem(e));
  } catch (const TemplateError& e) {
    throw FileError(path, e.what());
  }
}

TriangleMesh make_procedural_stick(const StickParams& p) {
  validate(p);
  const double turn = (180.0 - p.lie_angle_deg) * std::numbers::pi / 180.0;
  const double heel = p.shaft_length + p.hosel_radius * turn;
  const Path path{p.shaft_length, heel, heel + p.blade_length, p.hosel_radius, turn};
  const Section shaft{p.shaft_width / 2, p.shaft_depth / 2, p.shaft_corner_radius};
  const Section hosel{p.hosel_width / 2, p.hosel_depth / 2,
                      std::min(p.shaft_corner_radius, 0.45 * std::min(p.hosel_width, p.hosel_depth))};
  const Section blade{p.blade_height / 2, p.blade_thickness / 2, p.blade_corner_radius};
  const double toe_start = path.toe - p.toe_round;

  const auto section_at = [&](double s) {
    if (s <= p.shaft_length) return lerp(shaft, hosel, smoothstep((s - (p.shaft_length - p.taper_length)) / p.taper_length));
    Section sec = lerp(hosel, blade, smoothstep((s - p.shaft_length) / (heel - p.shaft_length)));
    if (s > toe_start) {
      // The toe's outline in the stick plane is a quarter ellipse closing at the tip; the
      // thickness closes too, later (fourth root), so the tip is a smooth rounded nose: a
      // sharp rim there would become a tiny feature loop that the remesher folds.
      const double u = std::min((s - toe_start) / p.toe_round, 1.0);
      const double w = std::sqrt(std::sqrt(std::max(0.0, 1 - u * u)));
      sec.a = blade.a * w * w;
      sec.b = blade.b * w;
    }
    return sec;
  };

  // Stations: uniform up to the toe, then uniform in the toe ellipse's angle so that its steep
  // end is sampled as finely as the rest. The last station is the tip itself.
  std::vector<double> stations;
  const auto uniform = static_cast<int>(std::ceil(toe_start / p.station_spacing));
  for (int i = 0; i < uniform; ++i) stations.push_back(toe_start * i / uniform);
  const double outline = std::numbers::pi / 2 * std::max(p.toe_round, blade.a);
  const auto round_steps = std::max(4, static_cast<int>(std::ceil(outline / p.station_spacing)));
  for (int i = 0; i < round_steps; ++i)
    stations.push_back(toe_start + p.toe_round * std::sin(std::numbers::pi / 2 * i / round_steps));

  const Vec3 across(0, 0, 1);
  const int m = p.section_points;
  TriangleMesh mesh;
  mesh.vertices.reserve(stations.size() * m + 2);
  for (double s : stations) {
    const Section sec = section_at(s);
    if (s > p.shaft_length && s < heel && sec.a >= 0.95 * p.hosel_radius)
      bad_param("hosel_radius is too small for the section passing the hosel");
    const Vec3 t = path.tangent(s);
    const Vec3 in_plane = across.cross(t);
    // The blade curve: a sideways bow, zero with zero slope at the heel and the toe.
    const double bow = s > heel ? p.blade_curve * std::pow(std::sin(std::numbers::pi * (s - heel) / p.blade_length), 2) : 0.0;
    const Vec3 c = path.centre(s) + bow * across;
    for (int j = 0; j < m; ++j) {
      const Eigen::Vector2d q = section_point(sec, static_cast<double>(j) / m);
      mesh.vertices.push_back(c + q.x() * in_plane + q.y() * across);
    }
  }
  const auto ring = [m](std::size_t i, int j) { return static_cast<std::int32_t>(i * m + (j % m)); };
  const std::size_t n = stations.size();
  for (std::size_t i = 0; i + 1 < n; ++i)
    for (int j = 0; j < m; ++j) {
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  // A flat cap at the butt, fanned from its centre (the remesher evens it out), and the tip.
  const auto butt = static_cast<std::int32_t>(mesh.vertices.size());
  mesh.vertices.push_back(path.centre(stations.front()));
  const auto tip = static_cast<std::int32_t>(mesh.vertices.size());
  mesh.vertices.push_back(path.centre(path.toe));
  for (int j = 0; j < m; ++j) {
    mesh.triangles.push_back({butt, ring(0, j), ring(0, j + 1)});
    mesh.triangles.push_back({tip, ring(n - 1, j + 1), ring(n - 1, j)});
  }
  if (enclosed_volume(mesh) < 0)
    for (Triangle& t : mesh.triangles) std::swap(t[1], t[2]);
  return mesh;
}

}  // namespace sb
