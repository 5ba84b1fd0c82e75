#include "fem_gpu/corotational_gpu.h"

#include "compute_shaders/fem.h"
#include "embedded_shaders.h"
#include "geometry/rigid_fit.h"
#include "runtime/batch.h"
#include "runtime/context.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

namespace sb::fem {

struct GpuCorotationalSolver::Kernels {
  gpu::ComputePipeline rotations, preconditioner, tet_forces, vertex, coarse, reduce;
  Kernels(gpu::Context& context, std::uint32_t workgroup)
      : rotations(context, desc(shaders::fem_rotations(), workgroup)),
        preconditioner(context, desc(shaders::fem_preconditioner(), workgroup)),
        tet_forces(context, desc(shaders::fem_tet_forces(), workgroup)),
        vertex(context, desc(shaders::fem_vertex(), workgroup)),
        coarse(context, desc(shaders::fem_coarse(), workgroup)),
        reduce(context, desc(shaders::fem_reduce(), workgroup)) {}
  static gpu::PipelineDesc desc(std::span<const std::uint32_t> spirv, std::uint32_t workgroup) {
    return {spirv, FEM_BUFFER_COUNT, sizeof(FemPush), workgroup};
  }
};

namespace {

using Vec4f = std::array<float, 4>;

Vec4f vec4(const Vec3& v, double w = 0.0) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()), static_cast<float>(w)};
}

void check(const GpuSolveOptions& o) {
  if (o.max_iterations < 0 || o.coarse_aggregates < 0 || !(o.coarse_refactor_deg >= 0.0) || o.iterations_per_submit < 1 || o.preconditioner_every < 1 ||
      o.rotation_iterations < 0 || o.start_rotation_iterations < 0 || !(o.tolerance >= 0.0) ||
      !(o.max_step_m >= 0.0) || !(o.step_tolerance_m >= 0.0) || o.stall_iterations < 1) {
    throw std::invalid_argument("fem gpu: invalid GpuSolveOptions");
  }
  if (!std::has_single_bit(o.workgroup_size)) {
    throw std::invalid_argument("fem gpu: the workgroup size must be a power of two");
  }
}

float state_float(const std::array<std::uint32_t, FEM_STATE_WORDS>& state, std::uint32_t word) {
  return std::bit_cast<float>(state[word]);
}

}  // namespace

