// Ray-cast rendering of textured triangle meshes with Embree: the camera images of a synthetic
// shot. Lambert shading, a procedural texture fixed to each surface (so stereo can match it),
// several jittered samples per pixel and sensor noise; deterministic for a given seed.
#pragma once

#include "geometry/types.h"

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace sb::synth {

// Pinhole camera without distortion: pixel ~ K (R x + t) with (R, t) = world_to_camera.
struct PinholeCamera {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  RigidPose world_to_camera;
  int width = 672;
  int height = 608;
};

// How a surface looks: a base albedo modulated by 3D value noise of the given feature size.
struct SurfaceLook {
  double albedo = 0.5;
  double texture_contrast = 0.5;  // 0: flat colour, 1: albedo swings fully
  double texture_scale_m = 0.01;  // feature size of the texture
  std::uint32_t texture_seed = 1;
};

// A mesh to draw. `texture_space` gives each vertex the point at which the texture is looked
// up (its rest position, so the pattern moves and bends with the surface); empty = its
// position. `label` is written to RenderedView::labels where the mesh is seen (0 = nothing).
struct RenderMesh {
  const TriangleMesh* mesh = nullptr;
  const std::vector<Vec3>* texture_space = nullptr;
  SurfaceLook look;
  std::uint8_t label = 1;
};

struct RenderOptions {
  int samples_per_pixel = 4;
  double noise_sigma = 2.0;  // sensor noise, in grey levels
  double ambient = 0.35;     // share of light that does not depend on the surface normal
  Vec3 light_direction = Vec3(0.4, -0.5, 0.8);  // towards the light (above the rink), world frame
  std::uint64_t seed = 1;
};

struct RenderedView {
  cv::Mat image;   // CV_8UC1 grey
  cv::Mat labels;  // CV_8UC1, label of the mesh hit by the pixel's centre ray
};

// Light reaching each pixel before the sensor: the mean of the samples, in grey levels.
struct RadianceView {
  cv::Mat radiance;  // CV_32FC1
  cv::Mat labels;    // CV_8UC1
};

class RayRenderer {
 public:
  RayRenderer();
  ~RayRenderer();
  RayRenderer(const RayRenderer&) = delete;
  RayRenderer& operator=(const RayRenderer&) = delete;

  // Replaces the scene; the meshes and texture spaces must outlive the next render() calls.
  void set_scene(std::span<const RenderMesh> meshes);
  // Renders with up to `threads` threads; the result does not depend on the thread count.
  RenderedView render(const PinholeCamera& camera, const RenderOptions& options, int threads = 0) const;
  // The same without the sensor (no noise, no quantization), so that several instants of an
  // exposure can be averaged into one motion-blurred image by to_sensor_image().
  RadianceView render_radiance(const PinholeCamera& camera, const RenderOptions& options, int threads = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Adds Gaussian sensor noise (seeded per pixel) and quantizes to 8 bits.
cv::Mat to_sensor_image(const cv::Mat& radiance, double noise_sigma, std::uint64_t seed);

// 3D value noise in [0, 1], smooth, deterministic; two octaves.
double texture_noise(const Vec3& p, std::uint32_t seed);

}  // namespace sb::synth
