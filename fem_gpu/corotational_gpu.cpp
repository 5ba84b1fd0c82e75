#include "fem_gpu/corotational_gpu.h"

#include "compute_shaders/fem.h"
#include "embedded_shaders.h"
#include "runtime/batch.h"
#include "runtime/context.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>

namespace sb::fem {

struct GpuCorotationalSolver::Round {
  std::uint32_t method = FEM_METHOD_PCG;
  std::uint32_t iterations = 0;
  std::uint32_t index = 0;           // within its submit: where its stats go
  std::uint32_t history_offset = 0;  // 0: no Lanczos history
  bool reset_rotations = false;
  bool continue_direction = false;
  std::uint32_t rotation_refresh_every = 0;  // in fem_iterate; 0: never
  float stop_residual_sq = 0.0f;
  bool coarse = false;  // PCG with the coarse level (never for the spectrum estimate)
};

namespace {

constexpr std::uint32_t kPerItemWorkgroup = 64;  // per-tet and per-vertex kernels

using Vec4f = std::array<float, 4>;

Vec4f vec4(const Vec3& v, double w = 0.0) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()), static_cast<float>(w)};
}

// Stats floats: the carried state, FEM_STATS_PER_ROUND per round of a submit, the Lanczos history.
std::uint32_t history_offset(const GpuSolveOptions& o) {
  return FEM_STATS_PER_ROUND * static_cast<std::uint32_t>(o.rounds_per_submit + 1);
}
std::size_t stats_floats(const GpuSolveOptions& o) {
  return history_offset(o) + 2 * static_cast<std::size_t>(std::max(o.spectrum_iterations, 1));
}

void check(const GpuSolveOptions& o) {
  if (o.rotation_refresh_every < 0 || o.max_iterations < 0 || o.coarse_aggregates < 0 || o.rounds_per_submit < 1 ||
      o.rotation_iterations < 0 || o.start_rotation_iterations < 0 || o.spectrum_iterations < 2 ||
      !(o.tolerance >= 0.0) || !(o.lambda_max_margin >= 1.0) || !(o.lambda_min_fraction > 0.0) || !(o.max_step_m >= 0.0) ||
      !(o.step_tolerance_m >= 0.0) || o.stall_iterations < 1) {
    throw std::invalid_argument("fem gpu: invalid GpuSolveOptions");
  }
  if (!std::has_single_bit(o.workgroup_size)) {
    throw std::invalid_argument("fem gpu: the workgroup size must be a power of two");
  }
}

// lavapipe stops every loop of an invocation after 65,535 loop iterations counted over all the
// shader's loops. Invocation i of fem_iterate runs, per iteration, two tet passes over its own
// tets (plus the Mueller steps when refreshing), two gathers over its vertices' corners, four
// vertex loops (five with the coarse level, which adds its aggregates' members and its rows of
// the dense product), two tree reductions and the loop itself. lavapipe counts more than this
// estimate (fem_gpu/README.md, "Method"), so only 60% of the budget is used.
int round_iteration_limit(const TetMesh& mesh, const GpuSolveOptions& options,
                          std::span<const std::uint32_t> aggregate_offsets) {
  constexpr double kLoopBudget = 65535 * 0.6;
  const std::uint32_t wg = options.workgroup_size;
  const std::int64_t per_tet = 2 + options.rotation_iterations;
  // Chebyshev rounds restart its recurrence: they must not be shortened for a level they skip.
  const std::size_t aggregates =
      aggregate_offsets.empty() || options.method != GpuMethod::pcg ? 0 : aggregate_offsets.size() - 1;
  std::vector<std::int64_t> per_invocation(wg, 0);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    per_invocation[t % wg] += per_tet;
    for (std::int32_t v : mesh.tets[t]) per_invocation[static_cast<std::size_t>(v) % wg] += 2;
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) per_invocation[v % wg] += aggregates != 0 ? 5 : 4;
  for (std::size_t a = 0; a < aggregates; ++a) {
    per_invocation[a % wg] += aggregate_offsets[a + 1] - aggregate_offsets[a];
  }
  for (std::size_t row = 0; row < 2 * aggregates; ++row) {
    per_invocation[row % wg] += static_cast<std::int64_t>(2 * aggregates);
  }
  const double per_iteration = static_cast<double>(*std::max_element(per_invocation.begin(), per_invocation.end())) +
                               2.0 * std::bit_width(wg) + 1.0;
  return std::max(1, static_cast<int>(kLoopBudget / per_iteration) - 1);
}

}  // namespace