GpuCorotationalSolver::GpuCorotationalSolver(gpu::Context& context, TetMesh rest_mesh, Material material,
                                             GpuSolveOptions options)
    : context_(context),
      mesh_(std::move(rest_mesh)) {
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
  // The coarse buffers (14 to 17, 19) and the partials (18) get their sizes in set_options.
  const std::size_t sizes[FEM_BUFFER_COUNT] = {
      vec * tets, 3 * vec * tets, 4 * vec * tets, 4 * vec * tets, 4 * (n + 1), 4 * 4 * tets, 4 * vec * n,
      3 * vec * n, vec * n,       vec * n,        vec * n,        vec * n,     4 * FEM_STATE_WORDS, vec * n,
      vec,         vec,           vec,            vec,            vec,         vec};
  for (std::size_t size : sizes) buffers_.emplace_back(context_, size);
  // Device memory starts undefined; the first residual's r_old.z reads r.
  for (int binding : {FEM_BINDING_CORNER_FORCE, FEM_BINDING_R}) {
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

std::string GpuCorotationalSolver::name() const { return "gpu-pcg"; }

void GpuCorotationalSolver::set_options(const GpuSolveOptions& options) {
  check(options);
  if (!kernels_ || kernels_->vertex.workgroup_size() != options.workgroup_size) {
    kernels_ = std::make_unique<Kernels>(context_, options.workgroup_size);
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
    buffers_[FEM_BINDING_COARSE_ROTATION] = gpu::Buffer(context_, 3 * aggregates * sizeof(Vec4f));
  }
  coarse_positions_.clear();  // factored again at the next solve
  const std::size_t partials = (n + options.workgroup_size - 1) / options.workgroup_size;
  buffers_[FEM_BINDING_PARTIALS] = gpu::Buffer(context_, partials * sizeof(Vec4f));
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

void GpuCorotationalSolver::upload_start(gpu::Batch& batch, std::span<const Vec3> positions) {
  const std::size_t n = mesh_.vertices.size();
  std::vector<Vec4f> reference(n), correction(n);
  std::vector<std::array<Vec4f, 4>> packed(n);
  reference_.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    // Rounded by Eigen's cast, not read back from `reference`: GCC 12.2 dropped the rounding of
    // x and y on that store and load (fem_gpu/README.md), and the host's x_ref + u then differed
    // from the device's by up to half a float's step.
    reference_[v] = positions[v].cast<float>().cast<double>();
    reference[v] = vec4(reference_[v]);
    correction[v] = vec4(positions[v] - reference_[v]);  // what float rounding cut off x_ref
    const Eigen::Matrix3d& w = constraint_matrix_[v];
    packed[v] = {vec4(w.col(0)), vec4(w.col(1)), vec4(w.col(2)), vec4(load_[v] - w * reference_[v])};
  }
  batch.upload(buffers_[FEM_BINDING_X_REF], std::span<const Vec4f>(reference));
  batch.upload(buffers_[FEM_BINDING_U], std::span<const Vec4f>(correction));
  batch.upload(buffers_[FEM_BINDING_CONSTRAINT], std::span<const std::array<Vec4f, 4>>(packed));
  const std::array<std::uint32_t, FEM_STATE_WORDS> state{};
  batch.upload(buffers_[FEM_BINDING_STATE], std::span<const std::uint32_t>(state));
  start_rotation_ = Eigen::Quaterniond(
      fit_rigid(mesh_.vertices, std::vector<Vec3>(positions.begin(), positions.end())).rotation);
}

void GpuCorotationalSolver::upload_coarse(gpu::Batch& batch, std::span<const Vec3> positions) {
  if (coarse_.empty()) return;
  std::vector<Eigen::Matrix3d> turned;
  bool refactor = coarse_positions_.empty() || options_.coarse_refactor_deg <= 0.0 || coarse_constraints_ != constraint_matrix_;
  if (!refactor) {
    turned = coarse_.rotations(coarse_positions_, positions);
    // tr(Q_a^T Q_b) = 1 + 2 cos(angle between them), the sum of their elementwise products.
    const double limit = 1.0 + 2.0 * std::cos(options_.coarse_refactor_deg * std::numbers::pi / 180.0);
    for (std::size_t a = 0; a < turned.size() && !refactor; ++a) {
      for (std::size_t b = a + 1; b < turned.size() && !refactor; ++b) refactor = turned[a].cwiseProduct(turned[b]).sum() < limit;
    }
  }
  if (refactor) {
    const std::vector<Vec4f> inverse = coarse_.factor(mesh_, positions, constraint_matrix_, LameParameters{lambda_, mu_});
    batch.upload(buffers_[FEM_BINDING_COARSE_INVERSE], std::span<const Vec4f>(inverse));
    coarse_positions_.assign(positions.begin(), positions.end());
    coarse_constraints_ = constraint_matrix_;
    turned.assign(coarse_.aggregate_count(), Eigen::Matrix3d::Identity());
    ++coarse_factorizations_;
  }
  std::vector<Vec4f> columns;
  for (const Eigen::Matrix3d& q : turned) {
    for (int c = 0; c < 3; ++c) columns.push_back(vec4(q.col(c)));
  }
  batch.upload(buffers_[FEM_BINDING_COARSE_ROTATION], std::span<const Vec4f>(columns));
  batch.upload(buffers_[FEM_BINDING_COARSE_BASIS], std::span<const Vec4f>(coarse_.basis(positions)));
}

std::vector<Vec3> GpuCorotationalSolver::positions_of(std::span<const std::array<float, 4>> correction) const {
  std::vector<Vec3> x(reference_.size());
  for (std::size_t v = 0; v < x.size(); ++v) x[v] = reference_[v] + Vec3(correction[v][0], correction[v][1], correction[v][2]);
  return x;
}

void GpuCorotationalSolver::record_iterations(gpu::Batch& batch, bool start, int first_iteration, int iterations) {
  FemPush push{};
  push.tet_count = static_cast<std::uint32_t>(mesh_.tets.size());
  push.vertex_count = static_cast<std::uint32_t>(mesh_.vertices.size());
  push.max_iterations = static_cast<std::uint32_t>(options_.max_iterations);
  push.coarse_aggregates = static_cast<std::uint32_t>(coarse_.aggregate_count());
  push.partial_count = static_cast<std::uint32_t>(buffers_[FEM_BINDING_PARTIALS].size_bytes() / sizeof(Vec4f));
  push.mu = mu_;
  push.lambda = lambda_;
  const double stop = options_.tolerance * load_norm_;
  push.stop_residual_sq = static_cast<float>(stop * stop);
  // Only with the coarse level, which needs it: block-Jacobi PCG's steps move single vertices.
  push.max_step = coarse_.empty() ? 0.0f : static_cast<float>(options_.max_step_m);
  push.stop_step = static_cast<float>(options_.step_tolerance_m);
  push.stall_iterations = static_cast<std::uint32_t>(options_.stall_iterations);
  auto& b = buffers_;
  const std::initializer_list<std::reference_wrapper<gpu::Buffer>> all = {
      b[0],  b[1],  b[2],  b[3],  b[4],  b[5],  b[6],  b[7],  b[8],  b[9],
      b[10], b[11], b[12], b[13], b[14], b[15], b[16], b[17], b[18], b[19]};
  const Kernels& k = *kernels_;
  const auto dispatch = [&](const gpu::ComputePipeline& kernel, std::uint32_t stage, std::uint32_t items,
                            const char* label) {
    push.stage = stage;
    batch.dispatch_1d(kernel, all, push, items, label);
  };
  // r = b - K(R) x, z = M^-1 r, and the device's stop tests and beta.
  const auto residual = [&](bool refresh) {
    push.refresh_rotations = refresh ? 1u : 0u;
    push.rotation_iterations = static_cast<std::uint32_t>(options_.rotation_iterations);
    dispatch(k.tet_forces, FEM_STAGE_RESIDUAL, push.tet_count, "fem_tet_forces");
    dispatch(k.vertex, FEM_STAGE_RESIDUAL, push.vertex_count, "fem_residual");
    if (!coarse_.empty()) {
      dispatch(k.coarse, FEM_STAGE_COARSE_RESTRICT, push.coarse_aggregates, "fem_coarse_restrict");
      dispatch(k.coarse, FEM_STAGE_COARSE_SOLVE, 2 * push.coarse_aggregates, "fem_coarse_solve");
    }
    dispatch(k.vertex, FEM_STAGE_PRECONDITION, push.vertex_count, "fem_precondition");
    dispatch(k.reduce, FEM_STAGE_PRECONDITION, options_.workgroup_size, "fem_reduce_residual");
  };
  if (start) {
    // Every solve's rotations start from its warm start's rigid rotation, so that a solve depends
    // only on its inputs and a tet's rotation starts within its bend of where it ends.
    push.reset_rotations = 1;
    push.start_rotation_x = static_cast<float>(start_rotation_.x());
    push.start_rotation_y = static_cast<float>(start_rotation_.y());
    push.start_rotation_z = static_cast<float>(start_rotation_.z());
    push.start_rotation_w = static_cast<float>(start_rotation_.w());
    push.rotation_iterations = static_cast<std::uint32_t>(options_.start_rotation_iterations);
    dispatch(k.rotations, 0, push.tet_count, "fem_rotations");
    push.reset_rotations = 0;
    dispatch(k.preconditioner, 0, push.vertex_count, "fem_preconditioner");
    residual(false);
  }
  for (int i = first_iteration; i < first_iteration + iterations; ++i) {
    if (i > 0 && i % options_.preconditioner_every == 0) dispatch(k.preconditioner, 0, push.vertex_count, "fem_preconditioner");
    dispatch(k.vertex, FEM_STAGE_DIRECTION, push.vertex_count, "fem_direction");
    dispatch(k.tet_forces, FEM_STAGE_DIRECTION, push.tet_count, "fem_tet_forces");
    dispatch(k.vertex, FEM_STAGE_CURVATURE, push.vertex_count, "fem_curvature");
    dispatch(k.reduce, FEM_STAGE_CURVATURE, options_.workgroup_size, "fem_reduce_step");
    dispatch(k.vertex, FEM_STAGE_UPDATE, push.vertex_count, "fem_update");
    residual(true);
  }
}

SolveResult GpuCorotationalSolver::solve(std::span<const PositionConstraint> constraints,
                                         std::span<const Vec3> warm_start, std::span<const NodalForce> forces) {
  return run_solve(constraints, warm_start, forces, nullptr);
}

SolveResult GpuCorotationalSolver::solve_followed(std::span<const PositionConstraint> constraints,
                                                  std::span<const Vec3> warm_start, SolveFollower* follower) {
  return run_solve(constraints, warm_start, {}, follower);
}

void GpuCorotationalSolver::record_follower(gpu::Batch& batch, SolveFollower& follower) {
  if (!positions_kernel_)
    positions_kernel_ = std::make_unique<gpu::ComputePipeline>(
        context_, gpu::PipelineDesc{shaders::fem_positions(), FEM_POSITIONS_BUFFER_COUNT, sizeof(FemPush),
                                    options_.workgroup_size});
  FemPush push{};
  push.vertex_count = static_cast<std::uint32_t>(mesh_.vertices.size());
  if (follower.solved_positions().size_bytes() < 4 * sizeof(double) * push.vertex_count)
    throw std::logic_error("fem gpu: the follower's buffer holds fewer than the mesh's vertices");
  batch.dispatch_1d(*positions_kernel_,
                    {buffers_[FEM_BINDING_X_REF], buffers_[FEM_BINDING_U], follower.solved_positions()}, push,
                    push.vertex_count, "fem_positions");
  follower.record_after_solve(batch);
}

SolveResult GpuCorotationalSolver::run_solve(std::span<const PositionConstraint> constraints,
                                             std::span<const Vec3> warm_start, std::span<const NodalForce> forces,
                                             SolveFollower* follower) {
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

  SolveResult result;
  result.last_update_m = std::numeric_limits<double>::quiet_NaN();
  double gpu_ms = 0.0;
  std::array<std::uint32_t, FEM_STATE_WORDS> state{};
  std::vector<Vec4f> correction(n);
  const int recent = std::max(recent_iterations_[0], recent_iterations_[1]);
  int plan = recent > 0 ? recent + recent / 4 + 8 : 64;
  for (int planned = 0; state[FEM_STATE_DONE] == FEM_DONE_NOT; plan = std::min(2 * plan, options_.iterations_per_submit)) {
    gpu::Batch batch(context_);
    const bool first = result.outer_iterations == 0;
    // The coarse level follows the shape between submissions: a solve that moves far (tens of
    // millimetres, hundreds of iterations) is slowed down by one left at its warm start.
    if (first) {
      const std::span<const Vec3> warm = warm_start.empty() ? std::span<const Vec3>(mesh_.vertices) : warm_start;
      upload_start(batch, warm);
      upload_coarse(batch, warm);
    } else {
      upload_coarse(batch, positions_of(correction));
    }
    // At the cap the device stops by itself (FEM_DONE_LIMIT).
    const int iterations = std::min({plan, options_.iterations_per_submit, options_.max_iterations - planned});
    record_iterations(batch, first, planned, iterations);
    planned += iterations;
    batch.download(buffers_[FEM_BINDING_STATE], std::as_writable_bytes(std::span(state)));
    batch.download(buffers_[FEM_BINDING_U], correction);
    if (follower) record_follower(batch, *follower);
    const gpu::BatchTimings timings = batch.submit();
    gpu_ms += timings.gpu_ms_of("fem_").value_or(0);
    if (follower) follower->ran(timings);
    ++result.outer_iterations;
    if (state[FEM_STATE_DONE] == FEM_DONE_NOT && planned >= options_.max_iterations) {
      throw std::logic_error("fem gpu: the device did not stop at the iteration cap");
    }
  }
  result.linear_iterations = static_cast<int>(state[FEM_STATE_ITERATIONS]);
  recent_iterations_ = {recent_iterations_[1], result.linear_iterations};
  result.relative_residual = std::sqrt(double{state_float(state, FEM_STATE_RR)}) / load_norm_;
  switch (state[FEM_STATE_DONE]) {
    case FEM_DONE_RESIDUAL:
      result.converged = true;
      result.message = "converged";
      break;
    case FEM_DONE_STALLED:
      result.converged = true;
      result.message = "converged (" + std::to_string(options_.stall_iterations) + " steps under " +
                       std::to_string(options_.step_tolerance_m * 1e3) + " mm)";
      break;
    case FEM_DONE_LIMIT:
      result.message = "reached the iteration limit";
      break;
    default:
      result.message = "diverged (non-finite or non-positive residual)";
  }
  result.positions = positions_of(correction);
  if (context_.device().timestamps) result.gpu_milliseconds = gpu_ms;
  result.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sb::fem
