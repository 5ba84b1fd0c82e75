#include "app/compare_command.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <memory>
#include <numbers>

#include "analysis/bend_angles.h"
#include "benchmarks/shot_frames.h"
#include "fem_gpu/corotational_gpu.h"
#include "geometry/files.h"
#include "geometry/stats.h"
#include "pipeline/frame_pipeline.h"
#include "pipeline/parity.h"
#include "pipeline/shaft_offsets.h"
#include "pipeline/shaft_offsets_gpu.h"
#include "runtime/context.h"

namespace sb::app {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// One stage pair's differences over all frames against its tolerance (pipeline/parity.h): max
// and RMS of |gpu - cpu| per element.
struct StageDifference {
  const parity::Tolerance& tolerance;
  double max = 0, sum_squared = 0;
  std::size_t count = 0, within = 0;  // within: differences at or under the tolerance
  void add(double cpu, double gpu) {
    const double d = std::abs(gpu - cpu);
    max = std::max(max, std::isfinite(d) ? d : std::numeric_limits<double>::infinity());
    sum_squared += d * d;
    ++count;
    if (tolerance.within(cpu, gpu)) ++within;
  }
  double rms() const { return count ? std::sqrt(sum_squared / static_cast<double>(count)) : 0; }
  bool ok() const { return count > 0 && within == count; }
};

TriangleMesh with_positions(const TriangleMesh& surface, const std::vector<Vec3>& positions) {
  return {positions, surface.triangles};
}

// RANSAC's input for one frame: the CPU's fitted shaft curve sampled every 1 cm with a fixed
// pseudo-random 1 mm scatter and every seventh sample thrown 2 cm off (outliers), so both
// scorers see a medial axis like the pipeline's with a known answer.
void curve_input(const ShaftCurve& curve, std::vector<double>& s, std::vector<Vec3>& points) {
  s.clear();
  points.clear();
  int i = 0;
  for (double u = curve.s_min; u <= curve.s_max; u += 0.01, ++i) {
    const double phase = 2.3999632 * i;  // golden angle: scatter without a pattern
    Vec3 p = curve.at(u) + 0.001 * Vec3(std::cos(phase), std::sin(phase), std::cos(1.7 * phase));
    if (i % 7 == 3) p += Vec3(0.02, -0.015, 0.01);
    s.push_back(u);
    points.push_back(p);
  }
}

}  // namespace

