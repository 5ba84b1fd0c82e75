// RANSAC fit of a 3D quadratic curve to the medial axis: x(s) = a + b u + c u^2 with
// u = (s - centre) / half_length over the axial positions s. 6 points a hypothesis, 30,000
// hypotheses, each drawn from a counter-based generator (Philox4x32-10 keyed by the seed,
// draw_curve_sample) so that hypothesis h is the same wherever it is drawn: the CPU stage draws
// on the host, the GPU stage on the device. Inliers counted, the best (most inliers, ties to the
// lowest hypothesis index) refitted by least squares on its inliers, on the host for both. The
// GPU stage draws, scores and picks the best on the device (compute_shaders/curve_ransac_draw.comp,
// curve_ransac.comp, curve_ransac_select.comp) and reads back only the winner.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geometry/types.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

namespace sb {

namespace gpu {
class Batch;
}

struct CurveRansacOptions {
  int hypotheses = 30000;
  double inlier_distance = 0.004;  // m
  std::uint64_t seed = 1;
  std::size_t min_inliers = 6;     // fewer for the best hypothesis: the frame fails
};

struct QuadraticCurve {
  Vec3 a = Vec3::Zero(), b = Vec3::Zero(), c = Vec3::Zero();  // in u, around `origin`
  Vec3 origin = Vec3::Zero();
  double centre = 0, half_length = 1;  // u = (s - centre) / half_length
  Vec3 at(double s) const {
    const double u = (s - centre) / half_length;
    return origin + a + b * u + c * (u * u);
  }
};

// The winner of a RANSAC scored elsewhere: on the device, in another stage's submission
// (GpuMedialAxis), from the same points.
struct CurveChoice {
  int hypothesis = -1;
  std::uint32_t inliers = 0;
  std::vector<std::uint32_t> sample;  // its 6 point indices, in draw order
  std::optional<double> gpu_ms;
};

struct CurveRansacResult {
  bool ok = false;
  std::string failure;
  QuadraticCurve curve;
  int best_hypothesis = -1;
  std::uint32_t best_inliers = 0;          // of the winning hypothesis
  std::vector<std::uint32_t> best_sample;  // its 6 point indices, in draw order
  std::vector<std::uint32_t> inliers;      // of the refitted curve
  double rmse = 0;                         // refitted curve over its inliers (m)
  // Inlier count per hypothesis: always on the CPU; on the GPU only with read_back_scores.
  std::vector<std::uint32_t> scores;
  double wall_ms = 0;
  std::optional<double> gpu_ms;
  // best_hypothesis, best_inliers, best_sample and gpu_ms from a winner picked on the device.
  void take(const CurveChoice& chosen);
};

// What a curve RANSAC of these options scores with (CurveProblem's, and the device's push constants).
float curve_tolerance_squared(const CurveRansacOptions& options);
inline constexpr float kCurveMinDeterminant = 1e-6f;
inline constexpr double kCurveMinHalfLength = 1e-6;  // m: u's scale on a very short axis

// The problem both stages see: centred float data and the hypotheses' samples.
struct CurveProblem {
  std::vector<float> data;              // (u, x, y, z) per point
  std::size_t hypothesis_count = 0;     // 0 on fewer than 6 points
  std::vector<std::uint32_t> samples;   // 6 distinct indices per hypothesis, where drawn on the host
  std::uint64_t seed = 0;
  Vec3 origin = Vec3::Zero();
  double centre = 0, half_length = 1;
  float tolerance_squared = 0, min_determinant = 0;
  std::size_t point_count() const { return data.size() / 4; }
  std::size_t hypotheses() const { return hypothesis_count; }
};
// draw_samples: false where the device draws them.
CurveProblem make_curve_problem(const std::vector<double>& s, const std::vector<Vec3>& points,
                                const CurveRansacOptions& options, bool draw_samples = true);
// Hypothesis h's 6 distinct indices below point_count (at least 6), into `out`, by the rule of
// compute_shaders/curve_ransac.h.
void draw_curve_sample(std::uint64_t seed, std::uint32_t hypothesis, std::uint32_t point_count, std::uint32_t* out);
// The score of hypothesis h, exactly as the shader computes it.
std::uint32_t score_curve_hypothesis(const CurveProblem& problem, std::size_t h);

class CurveRansacStage {
 public:
  explicit CurveRansacStage(CurveRansacOptions options) : options_(options) {}
  virtual ~CurveRansacStage() = default;
  // s: axial positions, points: medial points (camera frame), one per s. chosen: the winner
  // already picked from these points (CurveChoice); then only the refit runs here.
  CurveRansacResult run(const std::vector<double>& s, const std::vector<Vec3>& points,
                        const std::optional<CurveChoice>& chosen = std::nullopt);
  const CurveRansacOptions& options() const { return options_; }

 protected:
  // Scores the problem's hypotheses (at least one, on at least 6 points) and sets the winner:
  // best_hypothesis, best_inliers, best_sample; also scores where kept, and gpu_ms.
  virtual void choose(const CurveProblem& problem, CurveRansacResult& result) = 0;
  // Whether choose() draws the samples itself (then the problem comes without them).
  virtual bool draws_samples() const { return false; }

 private:
  CurveRansacOptions options_;
};

class CpuCurveRansac final : public CurveRansacStage {
 public:
  explicit CpuCurveRansac(CurveRansacOptions options = {}) : CurveRansacStage(options) {}

 protected:
  void choose(const CurveProblem& problem, CurveRansacResult& result) override;
};

// One submission a call: the points up, the samples drawn there, the winner's
// CURVE_RESULT_WORDS back (and every hypothesis' score where `read_back_scores`: parity tests).
class GpuCurveRansac final : public CurveRansacStage {
 public:
  explicit GpuCurveRansac(gpu::Context& context, CurveRansacOptions options = {}, bool read_back_scores = false);
  // The draw, the scores and the choice recorded into `batch`, for the points in `points`
  // (vec4 (u, x, y, z), centred as make_curve_problem does), as many as `count` holds (a uint
  // on the device, at most max_points): the buffer of the winner's CURVE_RESULT_WORDS.
  gpu::Buffer& record(gpu::Batch& batch, gpu::Buffer& points, gpu::Buffer& count, std::size_t max_points);
  // The winner from those words (what record()'s buffer held once its batch ran).
  static CurveChoice choice(const std::vector<std::uint32_t>& words);

 protected:
  void choose(const CurveProblem& problem, CurveRansacResult& result) override;
  bool draws_samples() const override { return true; }

 private:
  gpu::Context& context_;
  gpu::ComputePipeline draw_, score_, select_;
  bool read_back_scores_;
  std::optional<gpu::Buffer> points_, count_, samples_, scores_, partials_, result_;
};

}  // namespace sb