GpuCorotationalSolver::GpuCorotationalSolver(gpu::Context& context, TetMesh rest_mesh, Material material,
                                             GpuSolveOptions options)
    : context_(context),
      mesh_(std::move(rest_mesh)),
      rotations_(context, {shaders::fem_rotations(), FEM_BUFFER_COUNT, sizeof(FemPush), kPerItemWorkgroup}),
      preconditioner_(context, {shaders::fem_preconditioner(), FEM_BUFFER_COUNT, sizeof(FemPush), kPerItemWorkgroup}) {
  if (const auto problems = validate(mesh_); !problems.empty()) {
    throw FemError("fem: invalid tet mesh: " + join_problems(problems));
  }
  const LameParameters lame = lame_parameters(material);
  mu_ = static_cast<float>(lame.mu);
  lambda_ = static_cast<float>(lame.lambda);
  const std::size_t n = mesh_.vertices.size(), tets = mesh_.tets.size();
  if (4 * tets > std::numeric_limits<std::uint32_t>::max()) throw FemError("fem gpu: too many tets");

  std::vector<std::array<std::int32_t, 4>> tet_vertices(mesh_.tets.begin(), mesh_.tets.end());
  std::vector<Vec4f> rest(3 * tets);
  std::vector<std::uint32_t> offsets(n + 1, 0), corners(4 * tets);
  for (std::size_t t = 0; t < tets; ++t) {
    const Tet& tet = mesh_.tets[t];
    Eigen::Matrix3d dm;
    for (int k = 0; k < 3; ++k) dm.col(k) = mesh_.vertices[tet[k + 1]] - mesh_.vertices[tet[0]];
    const Eigen::Matrix3d inverse = dm.inverse();  // rows: the gradients g1, g2, g3 (as the CPU reference)
    for (int k = 0; k < 3; ++k) rest[3 * t + k] = vec4(inverse.row(k).transpose(), k == 0 ? dm.determinant() / 6.0 : 0.0);
    for (std::int32_t v : tet) ++offsets[v + 1];
  }
  for (std::size_t v = 0; v < n; ++v) offsets[v + 1] += offsets[v];
  std::vector<std::uint32_t> fill(offsets.begin(), offsets.end() - 1);
  for (std::size_t t = 0; t < tets; ++t) {  // tet-major: each vertex's corners in tet order
    for (std::uint32_t a = 0; a < 4; ++a) corners[fill[mesh_.tets[t][a]]++] = static_cast<std::uint32_t>(4 * t + a);
  }
  std::vector<std::array<Vec4f, 4>> identity(tets, {Vec4f{0, 0, 0, 1}, Vec4f{1, 0, 0, 0}, Vec4f{0, 1, 0, 0},
                                                    Vec4f{0, 0, 1, 0}});

  const std::size_t vec = sizeof(Vec4f);
  // The coarse buffers (14 to 17) get their sizes in set_options.
  const std::size_t sizes[FEM_BUFFER_COUNT] = {
      vec * tets,  3 * vec * tets, 4 * vec * tets, 4 * vec * tets, 4 * (n + 1), 4 * 4 * tets,
      4 * vec * n, 3 * vec * n,    vec * n,        vec * n,        vec * n,     vec * n,     4,
      vec * n,     vec,            vec,            vec,            vec};
  for (std::size_t size : sizes) buffers_.emplace_back(context_, size);
  // Device memory starts undefined and PCG's first direction is z + 0 * p: NaN garbage in p
  // would survive that product.
  for (int binding : {FEM_BINDING_CORNER_FORCE, FEM_BINDING_R, FEM_BINDING_P, FEM_BINDING_Z}) {
    const std::vector<std::byte> zeros(sizes[binding], std::byte{0});
    buffers_[binding].upload(std::span<const std::byte>(zeros));
  }
  buffers_[FEM_BINDING_TET_VERTICES].upload(std::span<const std::array<std::int32_t, 4>>(tet_vertices));
  buffers_[FEM_BINDING_TET_REST].upload(std::span<const Vec4f>(rest));
  buffers_[FEM_BINDING_TET_ROTATION].upload(std::span<const std::array<Vec4f, 4>>(identity));
  buffers_[FEM_BINDING_VERTEX_OFFSETS].upload(std::span<const std::uint32_t>(offsets));
  buffers_[FEM_BINDING_VERTEX_CORNERS].upload(std::span<const std::uint32_t>(corners));
  set_options(options);
}

