#include <algorithm>
#include <stdexcept>

#include "compute_shaders/curve_ransac.h"
#include "embedded_shaders.h"
#include "reconstruction/curve_ransac.h"
#include "runtime/batch.h"

namespace sb {

GpuCurveRansac::GpuCurveRansac(gpu::Context& context, CurveRansacOptions options, bool read_back_scores)
    : CurveRansacStage(options),
      context_(context),
      draw_(context, {shaders::curve_ransac_draw(), CURVE_BINDINGS, sizeof(CurveRansacPush), CURVE_WORKGROUP}),
      score_(context, {shaders::curve_ransac(), CURVE_BINDINGS, sizeof(CurveRansacPush), CURVE_WORKGROUP}),
      select_(context, {shaders::curve_ransac_select(), CURVE_BINDINGS, sizeof(CurveRansacPush), CURVE_WORKGROUP}),
      read_back_scores_(read_back_scores) {}

gpu::Buffer& GpuCurveRansac::record(gpu::Batch& batch, gpu::Buffer& points, gpu::Buffer& count, std::size_t max_points) {
  if (max_points >= CURVE_MAX_POINTS) throw std::invalid_argument("gpu curve ransac: too many points");
  const auto hypotheses = static_cast<std::uint32_t>(std::max(0, options().hypotheses));
  const std::uint32_t groups = (hypotheses + CURVE_WORKGROUP - 1) / CURVE_WORKGROUP;
  gpu::Buffer& samples =
      gpu::ensure_capacity(context_, samples_, std::size_t{hypotheses} * CURVE_SAMPLE_SIZE * sizeof(std::uint32_t));
  gpu::Buffer& scores = gpu::ensure_capacity(context_, scores_, std::size_t{hypotheses} * sizeof(std::uint32_t));
  gpu::Buffer& partials = gpu::ensure_capacity(context_, partials_, std::size_t{groups} * 2 * sizeof(std::uint32_t));
  gpu::Buffer& winner = gpu::ensure_capacity(context_, result_, CURVE_RESULT_WORDS * sizeof(std::uint32_t));
  const std::uint64_t seed = options().seed;
  const CurveRansacPush push{hypotheses, curve_tolerance_squared(options()), kCurveMinDeterminant, groups,
                             static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)};
  const std::initializer_list<std::reference_wrapper<gpu::Buffer>> bindings = {points, samples, scores,
                                                                               partials, winner, count};
  batch.dispatch_1d(draw_, bindings, push, hypotheses, "curve_draw")
      .dispatch_1d(score_, bindings, push, hypotheses, "curve_score")
      .dispatch_1d(select_, bindings, push, CURVE_WORKGROUP, "curve_select");
  return winner;
}

CurveChoice GpuCurveRansac::choice(const std::vector<std::uint32_t>& words) {
  CurveChoice c;
  c.hypothesis = static_cast<int>(words.at(CURVE_RESULT_HYPOTHESIS));
  c.inliers = words.at(CURVE_RESULT_INLIERS);
  c.sample.assign(words.begin() + CURVE_RESULT_SAMPLE, words.begin() + CURVE_RESULT_SAMPLE + CURVE_SAMPLE_SIZE);
  return c;
}

void GpuCurveRansac::choose(const CurveProblem& problem, CurveRansacResult& result) {
  const std::vector<std::uint32_t> count_word = {static_cast<std::uint32_t>(problem.point_count())};
  gpu::Buffer& points = gpu::ensure_capacity(context_, points_, problem.data.size() * sizeof(float));
  gpu::Buffer& count = gpu::ensure_capacity(context_, count_, sizeof(std::uint32_t));
  std::vector<std::uint32_t> words(CURVE_RESULT_WORDS);
  gpu::Batch batch(context_);
  batch.upload<float>(points, problem.data).upload<std::uint32_t>(count, count_word);
  batch.download(record(batch, points, count, problem.point_count()), words);
  if (read_back_scores_) {
    result.scores.resize(problem.hypotheses());
    batch.download(*scores_, result.scores);
  }
  const gpu::BatchTimings timings = batch.submit();
  CurveChoice chosen = choice(words);
  if (timings.gpu_timestamps) chosen.gpu_ms = timings.total_gpu_ms();
  result.take(chosen);
}

}  // namespace sb
