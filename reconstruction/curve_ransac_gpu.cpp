#include "compute_shaders/curve_ransac.h"
#include "embedded_shaders.h"
#include "reconstruction/curve_ransac.h"
#include "runtime/batch.h"

namespace sb {

GpuCurveRansac::GpuCurveRansac(gpu::Context& context, CurveRansacOptions options, std::uint32_t workgroup_size)
    : CurveRansacStage(options),
      context_(context),
      pipeline_(context, {shaders::curve_ransac(), 3, sizeof(CurveScorePush), workgroup_size}) {}

std::vector<std::uint32_t> GpuCurveRansac::score(const CurveProblem& problem, std::optional<double>& gpu_ms) {
  const std::size_t hypotheses = problem.samples.size() / CURVE_SAMPLE_SIZE;
  if (hypotheses == 0) return {};
  gpu::Buffer& pb = gpu::ensure_capacity(context_, points_, problem.data.size() * sizeof(float));
  gpu::Buffer& sb_ = gpu::ensure_capacity(context_, samples_, problem.samples.size() * sizeof(std::uint32_t));
  gpu::Buffer& out = gpu::ensure_capacity(context_, scores_, hypotheses * sizeof(std::uint32_t));
  const CurveScorePush push{static_cast<std::uint32_t>(problem.data.size() / 4), static_cast<std::uint32_t>(hypotheses),
                            problem.tolerance_squared, problem.min_determinant};
  std::vector<std::uint32_t> scores(hypotheses);
  const gpu::BatchTimings timings = gpu::Batch(context_)
                                        .upload<float>(pb, problem.data)
                                        .upload<std::uint32_t>(sb_, problem.samples)
                                        .dispatch_1d(pipeline_, {pb, sb_, out}, push, push.hypotheses, "curve_score")
                                        .download(out, scores)
                                        .submit();
  if (timings.gpu_timestamps) gpu_ms = timings.total_gpu_ms();
  return scores;
}

}  // namespace sb
