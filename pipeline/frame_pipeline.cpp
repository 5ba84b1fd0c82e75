#include "pipeline/frame_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "analysis/strain.h"
#include "fem_gpu/bend_solver.h"
#include "fem_gpu/corotational_gpu.h"
#include "geometry/stats.h"
#include "pipeline/shaft_offsets.h"
#include "pipeline/shaft_offsets_gpu.h"
#include "reconstruction/coverage.h"
#include "reconstruction/device_cloud.h"
#include "runtime/batch.h"
#include "runtime/context.h"

namespace sb {

const char* to_string(Backend backend) { return backend == Backend::gpu ? "gpu" : "cpu"; }

Backend backend_from_string(const std::string& name) {
  if (name == "cpu") return Backend::cpu;
  if (name == "gpu") return Backend::gpu;
  throw std::invalid_argument("unknown backend '" + name + "' (expected cpu or gpu)");
}

namespace {

using Clock = std::chrono::steady_clock;

TriangleMesh with_positions(const TriangleMesh& surface, const std::vector<Vec3>& positions) {
  return {positions, surface.triangles};
}

// Of `vertices` of `shape` facing the cameras, the share within 5 mm of a cloud point; `none`
// where none faces them.
double facing_share_covered(const StickTemplate& stick, const CloudCoverage& coverage, const std::vector<Vec3>& shape,
                            const std::vector<std::int32_t>& vertices, double none) {
  const std::vector<std::int32_t> facing = camera_facing(stick, shape, vertices);
  if (facing.empty()) return none;
  return static_cast<double>(coverage.covered(shape, facing, 0.005)) / static_cast<double>(facing.size());
}

// The final alignment recorded after the GPU bend step's iterations, in its submission: ICP of
// the shape the bend step leaves on the device, written straight into ICP's surface, onto the
// kept cloud. The shape is the one the solve returns (x_ref + u in double, as the host sums it),
// so the result is what ICP would give on it in a submission of its own.
class FinalAlignmentAfterBend final : public fem::SolveFollower {
 public:
  FinalAlignmentAfterBend(GpuIcp& icp, const TriangleMesh& surface, const std::vector<Vec3>& cloud)
      : icp_(icp), cloud_(cloud) {
    icp_.surface().set_topology(surface);
  }
  gpu::Buffer& solved_positions() override { return icp_.surface().vertices(); }
  void record_after_solve(gpu::Batch& batch) override {
    const auto start = Clock::now();
    recorded_ = icp_.record(batch, cloud_, RigidPose{}, nullptr);
    host_ms_ += ms_since(start);
  }
  void ran(const gpu::BatchTimings& timings) override {
    const auto start = Clock::now();
    result_ = icp_.finish(recorded_, timings);
    host_ms_ += ms_since(start);
  }
  // After the last submission: ICP on the solve's shape, its wall time the host's here (its
  // device time is in the bend step's wall time).
  IcpResult result() const {
    IcpResult r = result_;
    r.wall_ms = host_ms_;
    return r;
  }

 private:
  GpuIcp& icp_;
  const std::vector<Vec3>& cloud_;
  GpuIcp::Recorded recorded_;
  IcpResult result_;
  double host_ms_ = 0;
};

// A pass's second pruning, medial axis and curve RANSAC recorded into another stage's
// submission, on the shape that stage leaves in the medial stage's surface (shape()), with the
// shaft offsets made there from it (GpuShaftOffsets).
class PassOnDevice {
 public:
  // What the pass gives the frame: the line's offsets (zero off it, what stick_targets reads)
  // and the stage's result, its pruning's wall time the host's here.
  using Made = std::pair<std::vector<Vec3>, MedialStageResult>;

  PassOnDevice(GpuMedialAxis& medial, GpuShaftOffsets& offsets, const TriangleMesh& surface, const PointCloud& cloud,
               DeviceCloud* resident)
      : medial_(medial), offsets_(offsets), cloud_(cloud), resident_(resident) {
    medial_.set_shape_on_device(surface);
  }
  gpu::Buffer& shape() { return medial_.shape_positions(); }
  void record(gpu::Batch& batch) {
    const auto start = Clock::now();
    offsets_.record(batch, medial_.shape_positions(), medial_.shape_offsets());
    recorded_ = medial_.record(batch, cloud_, resident_);
    host_ms_ += ms_since(start);
  }
  void ran(const gpu::BatchTimings& timings) {
    const auto start = Clock::now();
    result_ = medial_.finish(recorded_, timings);
    if (const auto offsets_ms = timings.gpu_ms_of("shaft_offsets"))  // the offsets are the medial axis's
      result_.medial_gpu_ms = result_.medial_gpu_ms.value_or(0) + *offsets_ms;
    line_offsets_ = offsets_.line_offsets();
    host_ms_ += ms_since(start);
  }
  // After the last submission, once; nullopt where the device left offsets to the host.
  std::optional<Made> take() {
    if (!line_offsets_) return std::nullopt;
    result_.prune.wall_ms = host_ms_;
    return std::make_pair(std::move(*line_offsets_), std::move(result_));
  }

