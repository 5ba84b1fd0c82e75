// A procedural hockey stick: one closed tube swept along a planar path (shaft, hosel arc,
// blade) whose cross-section morphs from the shaft's rounded rectangle into the blade's tall
// thin one. Sampled finely; remesh it before tetrahedralizing.
//
// Frame of the result: the butt end sits at the origin, the shaft runs along +x, the stick
// plane is the x-y plane (the blade turns toward -y) and the blade curve bows toward +z.
#pragma once

#include "geometry/types.h"

#include <nlohmann/json_fwd.hpp>

#include <filesystem>

namespace sb {

// Lengths in meters, angles in degrees. Defaults: a senior stick within NHL limits (shaft at
// most 1.60 m, about 30 x 20 mm; blade at most 0.3175 m long, 0.051 to 0.076 m high, curve at
// most 0.019 m).
struct StickParams {
  double shaft_length = 1.45;          // butt to the start of the hosel arc
  double shaft_width = 0.030;          // in the stick plane
  double shaft_depth = 0.020;          // across the stick plane
  double shaft_corner_radius = 0.005;
  double taper_length = 0.25;          // the last part of the shaft narrows toward the hosel
  double hosel_width = 0.024;
  double hosel_depth = 0.016;
  double hosel_radius = 0.08;          // bend radius of the centre line at the hosel
  double lie_angle_deg = 135.0;        // angle between shaft and blade
  double blade_length = 0.29;          // heel (end of the hosel arc) to toe
  double blade_height = 0.065;         // in the stick plane
  double blade_thickness = 0.008;      // across the stick plane
  double blade_corner_radius = 0.0035;
  double blade_curve = 0.012;          // largest distance of the blade from its heel-toe chord
  double toe_round = 0.03;             // length over which the blade closes, rounded, at the toe
  // Sampling of the sweep (the remesher replaces it).
  double station_spacing = 0.004;
  int section_points = 48;
};

// Throws TemplateError naming the first parameter that makes no stick.
void validate(const StickParams& params);

nlohmann::json to_json(const StickParams& params);
// Keys missing from `json` keep their defaults; an unknown key or a non-number is an error.
StickParams stick_params_from_json(const nlohmann::json& json);
// Reads a JSON file of StickParams keys; throws FileError.
StickParams read_stick_params(const std::filesystem::path& path);

// A closed, outward-oriented surface of genus 0.
TriangleMesh make_procedural_stick(const StickParams& params);

}  // namespace sb
