#include <stdexcept>

#include "compute_shaders/curve_ransac.h"
#include "embedded_shaders.h"
#include "reconstruction/curve_ransac.h"
#include "runtime/batch.h"

namespace sb {

GpuCurveRansac::GpuCurveRansac(gpu::Context& context, CurveRansacOptions options, bool read_back_scores)
    : CurveRansacStage(options),
      context_(context),
      score_(context, {shaders::curve_ransac(), 5, sizeof(CurveRansacPush), CURVE_WORKGROUP}),
      select_(context, {shaders::curve_ransac_select(), 5, sizeof(CurveRansacPush), CURVE_WORKGROUP}),
      read_back_scores_(read_back_scores) {}

void GpuCurveRansac::choose(const CurveProblem& problem, CurveRansacResult& result) {
  if (problem.point_count() >= CURVE_MAX_POINTS) throw std::invalid_argument("gpu curve ransac: too many points");
  const auto hypotheses = static_cast<std::uint32_t>(problem.hypotheses());
  const std::uint32_t groups = (hypotheses + CURVE_WORKGROUP - 1) / CURVE_WORKGROUP;
  gpu::Buffer& points = gpu::ensure_capacity(context_, points_, problem.data.size() * sizeof(float));
  gpu::Buffer& samples = gpu::ensure_capacity(context_, samples_, problem.samples.size() * sizeof(std::uint32_t));
  gpu::Buffer& scores = gpu::ensure_capacity(context_, scores_, std::size_t{hypotheses} * sizeof(std::uint32_t));
  gpu::Buffer& partials = gpu::ensure_capacity(context_, partials_, std::size_t{groups} * 2 * sizeof(std::uint32_t));
  gpu::Buffer& winner = gpu::ensure_capacity(context_, result_, CURVE_RESULT_WORDS * sizeof(std::uint32_t));
  const CurveRansacPush push{static_cast<std::uint32_t>(problem.point_count()), hypotheses, problem.tolerance_squared,
                             problem.min_determinant, groups};
  std::vector<std::uint32_t> words(CURVE_RESULT_WORDS);
  gpu::Batch batch(context_);
  batch.upload<float>(points, problem.data)
      .upload<std::uint32_t>(samples, problem.samples)
      .dispatch_1d(score_, {points, samples, scores, partials, winner}, push, hypotheses, "curve_score")
      .dispatch_1d(select_, {points, samples, scores, partials, winner}, push, CURVE_WORKGROUP, "curve_select")
      .download(winner, words);
  if (read_back_scores_) {
    result.scores.resize(hypotheses);
    batch.download(scores, result.scores);
  }
  const gpu::BatchTimings timings = batch.submit();
  if (timings.gpu_timestamps) result.gpu_ms = timings.total_gpu_ms();
  result.best_hypothesis = static_cast<int>(words[CURVE_RESULT_HYPOTHESIS]);
  result.best_inliers = words[CURVE_RESULT_INLIERS];
  result.best_sample.assign(words.begin() + CURVE_RESULT_SAMPLE, words.begin() + CURVE_RESULT_SAMPLE + CURVE_SAMPLE_SIZE);
}

}  // namespace sb