 private:
  GpuMedialAxis& medial_;
  GpuShaftOffsets& offsets_;
  const PointCloud& cloud_;
  DeviceCloud* resident_;
  GpuMedialAxis::Recorded recorded_;
  MedialStageResult result_;
  std::optional<std::vector<Vec3>> line_offsets_;
  double host_ms_ = 0;
};

// The first pass after ICP and its bend search, in ICP's submission: the shape the search
// chose, written into the medial stage's surface (bend_shape.comp).
class FirstPassAfterIcp final : public IcpFollower {
 public:
  FirstPassAfterIcp(GpuBendSearch& search, PassOnDevice pass) : search_(search), pass_(std::move(pass)) {}
  void record_after_icp(gpu::Batch& batch, GpuSurface& shape, gpu::Buffer& state, std::uint32_t pose_offset) override {
    search_.record_after_icp(batch, shape, state, pose_offset);
    search_.record_shape(batch, pass_.shape());
    pass_.record(batch);
  }
  void ran(const gpu::BatchTimings& timings) override {
    search_.ran(timings);
    pass_.ran(timings);
  }
  std::optional<PassOnDevice::Made> take() { return pass_.take(); }

 private:
  GpuBendSearch& search_;
  PassOnDevice pass_;
};

// The next pass after the GPU bend step's iterations, in its submission: the bent shape
// written straight into the medial stage's surface (fem_positions.comp).
class NextPassAfterBend final : public fem::SolveFollower {
 public:
  explicit NextPassAfterBend(PassOnDevice pass) : pass_(std::move(pass)) {}
  gpu::Buffer& solved_positions() override { return pass_.shape(); }
  void record_after_solve(gpu::Batch& batch) override { pass_.record(batch); }
  void ran(const gpu::BatchTimings& timings) override { pass_.ran(timings); }
  std::optional<PassOnDevice::Made> take() { return pass_.take(); }