GpuCorotationalSolver::~GpuCorotationalSolver() = default;

std::string GpuCorotationalSolver::name() const {
  return options_.method == GpuMethod::pcg ? "gpu-pcg" : "gpu-chebyshev";
}

void GpuCorotationalSolver::set_options(const GpuSolveOptions& options) {
  check(options);
  if (!iterate_ || iterate_->workgroup_size() != options.workgroup_size) {
    iterate_.emplace(context_, gpu::PipelineDesc{shaders::fem_iterate(), FEM_BUFFER_COUNT, sizeof(FemPush),
                                                 options.workgroup_size});
  }
  const std::size_t n = mesh_.vertices.size();
  const std::size_t aggregates = std::min<std::size_t>(static_cast<std::size_t>(options.coarse_aggregates), n / 16);
  coarse_ = CoarseLevel(mesh_, aggregates);
  if (!coarse_.empty()) {
    const std::vector<std::uint32_t> map = coarse_.gpu_map();
    buffers_[FEM_BINDING_COARSE_MAP] = gpu::Buffer(context_, map.size() * sizeof(std::uint32_t));
    buffers_[FEM_BINDING_COARSE_MAP].upload(std::span<const std::uint32_t>(map));
    buffers_[FEM_BINDING_COARSE_BASIS] = gpu::Buffer(context_, n * sizeof(Vec4f));
    buffers_[FEM_BINDING_COARSE_INVERSE] = gpu::Buffer(context_, 4 * aggregates * aggregates * 4 * sizeof(Vec4f));
    buffers_[FEM_BINDING_COARSE_VECTOR] = gpu::Buffer(context_, 4 * aggregates * sizeof(Vec4f));
  }
  max_round_iterations_ = round_iteration_limit(mesh_, options, coarse_.offsets());
  const std::size_t stats_bytes = stats_floats(options) * sizeof(float);
  if (buffers_[FEM_BINDING_STATS].size_bytes() < stats_bytes) {
    buffers_[FEM_BINDING_STATS] = gpu::Buffer(context_, stats_bytes);
    const std::vector<float> zeros(stats_floats(options), 0.0f);
    buffers_[FEM_BINDING_STATS].upload(std::span<const float>(zeros));
  }
  options_ = options;
}

void GpuCorotationalSolver::set_loads(std::span<const PositionConstraint> constraints,
                                      std::span<const NodalForce> forces) {
  const std::size_t n = mesh_.vertices.size();
  constraint_matrix_.assign(n, Eigen::Matrix3d::Zero());
  load_.assign(n, Vec3::Zero());
  for (const PositionConstraint& c : constraints) {
    const Eigen::Matrix3d projector =
        c.axis.isZero() ? Eigen::Matrix3d::Identity() : Eigen::Matrix3d(c.axis.normalized() * c.axis.normalized().transpose());
    constraint_matrix_[c.vertex] += c.weight * projector;
    load_[c.vertex] += c.weight * projector * c.target;
  }
  for (const NodalForce& f : forces) load_[f.vertex] += f.force;
  // The residual's scale: the pull of the loads on the rest shape, |W (t - X) + f| (translating
  // the whole problem does not change it, as |W t| would).
  double norm_sq = 0.0;
  for (std::size_t v = 0; v < n; ++v) norm_sq += (load_[v] - constraint_matrix_[v] * mesh_.vertices[v]).squaredNorm();
  load_norm_ = norm_sq > 0.0 ? std::sqrt(norm_sq) : 1.0;  // no loads: an absolute residual (N)
}

