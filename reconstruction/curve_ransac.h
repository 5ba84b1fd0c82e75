// RANSAC fit of a 3D quadratic curve to the medial axis: x(s) = a + b u + c u^2 with
// u = (s - centre) / half_length over the axial positions s. 6 points a hypothesis, 30,000
// hypotheses drawn on the CPU (std::mt19937_64 from a seed) and shared by both stages,
// inliers counted, the best (most inliers, ties to the lowest hypothesis index) refitted by
// least squares on its inliers, on the host for both. The GPU stage uploads the samples, scores
// them and picks the best on the device (compute_shaders/curve_ransac.comp,
// curve_ransac_select.comp) and reads back only the winner.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geometry/types.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

namespace sb {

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
};

// The problem both stages see: centred float data and the drawn samples.
struct CurveProblem {
  std::vector<float> data;              // (u, x, y, z) per point
  std::vector<std::uint32_t> samples;   // 6 distinct indices per hypothesis
  Vec3 origin = Vec3::Zero();
  double centre = 0, half_length = 1;
  float tolerance_squared = 0, min_determinant = 0;
  std::size_t point_count() const { return data.size() / 4; }
  std::size_t hypotheses() const;  // samples.size() / CURVE_SAMPLE_SIZE
};
CurveProblem make_curve_problem(const std::vector<double>& s, const std::vector<Vec3>& points,
                                const CurveRansacOptions& options);
// The score of hypothesis h, exactly as the shader computes it.
std::uint32_t score_curve_hypothesis(const CurveProblem& problem, std::size_t h);

class CurveRansacStage {
 public:
  explicit CurveRansacStage(CurveRansacOptions options) : options_(options) {}
  virtual ~CurveRansacStage() = default;
  // s: axial positions, points: medial points (camera frame), one per s.
  CurveRansacResult run(const std::vector<double>& s, const std::vector<Vec3>& points);
  const CurveRansacOptions& options() const { return options_; }

 protected:
  // Scores the problem's hypotheses (at least one, on at least 6 points) and sets the winner:
  // best_hypothesis, best_inliers, best_sample; also scores where kept, and gpu_ms.
  virtual void choose(const CurveProblem& problem, CurveRansacResult& result) = 0;

 private:
  CurveRansacOptions options_;
};

class CpuCurveRansac final : public CurveRansacStage {
 public:
  explicit CpuCurveRansac(CurveRansacOptions options = {}) : CurveRansacStage(options) {}

 protected:
  void choose(const CurveProblem& problem, CurveRansacResult& result) override;
};

// One submission a call: the points and samples up, the winner's CURVE_RESULT_WORDS back (and
// every hypothesis' score where `read_back_scores`: parity tests).
class GpuCurveRansac final : public CurveRansacStage {
 public:
  explicit GpuCurveRansac(gpu::Context& context, CurveRansacOptions options = {}, bool read_back_scores = false);

 protected:
  void choose(const CurveProblem& problem, CurveRansacResult& result) override;

 private:
  gpu::Context& context_;
  gpu::ComputePipeline score_, select_;
  bool read_back_scores_;
  std::optional<gpu::Buffer> points_, samples_, scores_, partials_, result_;
};

}  // namespace sb
