#include "synth/ray_renderer.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace {

// An axis-aligned box as 12 outward triangles.
sb::TriangleMesh box(const sb::Vec3& lo, const sb::Vec3& hi) {
  sb::TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  }
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

sb::synth::PinholeCamera small_camera() {
  sb::synth::PinholeCamera cam;
  cam.width = 160;
  cam.height = 120;
  cam.K << 150, 0, 80, 0, 150, 60, 0, 0, 1;
  return cam;  // at the origin looking down +z
}

}  // namespace

TEST(RayRenderer, BoxCoversWhereItProjectsAndIsTextured) {
  const sb::TriangleMesh near_box = box({-0.2, -0.1, 1.0}, {0.2, 0.1, 1.2});
  const sb::TriangleMesh wall = box({-5, -5, 3.0}, {5, 5, 3.1});
  sb::synth::RayRenderer renderer;
  std::vector<sb::synth::RenderMesh> scene = {{&near_box, nullptr, {}, 1}, {&wall, nullptr, {}, 2}};
  renderer.set_scene(scene);
  // Lit from the camera side, so the face seen is not in shadow.
  const auto view = renderer.render(small_camera(), {.noise_sigma = 0.0, .light_direction = sb::Vec3(0.2, -0.3, -1.0)});
  // Front face z = 1.0: u in 80 +- 150*0.2 = [50, 110], v in 60 +- 15 = [45, 75].
  EXPECT_EQ(view.labels.at<std::uint8_t>(60, 80), 1);
  EXPECT_EQ(view.labels.at<std::uint8_t>(60, 40), 2);
  EXPECT_EQ(view.labels.at<std::uint8_t>(30, 80), 2);
  const int box_pixels = cv::countNonZero(view.labels == 1);
  EXPECT_NEAR(box_pixels, 60 * 30, 60 * 30 * 0.1);
  cv::Scalar mean, stddev;
  cv::meanStdDev(view.image(cv::Rect(55, 48, 50, 24)), mean, stddev);
  EXPECT_GT(stddev[0], 8.0) << "the texture must give stereo something to match";
  EXPECT_GT(mean[0], 20.0);
}

TEST(RayRenderer, DeterministicWhateverTheThreadCount) {
  const sb::TriangleMesh b = box({-0.2, -0.1, 1.0}, {0.2, 0.1, 1.2});
  sb::synth::RayRenderer renderer;
  std::vector<sb::synth::RenderMesh> scene = {{&b, nullptr, {}, 1}};
  renderer.set_scene(scene);
  const auto one = renderer.render(small_camera(), {.seed = 7}, 1);
  const auto three = renderer.render(small_camera(), {.seed = 7}, 3);
  const auto other_seed = renderer.render(small_camera(), {.seed = 8}, 3);
  EXPECT_EQ(cv::norm(one.image, three.image, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(one.image, other_seed.image, cv::NORM_INF), 0.0) << "noise must follow the seed";
}

TEST(RayRenderer, TextureMovesWithTextureSpace) {
  // The same box shifted sideways, with its texture space kept at the rest position, must show
  // the same pattern shifted: compare a patch of the front face.
  const sb::TriangleMesh rest = box({-0.2, -0.1, 1.0}, {0.2, 0.1, 1.2});
  sb::TriangleMesh moved = rest;
  for (auto& v : moved.vertices) v.x() += 0.02;  // 3 pixels at z = 1
  sb::synth::RayRenderer renderer;
  std::vector<sb::synth::RenderMesh> a = {{&rest, nullptr, {}, 1}};
  renderer.set_scene(a);
  const auto va = renderer.render(small_camera(), {.samples_per_pixel = 1, .noise_sigma = 0});
  std::vector<sb::synth::RenderMesh> b = {{&moved, &rest.vertices, {}, 1}};
  renderer.set_scene(b);
  const auto vb = renderer.render(small_camera(), {.samples_per_pixel = 1, .noise_sigma = 0});
  const double diff = cv::norm(va.image(cv::Rect(60, 50, 30, 20)), vb.image(cv::Rect(63, 50, 30, 20)), cv::NORM_L1) / 600.0;
  EXPECT_LT(diff, 3.0) << "mean grey difference of the shifted patch";
}