void GpuCorotationalSolver::set_reference(std::span<const Vec3> positions) {
  const std::size_t n = mesh_.vertices.size();
  std::vector<Vec4f> reference(n), correction(n);
  std::vector<std::array<Vec4f, 4>> packed(n);
  reference_.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    reference[v] = vec4(positions[v]);
    reference_[v] = Vec3(reference[v][0], reference[v][1], reference[v][2]);
    correction[v] = vec4(positions[v] - reference_[v]);  // what float rounding cut off x_ref
    const Eigen::Matrix3d& w = constraint_matrix_[v];
    packed[v] = {vec4(w.col(0)), vec4(w.col(1)), vec4(w.col(2)), vec4(load_[v] - w * reference_[v])};
  }
  buffers_[FEM_BINDING_X_REF].upload(std::span<const Vec4f>(reference));
  buffers_[FEM_BINDING_U].upload(std::span<const Vec4f>(correction));
  buffers_[FEM_BINDING_CONSTRAINT].upload(std::span<const std::array<Vec4f, 4>>(packed));
}

std::vector<Vec3> GpuCorotationalSolver::positions() const {
  const auto correction = buffers_[FEM_BINDING_U].download<Vec4f>(reference_.size());
  std::vector<Vec3> x(reference_.size());
  for (std::size_t v = 0; v < x.size(); ++v) {
    x[v] = reference_[v] + Vec3(correction[v][0], correction[v][1], correction[v][2]);
  }
  return x;
}

void GpuCorotationalSolver::set_coarse(std::span<const Vec3> positions) {
  const CoarseLevel::Factored factored =
      coarse_.factor(mesh_, positions, constraint_matrix_, LameParameters{lambda_, mu_});
  buffers_[FEM_BINDING_COARSE_BASIS].upload(std::span<const Vec4f>(factored.basis));
  buffers_[FEM_BINDING_COARSE_INVERSE].upload(std::span<const Vec4f>(factored.inverse));
}

void GpuCorotationalSolver::record_round(gpu::Batch& batch, const Round& round) {
  FemPush push{};
  push.tet_count = static_cast<std::uint32_t>(mesh_.tets.size());
  push.vertex_count = static_cast<std::uint32_t>(mesh_.vertices.size());
  push.method = round.method;
  push.max_iterations = round.iterations;
  push.round = round.index;
  push.history_offset = round.history_offset;
  push.rotation_iterations = static_cast<std::uint32_t>(round.reset_rotations ? options_.start_rotation_iterations
                                                                               : options_.rotation_iterations);
  push.reset_rotations = round.reset_rotations ? 1u : 0u;
  push.continue_direction = round.continue_direction ? 1u : 0u;
  push.rotation_refresh_every = round.rotation_refresh_every;
  push.mu = mu_;
  push.lambda = lambda_;
  push.stop_residual_sq = round.stop_residual_sq;
  // Only with the coarse level, which needs it: block-Jacobi PCG's steps move single vertices
  // and need no limit, and the spectrum estimate's Lanczos coefficients need the plain CG steps.
  push.max_step = round.coarse ? static_cast<float>(options_.max_step_m) : 0.0f;
  push.coarse_aggregates = round.coarse ? static_cast<std::uint32_t>(coarse_.aggregate_count()) : 0u;
  // Not for the spectrum estimate (no history offset): its Lanczos run must not stop early.
  push.stop_step = round.history_offset == 0 ? static_cast<float>(options_.step_tolerance_m) : 0.0f;
  push.stall_iterations = static_cast<std::uint32_t>(options_.stall_iterations);
  if (spectrum_) {
    push.chebyshev_center = static_cast<float>(0.5 * (spectrum_->lambda_max + spectrum_->lambda_min));
    push.chebyshev_half_width = static_cast<float>(0.5 * (spectrum_->lambda_max - spectrum_->lambda_min));
  } else {
    push.chebyshev_center = push.chebyshev_half_width = 1.0f;  // unused by PCG
  }
  auto& b = buffers_;
  const std::initializer_list<std::reference_wrapper<gpu::Buffer>> all = {
      b[0],  b[1],  b[2],  b[3],  b[4],  b[5],  b[6],  b[7],  b[8],
      b[9],  b[10], b[11], b[12], b[13], b[14], b[15], b[16], b[17]};
  const std::string label = " round " + std::to_string(round.index);
  batch.dispatch_1d(rotations_, all, push, push.tet_count, "fem_rotations" + label);
  batch.dispatch_1d(preconditioner_, all, push, push.vertex_count, "fem_preconditioner" + label);
  batch.dispatch_1d(*iterate_, all, push, iterate_->workgroup_size(), "fem_iterate" + label);
}