void add_compare_command(CLI::App& app, const std::string& device) {
  struct Args {
    std::string shot, json_path;
    int frames = 6;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "GPU stages against their CPU references on the same inputs; non-zero exit when out of tolerance");
  cmd->add_option("SHOT", args->shot, "shot directory (default: a small synthetic slap shot made on the fly)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--frames", args->frames, "frames from the start of the shot")->check(CLI::Range(2, 10000))->capture_default_str();
  cmd->add_option("--json", args->json_path, "also write the table here (schema: benchmarks/README.md)");
  cmd->callback([args, &device] {
    if (!args->json_path.empty()) check_file_destination(args->json_path);  // before minutes of work
    fs::path shot_dir = args->shot;
    const bool temporary = shot_dir.empty();
    if (temporary) shot_dir = bench::synthesize_temporary_shot(args->frames, "compare");
    const bench::LoadedFrames frames = bench::load_frames(shot_dir, args->frames);
    const StickTemplate stick = bench::shot_template(shot_dir);
    if (temporary) fs::remove_all(shot_dir);
    gpu::DeviceOptions device_options;
    device_options.name_filter = device;
    std::unique_ptr<gpu::Context> context;
    try {
      context = gpu::Context::create(device_options);
    } catch (const gpu::NoDeviceError& e) {
      throw std::runtime_error(std::string(e.what()) + " (compare needs a Vulkan device; lavapipe will do)");
    }
    const PipelineOptions options;

    StageDifference stereo{parity::kStereoDisparity}, stereo_points{parity::kStereoPoints}, mask{parity::kMotionMask},
        prune{parity::kClosestPoint}, medial{parity::kMedialAxis}, icp_t{parity::kIcpTranslation},
        icp_r{parity::kIcpRotation}, curve{parity::kCurveInliers}, bend{parity::kFemPositions},
        search_score{parity::kBendSearchScore}, search_shape{parity::kBendSearchShape}, shaft_offsets{parity::kShaftOffsets}, angles{parity::kBendAngles},
        shape{parity::kShape};
    BendAngles max_cpu, max_gpu;             // each backend's maxima over the frames both kept
    double frame_angles_apart = 0;           // the most one frame's angle differs
    std::vector<double> frame_shape_rms_mm;  // per frame both kept, the RMS between their shapes

    FramePipeline cpu(stick, frames.shot.calibration, Backend::cpu, nullptr, options);
    FramePipeline gpu_pipeline(stick, frames.shot.calibration, Backend::gpu, context.get(), options);
    const StereoRectification rectification = make_rectification(frames.shot.calibration);
    CpuSgmStereo cpu_stereo(rectification, frames.shot.calibration, options.stereo, options.sgm);
    GpuSgmStereo gpu_stereo(*context, rectification, frames.shot.calibration, options.stereo, options.sgm,
                            /*read_back_disparity=*/true);
    CpuMotionMask cpu_mask(options.motion);
    GpuMotionMask gpu_mask(*context, options.motion);
    CpuSurfaceCorrespondence cpu_closest;  // the CPU backend's own stage: same algorithm, double
    GpuSurfaceCorrespondence gpu_closest(*context);
    const AxialFrame axial = axial_frame(stick);
    const MedialShape medial_shape{axial.s, stick.labels.shaft_length};
    CpuMedialAxis cpu_medial(medial_shape, options.prune, options.medial);
    CpuIcp cpu_icp(options.icp);
    GpuIcp gpu_icp(*context, options.icp);
    GpuBendSearch gpu_search(*context, stick, options.bend_search);
    GpuShaftOffsets gpu_offsets(*context, stick.volume, axial, stick.labels.axis_direction, stick.labels.constraint_line,
                                stick.labels.blade_vertices);
    CpuCurveRansac cpu_curve(options.curve);
    GpuCurveRansac gpu_curve(*context, options.curve, /*read_back_scores=*/true);  // every score compared
    // The gpu backend's way: the curve's RANSAC in the medial axis's submission.
    GpuCurveRansac chained_curve(*context, options.curve);
    GpuMedialAxis gpu_medial(*context, medial_shape, options.prune, options.medial, &chained_curve);
    fem::CpuBendSolver cpu_bend(stick.volume, options.material, options.fem);
    fem::GpuCorotationalSolver gpu_bend(*context, stick.volume, options.material, options.gpu_fem);
    const std::vector<std::int32_t> blade_held = blade_constraint_vertices(stick.labels, stick.surface.vertices.size());

    Track track_cpu, track_gpu;
    std::vector<std::string> failures;
    for (std::size_t k = 0; k < frames.left.size(); ++k) {
      const cv::Mat& neighbour = k > 0 ? frames.left[k - 1] : frames.left[k + 1];
      // Each stage pair on the same inputs.
      const MotionMaskResult ma = cpu_mask.run(neighbour, frames.left[k]);
      const MotionMaskResult mb = gpu_mask.run(neighbour, frames.left[k]);
      if (ma.mask.size() != mb.mask.size() || ma.mask.type() != mb.mask.type())
        mask.add(0, std::numeric_limits<double>::infinity());
      else
        for (int y = 0; y < ma.mask.rows; ++y)
          for (int x = 0; x < ma.mask.cols; ++x) mask.add(ma.mask.at<std::uint8_t>(y, x), mb.mask.at<std::uint8_t>(y, x));

      const FrameResult a = cpu.run(frames.left[k], frames.right[k], neighbour, track_cpu);
      const FrameResult b = gpu_pipeline.run(frames.left[k], frames.right[k], neighbour, track_gpu);
      if (!a.ok) failures.push_back("frame " + std::to_string(k) + " cpu: " + a.failure);
      if (!b.ok) failures.push_back("frame " + std::to_string(k) + " gpu: " + b.failure);
      if (a.ok) {
        // Stereo: SGM over the region the CPU pipeline matched; the GPU's cloud against its own
        // disparities reprojected on the host.
        StereoRegion region;
        region.rect = a.stereo_rect;
        region.min_disparity = a.stereo_min_disparity;
        region.num_disparities = a.stereo_disparities;
        const StereoResult sa = cpu_stereo.run(frames.left[k], frames.right[k], region);
        const StereoResult sb = gpu_stereo.run(frames.left[k], frames.right[k], region);
        if (sa.ok && sb.ok) {
          stereo.add(0, compare_disparities(sa.disparity, sb.disparity).share());
          const StereoResult again = reproject_disparity(rectification, frames.shot.calibration, sb.disparity, options.stereo);
          if (again.cloud.size() != sb.cloud.size())
            stereo_points.add(0, std::numeric_limits<double>::infinity());
          else
            for (std::size_t i = 0; i < sb.cloud.size(); ++i)
              stereo_points.add(0, 1000 * (sb.cloud.points[i] - again.cloud.points[i]).norm());
        } else {
          stereo.add(0, std::numeric_limits<double>::infinity());
        }
        // Second pruning: the CPU's kept cloud against the CPU's shape.
        cpu_closest.set_surface(with_positions(stick.surface, a.positions));
        gpu_closest.set_surface(with_positions(stick.surface, a.positions));
        const SurfacePruneResult pa = SurfacePrune(cpu_closest, options.prune).run(a.cloud, RigidPose{});
        const SurfacePruneResult pb = SurfacePrune(gpu_closest, options.prune).run(a.cloud, RigidPose{});
        // The CPU's search stops at the cut-off (a point beyond gets the cut-off): the GPU's
        // distances count up to it, so a point the two keep differently differs.
        const auto cut = static_cast<float>(options.prune.max_distance);
        for (std::size_t i = 0; i < pa.distances.size() && i < pb.distances.size(); ++i)
          prune.add(pa.distances[i], std::min(pb.distances[i], cut));
        // Second pruning and medial axis: the same cloud on the CPU's shape. A slice one side
        // keeps and the other drops counts as out.
        const std::vector<Vec3> offsets = deformed_offsets(
            axial, swing_rotations(stick.volume, a.positions, stick.labels.axis_direction, stick.labels.blade_vertices));
        cpu_medial.set_shape(with_positions(stick.surface, a.positions), offsets);
        gpu_medial.set_shape(with_positions(stick.surface, a.positions), offsets);
        const MedialStageResult medial_cpu = cpu_medial.run(a.cloud), medial_gpu = gpu_medial.run(a.cloud);
        if (medial_cpu.medial.slices.size() != medial_gpu.medial.slices.size())
          medial.add(0, std::numeric_limits<double>::infinity());
        for (std::size_t j = 0; j < medial_cpu.medial.slices.size() && j < medial_gpu.medial.slices.size(); ++j) {
          const MedialSlice &slice_cpu = medial_cpu.medial.slices[j], &slice_gpu = medial_gpu.medial.slices[j];
          if (slice_cpu.kept != slice_gpu.kept)
            medial.add(0, std::numeric_limits<double>::infinity());
          else if (slice_cpu.kept)
            medial.add(0, 1000 * (slice_cpu.point - slice_gpu.point).norm());
        }
        if (medial_cpu.medial.ok && medial_gpu.medial.ok) {
          // The RANSAC scored on the device's slices against the CPU's on its own (inliers in
          // index order on both): a different winner fails the row.
          const CurveRansacResult on_cpu = cpu_curve.run(medial_cpu.medial.s, medial_cpu.medial.points);
          const CurveRansacResult on_gpu =
              chained_curve.run(medial_gpu.medial.s, medial_gpu.medial.points, medial_gpu.curve);
          std::vector<std::uint32_t> differ;
          std::set_symmetric_difference(on_cpu.inliers.begin(), on_cpu.inliers.end(), on_gpu.inliers.begin(),
                                        on_gpu.inliers.end(), std::back_inserter(differ));
          curve.add(0, on_cpu.best_hypothesis == on_gpu.best_hypothesis ? static_cast<double>(differ.size())
                                                                        : std::numeric_limits<double>::infinity());
        }
        // ICP: this frame's kept cloud against the previous CPU shape, from the previous move.
        if (!track_cpu.shape.empty()) {
          cpu_icp.set_surface(with_positions(stick.surface, track_cpu.shape));
          gpu_icp.set_surface(with_positions(stick.surface, track_cpu.shape));
          const IcpResult ia = cpu_icp.run(a.cloud.points, track_cpu.motion);
          const IcpResult ib = gpu_icp.run(a.cloud.points, track_cpu.motion);
          icp_t.add(0, 1000 * (ia.pose.translation - ib.pose.translation).norm());
          icp_r.add(0, rotation_between_deg(ia.pose, ib.pose));
          // The bend search from the CPU's ICP pose, on the kept cloud (the pipeline's runs on
          // the moving one); a candidate chosen on one side only puts the shape row out.
          std::vector<Vec3> posed;
          for (const Vec3& x : track_cpu.shape) posed.push_back(ia.pose.apply(x));
          const BendSearchResult search_cpu = search_bend(stick, posed, a.cloud.points, options.bend_search);
          const BendSearchResult search_gpu = gpu_search.run(track_cpu.shape, ia.pose, a.cloud.points);
          for (std::size_t c = 0; c < search_cpu.candidate_scores.size() && c < search_gpu.candidate_scores.size(); ++c)
            search_score.add(search_cpu.candidate_scores[c], search_gpu.candidate_scores[c]);
          // The shape on the host and as the device makes it for the first pass (bend_shape.comp).
          search_shape.add(0, search_cpu.scale == search_gpu.scale
                                  ? 1000 * std::max(largest_distance(search_cpu.shape, search_gpu.shape),
                                                    largest_distance(search_cpu.shape, gpu_search.device_shape()))
                                  : std::numeric_limits<double>::infinity());
        }
        // The bend step: the CPU's curve with the offsets and the blade of the previous CPU shape
        // moved by this frame's ICP, from there, as a pass of the pipeline poses it.
        if (!track_cpu.shape.empty()) {
          std::vector<Vec3> start;
          for (const Vec3& x : track_cpu.shape) start.push_back(a.motion.apply(x));
          const std::vector<Vec3> start_offsets =
              deformed_offsets(axial, swing_rotations(stick.volume, start, stick.labels.axis_direction, stick.labels.blade_vertices));
          // The same offsets made on the device (the gpu backend's, for a pass after another stage).
          const std::optional<std::vector<Vec3>> device_offsets = gpu_offsets.run(start);
          shaft_offsets.add(0, device_offsets ? 1000 * largest_distance(start_offsets, *device_offsets)
                                              : std::numeric_limits<double>::infinity());
          const std::vector<fem::PositionConstraint> constraints = fem::make_stick_constraints(
              stick_targets(a.curve, axial, start_offsets, stick.labels.constraint_line, blade_held, start), options.weights);
          const fem::SolveResult fa = cpu_bend.solve(constraints, start), fb = gpu_bend.solve(constraints, start);
          const double apart = fa.converged && fb.converged ? largest_distance(fa.positions, fb.positions)
                                                             : std::numeric_limits<double>::infinity();
          bend.add(0, 1000 * apart);
        }
        std::vector<double> s;
        std::vector<Vec3> points;
        curve_input(a.curve, s, points);
        const CurveRansacResult ca = cpu_curve.run(s, points);
        const CurveRansacResult cb = gpu_curve.run(s, points);
        std::vector<std::uint32_t> inliers_a = ca.inliers, inliers_b = cb.inliers, only;
        std::sort(inliers_a.begin(), inliers_a.end());
        std::sort(inliers_b.begin(), inliers_b.end());
        std::set_symmetric_difference(inliers_a.begin(), inliers_a.end(), inliers_b.begin(), inliers_b.end(), std::back_inserter(only));
        curve.add(0, static_cast<double>(only.size()));
        // Every hypothesis' score and the winner too: any difference fails the row.
        if (ca.scores != cb.scores || ca.best_hypothesis != cb.best_hypothesis || ca.best_sample != cb.best_sample)
          curve.add(0, std::numeric_limits<double>::infinity());
      }
      // The two pipelines end to end, each on its own track: the shot's maxima and the median
      // frame's distance make the rows; single frames are printed below the table.
      if (a.ok && b.ok) {
        const BendAngles aa = bend_angles(stick, a.positions), ab = bend_angles(stick, b.positions);
        max_cpu.ab_deg = std::max(max_cpu.ab_deg, aa.ab_deg);
        max_cpu.ac_deg = std::max(max_cpu.ac_deg, aa.ac_deg);
        max_gpu.ab_deg = std::max(max_gpu.ab_deg, ab.ab_deg);
        max_gpu.ac_deg = std::max(max_gpu.ac_deg, ab.ac_deg);
        frame_angles_apart = std::max({frame_angles_apart, std::abs(aa.ab_deg - ab.ab_deg), std::abs(aa.ac_deg - ab.ac_deg)});
        double sum = 0;
        for (std::size_t v = 0; v < a.positions.size(); ++v) sum += (a.positions[v] - b.positions[v]).squaredNorm();
        frame_shape_rms_mm.push_back(1000 * std::sqrt(sum / static_cast<double>(std::max<std::size_t>(1, a.positions.size()))));
      } else if (a.ok != b.ok) {
        angles.add(0, std::numeric_limits<double>::infinity());  // one backend lost the frame
      }
      track_cpu.advance(a);
      track_gpu.advance(b);
    }
    if (!frame_shape_rms_mm.empty()) {
      angles.add(max_cpu.ab_deg, max_gpu.ab_deg);
      angles.add(max_cpu.ac_deg, max_gpu.ac_deg);
      shape.add(0, median(frame_shape_rms_mm));
    }

    std::printf("compare on %s: %zu frames of %s\n", context->device_name().c_str(), frames.left.size(),
                temporary ? "a synthetic slap shot" : shot_dir.string().c_str());
    std::printf("%-16s %6s %12s %12s %12s %13s %8s  %s\n", "stage", "unit", "max", "rms", "tolerance", "within", "", "why");
    json rows = json::array();
    bool all_ok = true;
    for (const StageDifference* d : {&stereo, &stereo_points, &mask, &prune, &medial, &icp_t, &icp_r, &search_score, &search_shape, &shaft_offsets, &curve, &bend, &angles, &shape}) {
      const std::string within = std::to_string(d->within) + "/" + std::to_string(d->count);
      const parity::Tolerance& t = d->tolerance;
      std::printf("%-16s %6s %12.4g %12.4g %12.4g %13s %8s  %s\n", std::string(t.name).c_str(), std::string(t.unit).c_str(),
                  d->max, d->rms(), t.absolute, within.c_str(), d->count == 0 ? "NO DATA" : d->ok() ? "ok" : "OUT",
                  std::string(t.why).c_str());
      // JSON has no infinity: null where a backend lost a frame the other kept.
      const json max = std::isfinite(d->max) ? json(d->max) : json(nullptr);
      const json rms = std::isfinite(d->rms()) ? json(d->rms()) : json(nullptr);
      rows.push_back({{"stage", t.name},    {"unit", t.unit},       {"max", max},
                      {"rms", rms},         {"count", d->count},    {"within", d->within},
                      {"tolerance", t.absolute}, {"relative_tolerance", t.relative}, {"ok", d->ok()}, {"why", t.why}});
      all_ok = all_ok && d->ok();
    }
    if (!frame_shape_rms_mm.empty())
      std::printf("end to end, single frames: angles up to %.4g deg apart, shapes up to %.4g mm RMS apart\n",
                  frame_angles_apart, *std::max_element(frame_shape_rms_mm.begin(), frame_shape_rms_mm.end()));
    for (const std::string& f : failures) std::printf("  %s\n", f.c_str());
    if (!args->json_path.empty()) {
      const json j = {{"format", "stickbend-compare"}, {"version", 1},          {"device", context->device_name()},
                      {"frames", frames.left.size()},  {"stages", rows},        {"failures", failures},
                      {"ok", all_ok}};
      write_file_atomically(args->json_path, [&](std::ostream& out) { out << j.dump(1) << '\n'; }, false);
      std::printf("wrote %s\n", args->json_path.c_str());
    }
    if (!all_ok) {
      std::printf("compare: some stages are out of tolerance (or have no data)\n");
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace sb::app