 private:
  PassOnDevice pass_;
};

}  // namespace

struct FramePipeline::Stages {
  StereoRectification rectification;
  AxialFrame axial;
  ShaftAxis axis;
  std::vector<std::int32_t> blade_constraint_vertices;  // blade vertices off the constraint line
  std::unique_ptr<StereoStage> stereo;
  std::unique_ptr<MotionMaskStage> motion;
  std::unique_ptr<IcpStage> icp;
  GpuIcp* gpu_icp = nullptr;
  // The gpu backend's bend search, in ICP's submission (from the pose ICP ends on, on the device).
  std::unique_ptr<GpuBendSearch> gpu_bend_search;
  std::unique_ptr<MedialAxisStage> medial;  // the second pruning and the medial axis
  GpuMedialAxis* gpu_medial = nullptr;
  // A pass's offsets made in the submission before it (ICP's, the GPU bend step's).
  std::unique_ptr<GpuShaftOffsets> gpu_offsets;
  std::unique_ptr<CurveRansacStage> curve;
  std::unique_ptr<fem::BendSolver> bend;
  std::unique_ptr<fem::BendSolver> bend_fallback;  // the CPU reference, behind the GPU solver
  fem::GpuCorotationalSolver* gpu_bend = nullptr;   // bend, where it is the GPU solver
  // The gpu backend's moving cloud on the device, which ICP and the second prunings read; the
  // GPU SGM writes it there, gated by the GPU motion mask (then both are set here too).
  std::unique_ptr<DeviceCloud> moving_points;
  GpuSgmStereo* gpu_sgm = nullptr;
  GpuMotionMask* gpu_motion = nullptr;
};

FramePipeline::FramePipeline(const StickTemplate& stick, const StereoCalibration& calibration, Backend backend,
                             gpu::Context* context, PipelineOptions options)
    : stick_(stick), calibration_(calibration), backend_(backend), context_(backend == Backend::gpu ? context : nullptr),
      options_(std::move(options)),
      stages_(std::make_unique<Stages>()) {
  if (backend == Backend::gpu && context == nullptr) throw std::invalid_argument("the gpu backend needs a Vulkan device");
  if (stick.labels.constraint_line.empty()) throw std::invalid_argument("the template has no constraint line");
  Stages& s = *stages_;
  s.rectification = make_rectification(calibration);
  s.axial = axial_frame(stick);
  s.axis = {stick.labels.butt_end, stick.labels.axis_direction.normalized(), stick.labels.shaft_length};
  s.blade_constraint_vertices = blade_constraint_vertices(stick.labels, stick.surface.vertices.size());
  StereoMethod stereo = options_.stereo_method;
  if (stereo == StereoMethod::automatic)
    stereo = backend == Backend::gpu && context->device().type != "cpu" ? StereoMethod::sgm : StereoMethod::sgbm;
  if (stereo == StereoMethod::sgbm)
    s.stereo = std::make_unique<SgbmStereo>(s.rectification, calibration, options_.stereo);
  else if (backend == Backend::gpu) {
    auto sgm = std::make_unique<GpuSgmStereo>(*context, s.rectification, calibration, options_.stereo, options_.sgm);
    s.gpu_sgm = sgm.get();
    s.stereo = std::move(sgm);
  } else
    s.stereo = std::make_unique<CpuSgmStereo>(s.rectification, calibration, options_.stereo, options_.sgm);
  if (s.gpu_sgm) {
    // The GPU SGM gates its cloud with the mask on the device. Stereo on the host needs the mask
    // there (its region, the pruning), so there the CPU reference makes it: the device's would
    // be a submission and a wait to read back 51 KB of bits.
    auto motion = std::make_unique<GpuMotionMask>(*context, options_.motion);
    s.gpu_motion = motion.get();
    s.motion = std::move(motion);
  } else {
    s.motion = std::make_unique<CpuMotionMask>(options_.motion);
  }
  if (backend == Backend::gpu) {
    s.moving_points = std::make_unique<DeviceCloud>(*context);
    auto icp = std::make_unique<GpuIcp>(*context, options_.icp);
    s.gpu_icp = icp.get();
    s.icp = std::move(icp);
    s.gpu_bend_search = std::make_unique<GpuBendSearch>(*context, stick, options_.bend_search);
    // The curve's RANSAC scored in the same submission as the medial axis; s.curve then refits.
    auto curve = std::make_unique<GpuCurveRansac>(*context, options_.curve);
    auto medial = std::make_unique<GpuMedialAxis>(*context, MedialShape{s.axial.s, s.axis.length}, options_.prune,
                                                  options_.medial, curve.get());
    s.gpu_medial = medial.get();
    s.medial = std::move(medial);
    s.gpu_offsets = std::make_unique<GpuShaftOffsets>(*context, stick.volume, s.axial, s.axis.direction,
                                                      stick.labels.constraint_line, stick.labels.blade_vertices);
    s.curve = std::move(curve);
  } else {
    s.icp = std::make_unique<CpuIcp>(options_.icp);
    // The GPU stage's own search (the nearest vertices, then their one-rings) in double, not
    // Embree's exact closest point, so that both backends pick the same triangle for a point
    // (README, "How process follows the bend"). Embree stays the independent reference in the tests.
    s.medial = std::make_unique<CpuMedialAxis>(MedialShape{s.axial.s, s.axis.length}, options_.prune, options_.medial);
    s.curve = std::make_unique<CpuCurveRansac>(options_.curve);
  }
  const bool gpu_bend = backend == Backend::gpu && (options_.bend_solver == BendSolverChoice::gpu ||
                                                    (options_.bend_solver == BendSolverChoice::automatic &&
                                                     context->device().type != "cpu"));
  auto cpu_bend = std::make_unique<fem::CpuBendSolver>(stick.volume, options_.material, options_.fem);
  if (gpu_bend) {
    auto bend = std::make_unique<fem::GpuCorotationalSolver>(*context, stick.volume, options_.material, options_.gpu_fem);
    s.gpu_bend = bend.get();
    s.bend = std::move(bend);
    s.bend_fallback = std::move(cpu_bend);
  } else {
    s.bend = std::move(cpu_bend);
  }
}

FramePipeline::~FramePipeline() = default;

void FramePipeline::measure_checks(FrameResult& r, const Track& track) const {
  FrameChecks& c = r.checks;
  const double length = stages_->axis.length;
  c.curve_coverage = (r.curve.s_max - r.curve.s_min) / length;
  c.curve_length_ratio = curve_length_ratio(r.curve, length);
  c.blade_drop_mm = blade_drop_mm(stick_, r.positions);
  // Coverage per third of the shaft and of the blade, of the vertices facing camera 0 (at the origin).
  const CloudCoverage coverage(r.cloud.points);
  std::array<std::vector<std::int32_t>, 3> thirds;
  for (const std::int32_t v : camera_facing(stick_, r.positions, stick_.labels.shaft_vertices)) {
    const double s = stages_->axial.s[static_cast<std::size_t>(v)];
    thirds[static_cast<std::size_t>(std::clamp(static_cast<int>(3 * s / length), 0, 2))].push_back(v);
  }
  for (std::size_t t = 0; t < 3; ++t) {
    if (thirds[t].empty()) continue;
    const std::size_t covered = coverage.covered(r.positions, thirds[t], 0.005);
    c.shaft_thirds_covered[t] = static_cast<double>(covered) / static_cast<double>(thirds[t].size());
  }
  c.blade_covered = facing_share_covered(stick_, coverage, r.positions, stick_.labels.blade_vertices, 1);
  double jump_sum = 0;
  for (const std::int32_t v : stick_.labels.shaft_vertices) {
    const auto i = static_cast<std::size_t>(v);
    if (!r.global_alignment) jump_sum += (r.positions[i] - track.motion.apply(track.shape[i])).squaredNorm();
  }
  c.pose_jump_mm = 1000 * std::sqrt(jump_sum / static_cast<double>(std::max<std::size_t>(1, stick_.labels.shaft_vertices.size())));
}

std::string FramePipeline::bend_solver_name() const { return stages_->bend->name(); }

std::string FramePipeline::stereo_name() const { return stages_->stereo->name(); }

StereoMethod stereo_method_from_string(const std::string& name) {
  if (name == "auto") return StereoMethod::automatic;
  if (name == "sgbm") return StereoMethod::sgbm;
  if (name == "sgm") return StereoMethod::sgm;
  throw std::invalid_argument("unknown stereo method '" + name + "' (expected auto, sgbm or sgm)");
}

BendSolverChoice bend_solver_from_string(const std::string& name) {
  if (name == "auto") return BendSolverChoice::automatic;
  if (name == "cpu") return BendSolverChoice::cpu;
  if (name == "gpu") return BendSolverChoice::gpu;
  throw std::invalid_argument("unknown bend solver '" + name + "' (expected auto, cpu or gpu)");
}

void Track::good(std::vector<Vec3> positions, const RigidPose& frame_motion) {
  shape = std::move(positions);
  motion = frame_motion;
  lost_in_a_row = 0;
}

void Track::advance(const FrameResult& r) {
  if (r.ok)
    good(r.positions, r.motion);
  else
    lost();
}

void Track::lost() {
  motion = RigidPose{};
  if (++lost_in_a_row >= kRealignAfterLostFrames) shape.clear();
}

namespace {

// The slices within `gate` of RANSAC's refitted quadratic, where they are more than its inliers
// (4 mm): the shaft curve's first fit, before its robust refits.
std::vector<std::uint32_t> near_quadratic(const MedialAxisResult& medial, const CurveRansacResult& curve, double gate) {
  std::vector<std::uint32_t> near;
  for (std::size_t i = 0; i < medial.s.size(); ++i)
    if ((medial.points[i] - curve.curve.at(medial.s[i])).norm() < gate) near.push_back(static_cast<std::uint32_t>(i));
  return near.size() >= curve.inliers.size() ? near : curve.inliers;
}

}  // namespace

FrameResult FramePipeline::run(const cv::Mat& left, const cv::Mat& right, const cv::Mat& neighbour_left,
                               const Track& track) {
  Stages& s = *stages_;
  const auto frame_start = Clock::now();
  FrameResult r;
  for (const std::string& name : kStageNames) r.ms[name] = 0;
  const gpu::GpuCounters device_before = context_ ? context_->counters() : gpu::GpuCounters{};
  // Stereo on the host (OpenCV SGBM, the CPU SGM) is not the host work the counters watch; the
  // GPU SGM's host side (packing, the region, reading back) is, and its wait is a wait.
  const auto host_stereo_ms = [&] { return s.gpu_sgm ? 0.0 : r.ms["stereo"]; };
  const auto count = [&] {
    r.ms["total"] = ms_since(frame_start);
    const gpu::GpuCounters c = context_ ? context_->counters() - device_before : gpu::GpuCounters{};
    r.gpu_counters = {{"submissions", static_cast<double>(c.submissions)},
                      {"waits", static_cast<double>(c.waits)},
                      {"dispatches", static_cast<double>(c.dispatches)},
                      {"bytes_up", static_cast<double>(c.bytes_up)},
                      {"bytes_down", static_cast<double>(c.bytes_down)},
                      {"host_ms", r.ms["total"] - host_stereo_ms() - c.wait_ms},
                      {"gpu_ms", c.gpu_ms}};
  };
  const auto fail = [&](const std::string& stage, const std::string& why) {
    r.ok = false;
    // Most stages' reasons already start with their name.
    r.failure = why.rfind(stage + ":", 0) == 0 ? why : stage + ": " + why;
    count();
    return r;
  };
  const auto gpu_time = [&](const std::string& stage, const std::optional<double>& ms) {
    if (ms) r.gpu_ms[stage] += *ms;
  };
  if (!track.shape.empty() && track.shape.size() != stick_.surface.vertices.size())
    throw std::invalid_argument("the track's shape has " + std::to_string(track.shape.size()) +
                                " vertices, the template " + std::to_string(stick_.surface.vertices.size()));

  // The motion mask first: with the last shape it says where stereo matches. Bad images
  // fail as stereo's, which names them, before the mask sees them.
  const auto stereo_start = Clock::now();
  if (const std::string problem = stereo_input_problem(calibration_, left, right); !problem.empty()) {
    r.ms["stereo"] = ms_since(stereo_start);
    return fail("stereo", problem);
  }
  const double check_ms = ms_since(stereo_start);
  const MotionMaskResult mask = s.motion->run(neighbour_left, left);
  r.ms["motion_mask"] = mask.wall_ms;
  gpu_time("motion_mask", mask.gpu_ms);
  if (!mask.ok) return fail("motion mask", mask.failure);
  const auto region_start = Clock::now();
  const StereoRegion region = options_.restrict_stereo ? stereo_region(s.rectification, options_.stereo, mask.mask,
                                                                       track.shape, options_.stereo_region)
                                                       : StereoRegion{};
  const double region_ms = ms_since(region_start);
  // On the device the mask gates the cloud as it is made, and it stays there for ICP.
  StereoResult stereo = s.gpu_sgm ? s.gpu_sgm->run_moving(left, right, region, s.gpu_motion->device_mask(),
                                                          *s.moving_points)
                                  : s.stereo->run(left, right, region);
  gpu_time("stereo", stereo.gpu_ms);
  r.ms["stereo"] = check_ms + region_ms + stereo.wall_ms;
  r.stereo_points = stereo.cloud.size() + stereo.gated_points;
  r.stereo_rect = stereo.rect;
  r.stereo_min_disparity = stereo.min_disparity;
  r.stereo_disparities = stereo.num_disparities;
  if (!stereo.ok) return fail("stereo", stereo.failure);
  PruneResult moving;
  if (s.gpu_sgm) {
    moving.cloud = std::move(stereo.cloud);
  } else {
    moving = prune_by_mask(stereo.cloud, mask.mask);
    r.ms["motion_mask"] += moving.wall_ms;
    if (s.moving_points) s.moving_points->set(moving.cloud.points);
  }
  r.moving_points = moving.cloud.size();

  // The shape this frame starts from: the template aligned from scratch, or the last shape
  // moved rigidly onto this frame's cloud, then bent more or less where the cloud covers that
  // better.
  std::vector<Vec3> predicted;
  // The next pass's pruning to curve where a stage before it recorded it in its submission.
  std::optional<PassOnDevice::Made> made_on_device;
  if (track.shape.empty()) {
    const auto align_start = Clock::now();
    const GlobalAlignmentResult g = align_global(stick_.surface, s.axis, moving.cloud, options_.global);
    predicted.reserve(stick_.surface.vertices.size());
    for (const Vec3& x : stick_.surface.vertices) predicted.push_back(g.pose.apply(x));
    const PipelineOptions::CoveredStart& covered = options_.covered_start;
    if (!g.ok && g.refined && covered.enabled && g.fitness >= covered.min_fitness) {
      const CloudCoverage coverage(moving.cloud.points);
      if (facing_share_covered(stick_, coverage, predicted, stick_.labels.blade_vertices, 0) >= covered.min_blade_covered &&
          facing_share_covered(stick_, coverage, predicted, stick_.labels.shaft_vertices, 0) >= covered.min_shaft_covered)
        r.checks.covered_start_fitness = g.fitness;
    }
    r.ms["global_alignment"] = ms_since(align_start);  // with the coverage's
    if (!g.ok && r.checks.covered_start_fitness == 0) return fail("global alignment", g.failure);
    r.global_alignment = true;
    r.icp_fitness = g.fitness;
    r.icp_rmse = g.rmse;
  } else {
    s.icp->set_surface(with_positions(stick_.surface, track.shape));
    // On the gpu backend ICP's submission holds the bend search and the first pass's pruning to
    // curve too (its wall time their device work).
    std::optional<FirstPassAfterIcp> first_pass;
    IcpFollower* follower = nullptr;
    if (s.gpu_bend_search) {
      s.gpu_bend_search->follow(track.shape, *s.moving_points);
      follower = &first_pass.emplace(*s.gpu_bend_search, PassOnDevice(*s.gpu_medial, *s.gpu_offsets, stick_.surface,
                                                                      moving.cloud, s.moving_points.get()));
    }
    const IcpResult icp = follower ? s.gpu_icp->run_followed(moving.cloud.points, track.motion, s.moving_points.get(), follower)
                                   : s.icp->run(moving.cloud.points, track.motion, s.moving_points.get());
    if (first_pass) made_on_device = first_pass->take();
    r.ms["icp"] = icp.wall_ms;
    gpu_time("icp", icp.gpu_ms);
    r.icp_fitness = icp.fitness;
    r.icp_rmse = icp.rmse;
    r.icp_iterations = icp.iterations;
    if (!icp.ok) return fail("icp", icp.failure);
    r.motion = icp.pose;
    // The GPU search poses the shape itself (result()); the reference takes it posed.
    const auto posed_by_icp = [&] {
      std::vector<Vec3> posed;
      posed.reserve(track.shape.size());
      for (const Vec3& x : track.shape) posed.push_back(icp.pose.apply(x));
      return posed;
    };
    BendSearchResult searched = s.gpu_bend_search
                                    ? s.gpu_bend_search->result(icp.pose)
                                    : search_bend(stick_, posed_by_icp(), moving.cloud.points, options_.bend_search);
    r.ms["bend_search"] = searched.wall_ms;
    gpu_time("bend_search", searched.gpu_ms);
    r.bend_scale = searched.scale;
    r.shaft_covered = searched.covered;
    predicted = std::move(searched.shape);
  }

  std::vector<Vec3> before_last_pass;
  // With the GPU bend step the final alignment follows the last pass's bend in its submission.
  std::optional<FinalAlignmentAfterBend> aligned_after_bend;
  // And each pass before the last, the next pass's pruning to curve in its submission.
  std::optional<NextPassAfterBend> next_pass;
  const int passes = std::max(1, options_.passes);
  for (int pass = 0; pass < passes; ++pass) {
    before_last_pass = predicted;
    // Second pruning: keep what lies on the predicted shape (drops gloves, arms, puck). Then the
    // medial axis: each kept point's plane through the axis, from its surface point's normal and
    // offset on the predicted shape, and the slices' points of those planes.
    std::vector<Vec3> offsets;  // per vertex; made on the device, only the line's
    MedialStageResult near;
    if (made_on_device) {
      offsets = std::move(made_on_device->first);
      near = std::move(made_on_device->second);
    } else {
      const auto offsets_start = Clock::now();
      offsets = deformed_offsets(s.axial, swing_rotations(stick_.volume, predicted, s.axis.direction, stick_.labels.blade_vertices));
      r.ms["medial_axis"] += ms_since(offsets_start);
      s.medial->set_shape(with_positions(stick_.surface, predicted), offsets);
      near = s.medial->run(moving.cloud, s.moving_points.get());
    }
    made_on_device.reset();
    r.ms["prune"] += near.prune.wall_ms;
    gpu_time("prune", near.prune.gpu_ms);
    r.kept_points = near.prune.cloud.size();
    if (!near.prune.ok) return fail("second pruning", near.prune.failure);
    const MedialAxisResult& medial = near.medial;
    r.ms["medial_axis"] += medial.wall_ms;
    gpu_time("medial_axis", near.medial_gpu_ms);
    r.medial_slices = medial.points.size();
    if (!medial.ok) return fail("medial axis", medial.failure);

    const CurveRansacResult curve = s.curve->run(medial.s, medial.points, near.curve);
    r.ms["curve"] += curve.wall_ms;
    gpu_time("curve", curve.gpu_ms);
    r.ransac_inliers = curve.best_inliers;
    r.curve_rmse = curve.rmse;
    if (!curve.ok) return fail("curve", curve.failure);
    r.curve = fit_shaft_curve(medial.s, medial.points, near_quadratic(medial, curve, options_.curve_gate_m),
                              options_.curve_fit);

    // Bend step: the constraint line onto the curve (plus each vertex's offset), the blade
    // held lightly where the predicted shape has it, so it cannot roll about the line.
    const fem::StickTargets targets = stick_targets(r.curve, s.axial, offsets, stick_.labels.constraint_line,
                                                    s.blade_constraint_vertices, predicted);
    const std::vector<fem::PositionConstraint> constraints = fem::make_stick_constraints(targets, options_.weights);
    fem::SolveFollower* follower = nullptr;
    if (pass + 1 < passes && s.gpu_bend && s.gpu_medial && s.gpu_offsets)
      follower = &next_pass.emplace(
          PassOnDevice(*s.gpu_medial, *s.gpu_offsets, stick_.surface, moving.cloud, s.moving_points.get()));
    else if (pass + 1 == passes && options_.final_alignment && s.gpu_bend && s.gpu_icp)
      follower = &aligned_after_bend.emplace(*s.gpu_icp, stick_.surface, near.prune.cloud.points);
    fem::SolveResult bent = follower ? s.gpu_bend->solve_followed(constraints, predicted, follower)
                                     : s.bend->solve(constraints, predicted);
    r.ms["fem"] += bent.milliseconds;
    gpu_time("fem", bent.gpu_milliseconds);
    r.fem_iterations += bent.outer_iterations;
    r.fem_linear_iterations += bent.linear_iterations;
    if (!bent.converged && s.bend_fallback) {
      aligned_after_bend.reset();  // they followed the shape the fallback replaces
      next_pass.reset();
      bent = s.bend_fallback->solve(constraints, predicted);
      r.ms["fem"] += bent.milliseconds;
      ++r.fem_cpu_fallbacks;
    }
    r.fem_residual = bent.gpu_milliseconds ? bent.relative_residual : bent.last_update_m;
    r.fem_converged = bent.converged;
    if (!bent.converged) return fail("fem", bent.message);
    if (next_pass) made_on_device = next_pass->take();
    next_pass.reset();
    double line_sum = 0;  // the line's constraints come first, in its order
    for (std::size_t i = 0; i < targets.line_vertices.size(); ++i)
      line_sum += (bent.positions[static_cast<std::size_t>(constraints[i].vertex)] - constraints[i].target).squaredNorm();
    r.checks.line_residual_mm = 1000 * std::sqrt(line_sum / static_cast<double>(std::max<std::size_t>(1, targets.line_vertices.size())));
    predicted = bent.positions;
    r.cloud = std::move(near.prune.cloud);
  }
  r.positions = predicted;
  for (const std::int32_t v : stick_.labels.shaft_vertices) {
    const auto i = static_cast<std::size_t>(v);
    r.checks.last_pass_change_mm = std::max(r.checks.last_pass_change_mm, 1000 * (predicted[i] - before_last_pass[i]).norm());
  }

  // Final alignment: the bent shape moved rigidly onto the kept cloud.
  if (options_.final_alignment) {
    if (!aligned_after_bend) s.icp->set_surface(with_positions(stick_.surface, r.positions));
    const IcpResult fin = aligned_after_bend ? aligned_after_bend->result() : s.icp->run(r.cloud.points, RigidPose{});
    r.ms["final_alignment"] = fin.wall_ms;
    gpu_time("final_alignment", fin.gpu_ms);
    r.final_fitness = fin.fitness;
    if (fin.ok)
      for (Vec3& x : r.positions) x = fin.pose.apply(x);
  }
  measure_checks(r, track);
  r.tet_strain = equivalent_strain(stick_.volume, r.positions);
  r.ok = true;
  count();
  return r;
}

}  // namespace sb