int GpuCorotationalSolver::estimate_spectrum(bool reset_rotations, double& gpu_ms, double& residual_sq) {
  gpu::Batch batch(context_);
  const auto iterations = static_cast<std::uint32_t>(std::min(options_.spectrum_iterations, max_round_iterations_));
  record_round(batch, {FEM_METHOD_PCG, iterations, 0, history_offset(options_), reset_rotations, false, 0, 0.0f});
  const gpu::BatchTimings timings = batch.submit();
  gpu_ms += timings.total_gpu_ms();
  const auto stats = buffers_[FEM_BINDING_STATS].download<float>(stats_floats(options_));
  const int done = static_cast<int>(stats[FEM_STATS_PER_ROUND + FEM_STAT_ITERATIONS]);
  residual_sq = stats[FEM_STATS_PER_ROUND + FEM_STAT_FINAL_RESIDUAL_SQ];
  if (done < 2) throw FemError("fem gpu: the spectrum estimate ran fewer than 2 PCG iterations");
  // Lanczos tridiagonal of D^-1 K from the CG coefficients (Saad, Iterative Methods, 6.7.3):
  // T_jj = 1/alpha_j + beta_{j-1}/alpha_{j-1}, T_j,j+1 = sqrt(beta_j)/alpha_j. Its Ritz values lie
  // inside the spectrum: the largest converges fast (a margin covers the rest), the smallest
  // slowly, from above.
  const float* history = stats.data() + history_offset(options_);
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(done, done);
  for (int j = 0; j < done; ++j) {
    const double alpha = history[2 * j], beta = history[2 * j + 1];
    t(j, j) = 1.0 / alpha + (j > 0 ? history[2 * j - 1] / static_cast<double>(history[2 * j - 2]) : 0.0);
    if (j + 1 < done) t(j, j + 1) = t(j + 1, j) = std::sqrt(beta) / alpha;
  }
  const Eigen::VectorXd ritz = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(t, Eigen::EigenvaluesOnly).eigenvalues();
  spectrum_ = Spectrum{options_.lambda_min_fraction * ritz(0), options_.lambda_max_margin * ritz(done - 1)};
  return done;
}

SolveResult GpuCorotationalSolver::solve(std::span<const PositionConstraint> constraints,
                                         std::span<const Vec3> warm_start, std::span<const NodalForce> forces) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = mesh_.vertices.size();
  if (const auto problems = validate(mesh_, constraints, forces); !problems.empty()) {
    throw FemError("fem: invalid constraints: " + join_problems(problems));
  }
  if (!warm_start.empty() && warm_start.size() != n) {
    throw FemError("fem: warm start has " + std::to_string(warm_start.size()) + " positions for a mesh of " +
                   std::to_string(n) + " vertices");
  }
  set_loads(constraints, forces);
  set_reference(warm_start.empty() ? std::span<const Vec3>(mesh_.vertices) : warm_start);

  SolveResult result;
  result.energy = result.elastic_energy = result.last_update_m = std::numeric_limits<double>::quiet_NaN();
  result.message = "reached the iteration limit";
  double gpu_ms = 0.0;
  // Rotations start from the identity every solve (not from the last solve's), so that a solve
  // depends only on its inputs: the same call gives the same bits.
  bool reset = true;
  const bool chebyshev = options_.method == GpuMethod::chebyshev;
  const bool coarse = !chebyshev && !coarse_.empty();
  if (coarse) set_coarse(warm_start.empty() ? std::span<const Vec3>(mesh_.vertices) : warm_start);
  if (chebyshev && !spectrum_ && options_.max_iterations > 0) {
    double residual_sq = 0.0;
    result.linear_iterations += estimate_spectrum(reset, gpu_ms, residual_sq);
    result.relative_residual = std::sqrt(residual_sq) / load_norm_;
    ++result.outer_iterations;
    reset = false;
  }
  const double stop = options_.tolerance * load_norm_;
  const auto stop_sq = static_cast<float>(stop * stop);
  const auto rounds = static_cast<std::uint32_t>(options_.rounds_per_submit);
  bool first_round = true;  // PCG starts from p = z, later rounds keep the direction
  while (!result.converged && result.linear_iterations < options_.max_iterations &&
         std::isfinite(result.relative_residual)) {
    gpu::Batch batch(context_);
    int planned = result.linear_iterations;
    std::uint32_t recorded = 0;
    for (; recorded < rounds && planned < options_.max_iterations; ++recorded) {
      const int iterations = std::min(max_round_iterations_, options_.max_iterations - planned);
      record_round(batch, {chebyshev ? FEM_METHOD_CHEBYSHEV : FEM_METHOD_PCG, static_cast<std::uint32_t>(iterations),
                           recorded, 0, reset && recorded == 0, !first_round,
                           static_cast<std::uint32_t>(options_.rotation_refresh_every), stop_sq, coarse});
      planned += iterations;
      first_round = false;
    }
    reset = false;
    gpu_ms += batch.submit().total_gpu_ms();
    const std::vector<Vec3> x = positions();
    set_reference(x);  // keeps u small; the shape itself does not change
    const auto stats = buffers_[FEM_BINDING_STATS].download<float>(FEM_STATS_PER_ROUND * (recorded + 1));
    for (std::uint32_t j = 0; j < recorded; ++j) {
      const float* s = stats.data() + FEM_STATS_PER_ROUND * (j + 1);
      const int done = static_cast<int>(s[FEM_STAT_ITERATIONS]);
      ++result.outer_iterations;
      result.linear_iterations += done;
      result.relative_residual = std::sqrt(double{s[FEM_STAT_FINAL_RESIDUAL_SQ]}) / load_norm_;
      if (!std::isfinite(result.relative_residual)) {
        result.message = "diverged (non-finite residual)";
        break;
      }
      // The final residual is the co-rotational one only right after a rotation refresh.
      const std::uint32_t every = static_cast<std::uint32_t>(options_.rotation_refresh_every);
      const bool refreshed = done == 0 || (every != 0 && static_cast<std::uint32_t>(done) % every == 0);
      if (refreshed && s[FEM_STAT_FINAL_RESIDUAL_SQ] < stop_sq) {
        result.converged = true;
        result.message = "converged";
        break;
      }
      if (s[FEM_STAT_STALLED] != 0.0f) {
        result.converged = true;
        result.message = "converged (" + std::to_string(options_.stall_iterations) + " steps under " +
                         std::to_string(options_.step_tolerance_m * 1e3) + " mm)";
        break;
      }
    }
    // The coarse level follows the rotations.
    if (coarse && !result.converged && std::isfinite(result.relative_residual) &&
        result.linear_iterations < options_.max_iterations) {
      set_coarse(x);
    }
  }
  result.positions = positions();
  if (context_.device().timestamps) result.gpu_milliseconds = gpu_ms;
  result.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sb::fem
