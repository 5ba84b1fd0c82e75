#include "reconstruction/surface_correspondence.h"

#include <algorithm>
#include <array>

#include "reconstruction/vertex_kdtree.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "compute_shaders/surface_correspondence.h"
#include "geometry/parallel.h"
#include "geometry/stats.h"
#include "reconstruction/internal.h"

namespace sb {

using detail::Clock;

SurfaceModel SurfaceModel::from_mesh(const TriangleMesh& mesh) {
  SurfaceModel m;
  m.vertices = mesh.vertices;
  m.triangles = mesh.triangles;
  m.ring_offsets.assign(m.vertices.size() + 1, 0u);
  for (const Triangle& t : m.triangles) {
    for (std::int32_t v : t) {
      if (v < 0 || static_cast<std::size_t>(v) >= m.vertices.size()) throw std::invalid_argument("surface: bad vertex index");
      ++m.ring_offsets[static_cast<std::size_t>(v) + 1];
    }
  }
  for (std::size_t v = 0; v < m.vertices.size(); ++v) m.ring_offsets[v + 1] += m.ring_offsets[v];
  m.ring_triangles.resize(m.ring_offsets.back());
  std::vector<std::uint32_t> fill(m.ring_offsets.begin(), m.ring_offsets.end() - 1);
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    for (std::int32_t v : m.triangles[t]) m.ring_triangles[fill[static_cast<std::size_t>(v)]++] = static_cast<std::uint32_t>(t);
  }
  m.normals.reserve(m.triangles.size());
  for (const Triangle& f : m.triangles) {
    const Vec3& a = m.vertices[static_cast<std::size_t>(f[0])];
    const Vec3& b = m.vertices[static_cast<std::size_t>(f[1])];
    const Vec3& c = m.vertices[static_cast<std::size_t>(f[2])];
    m.normals.push_back((b - a).cross(c - a).normalized());
    const Vec3 centre = (a + b + c) / 3;
    const double radius = std::max({(a - centre).norm(), (b - centre).norm(), (c - centre).norm()});
    m.balls.emplace_back(centre.x(), centre.y(), centre.z(), radius * (1 + 1e-12) + 1e-15);  // over double rounding
    m.longest_edge = std::max({m.longest_edge, (b - a).norm(), (c - b).norm(), (a - c).norm()});
  }
  return m;
}

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

struct CpuSurfaceCorrespondence::Tree {
  VertexCloud cloud;
  VertexTree tree;
  explicit Tree(const std::vector<Vec3>& v) : cloud{&v}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
};

namespace {

// No point of triangle t lies nearer to p than this (its ball says so).
double ball_distance(const SurfaceModel& m, std::size_t t, const Vec3& p) {
  const Eigen::Vector4d& ball = m.balls[t];
  return (p - ball.head<3>()).norm() - ball[3];
}

SurfacePoint on_one_triangle(const SurfaceModel& m, std::int32_t t, const Vec3& p) {
  const Triangle& f = m.triangles[static_cast<std::size_t>(t)];
  SurfacePoint out;
  out.point = closest_point_on_triangle(p, m.vertices[static_cast<std::size_t>(f[0])],
                                        m.vertices[static_cast<std::size_t>(f[1])], m.vertices[static_cast<std::size_t>(f[2])]);
  out.normal = m.normals[static_cast<std::size_t>(t)];
  out.distance = (p - out.point).norm();
  out.triangle = t;
  return out;
}

// Whether q, on triangle f, lies on its boundary: a barycentric coordinate (by sub-areas) near 0.
bool on_boundary(const SurfaceModel& m, const Triangle& f, const Vec3& q) {
  const Vec3& a = m.vertices[static_cast<std::size_t>(f[0])];
  const Vec3& b = m.vertices[static_cast<std::size_t>(f[1])];
  const Vec3& c = m.vertices[static_cast<std::size_t>(f[2])];
  const double area = (b - a).cross(c - a).norm();
  constexpr double tolerance = 1e-9;
  return (b - q).cross(c - q).norm() <= tolerance * area || (c - q).cross(a - q).norm() <= tolerance * area ||
         (a - q).cross(b - q).norm() <= tolerance * area;
}

}  // namespace

namespace {

// point_on_triangle from the closest point on its triangle, which the caller has found.
SurfacePoint finish_on_triangle(const SurfaceModel& m, SurfacePoint best, const Vec3& p) {
  const Triangle& f = m.triangles[static_cast<std::size_t>(best.triangle)];
  if (!on_boundary(m, f, best.point)) return best;
  constexpr double tie = 1e-12;  // m: far below float rounding, far above double's
  for (const std::int32_t v : f) {
    for (std::uint32_t k = m.ring_offsets[static_cast<std::size_t>(v)]; k < m.ring_offsets[static_cast<std::size_t>(v) + 1];
         ++k) {
      const auto other = static_cast<std::int32_t>(m.ring_triangles[k]);
      if (other == best.triangle || ball_distance(m, static_cast<std::size_t>(other), p) > best.distance + tie) continue;
      const SurfacePoint q = on_one_triangle(m, other, p);
      if (q.distance < best.distance - tie || (q.distance <= best.distance + tie && other < best.triangle)) best = q;
    }
  }
  return best;
}

}  // namespace

SurfacePoint point_on_triangle(const SurfaceModel& m, std::int32_t t, const Vec3& p) {
  return finish_on_triangle(m, on_one_triangle(m, t, p), p);
}

SurfacePoint closest_on_rings(const SurfaceModel& m, std::span<const std::uint32_t> vertices, const Vec3& p,
                              RingChoice* choice) {
  SurfacePoint out;
  out.distance = std::numeric_limits<double>::infinity();
  double best = 0;  // squared
  // A lower bound of every other triangle's distance: exact (squared) where tested, the ball's
  // where the ball left it out.
  double others_squared = std::numeric_limits<double>::infinity();
  double others_ball = std::numeric_limits<double>::infinity();
  // Neighbouring vertices share triangles; each is tested once, in the ring of the first of
  // its vertices in the list (a repeat could not win: ties go to the first seen).
  for (std::size_t j = 0; j < vertices.size(); ++j) {
    const std::uint32_t v = vertices[j];
    if (v >= m.vertices.size()) break;
    const auto earlier = vertices.first(j);
    for (std::uint32_t k = m.ring_offsets[v]; k < m.ring_offsets[v + 1]; ++k) {
      const std::uint32_t t = m.ring_triangles[k];
      const Triangle& f = m.triangles[t];
      if (std::ranges::any_of(f, [&](std::int32_t corner) {
            return std::ranges::find(earlier, static_cast<std::uint32_t>(corner)) != earlier.end();
          }))
        continue;
      // Not nearer than the best so far (a tie goes to the first seen anyway).
      if (out.triangle >= 0) {
        const double ball = ball_distance(m, static_cast<std::size_t>(t), p);
        if (ball > out.distance) {
          others_ball = std::min(others_ball, ball);
          continue;
        }
      }
      const Vec3 x = closest_point_on_triangle(p, m.vertices[static_cast<std::size_t>(f[0])],
                                               m.vertices[static_cast<std::size_t>(f[1])],
                                               m.vertices[static_cast<std::size_t>(f[2])]);
      const double e = (p - x).squaredNorm();
      if (out.triangle < 0 || e < best) {
        if (out.triangle >= 0) others_squared = std::min(others_squared, best);
        best = e;
        out.point = x;
        out.distance = std::sqrt(e);  // as (p - x).norm()
        out.triangle = static_cast<std::int32_t>(t);
      } else {
        others_squared = std::min(others_squared, e);
      }
    }
  }
  if (choice) {
    choice->triangle = out.triangle;
    choice->others = std::min(std::sqrt(others_squared), others_ball);
  }
  if (out.triangle < 0) return out;
  out.normal = m.normals[static_cast<std::size_t>(out.triangle)];
  return finish_on_triangle(m, out, p);
}

CpuSurfaceCorrespondence::CpuSurfaceCorrespondence() = default;
CpuSurfaceCorrespondence::~CpuSurfaceCorrespondence() = default;

void CpuSurfaceCorrespondence::set_surface(const TriangleMesh& surface) {
  tree_.reset();
  model_ = SurfaceModel::from_mesh(surface);
  if (!model_.vertices.empty()) tree_ = std::make_unique<Tree>(model_.vertices);
  triangles_.set(model_);
}

namespace {

// The rings' vertices in index order, to compare two searches' rings.
std::array<std::uint32_t, CORRESPONDENCE_NEAREST> ring_set(std::span<const std::uint32_t> nearest) {
  std::array<std::uint32_t, CORRESPONDENCE_NEAREST> set;
  std::copy_n(nearest.begin(), CORRESPONDENCE_NEAREST, set.begin());
  std::sort(set.begin(), set.end());
  return set;
}

}  // namespace

SurfacePoint CpuSurfaceCorrespondence::closest(const Vec3& p, NearestVertices* found, LastChoice* last) const {
  SurfacePoint out;
  if (!tree_) {
    out.distance = std::numeric_limits<double>::infinity();
    return out;
  }
  // The same search as the shader: the rings of the CORRESPONDENCE_NEAREST nearest vertices
  // (the candidates and one more found where the caller asks how long they stay the nearest).
  static_assert(kNearestCandidates >= CORRESPONDENCE_NEAREST);
  std::array<std::uint32_t, kNearestCandidates + 1> nearest;
  nearest.fill(0xffffffffu);
  std::array<double, kNearestCandidates + 1> d2{};
  const std::size_t count = tree_->tree.knnSearch(p.data(), found ? nearest.size() : CORRESPONDENCE_NEAREST,
                                                  nearest.data(), d2.data());
  if (found) {
    std::copy_n(nearest.begin(), kNearestCandidates, found->candidates.begin());
    found->nearest = count > 0 ? std::sqrt(d2[0]) : std::numeric_limits<double>::infinity();
    // With no other vertex none can come nearer.
    found->outside = count > kNearestCandidates ? std::sqrt(d2[kNearestCandidates]) : std::numeric_limits<double>::infinity();
  }
  const std::span<const std::uint32_t> rings(nearest.data(), CORRESPONDENCE_NEAREST);
  if (!last) return closest_on_rings(model_, rings, p);
  last->rings = ring_set(rings);
  last->at = p;
  return closest_on_rings(model_, rings, p, &last->choice);
}

std::optional<SurfacePoint> CpuSurfaceCorrespondence::closest_from(const Vec3& p, double moved,
                                                                   const NearestVertices& found,
                                                                   LastChoice* last) const {
  // Far above double rounding of the distances (about 1e-15 m), far below any move that counts.
  constexpr double slack = 1e-12;
  // The candidates nearest to p now, nearest first, as a new search orders them.
  std::array<std::pair<double, std::uint32_t>, kNearestCandidates> by_distance;
  for (std::size_t k = 0; k < kNearestCandidates; ++k) {
    const std::uint32_t v = found.candidates[k];
    by_distance[k] = {v < model_.vertices.size() ? (model_.vertices[v] - p).squaredNorm()
                                                 : std::numeric_limits<double>::infinity(),
                      v};
  }
  std::partial_sort(by_distance.begin(), by_distance.begin() + CORRESPONDENCE_NEAREST, by_distance.end());
  // Every vertex that is not a candidate is at least outside - moved away now.
  if (!(std::sqrt(by_distance[CORRESPONDENCE_NEAREST - 1].first) + moved + slack < found.outside)) return std::nullopt;
  std::array<std::uint32_t, CORRESPONDENCE_NEAREST> nearest;
  for (std::size_t k = 0; k < CORRESPONDENCE_NEAREST; ++k) nearest[k] = by_distance[k].second;
  if (!last) return closest_on_rings(model_, nearest, p);
  const auto rings = ring_set(nearest);
  if (last->choice.triangle >= 0 && rings == last->rings) {
    const SurfacePoint on_last = on_one_triangle(model_, last->choice.triangle, p);
    // Every other triangle of the rings is at least others - its move away now.
    if (on_last.distance + (p - last->at).norm() + slack < last->choice.others)
      return finish_on_triangle(model_, on_last, p);
  }
  last->rings = rings;
  last->at = p;
  return closest_on_rings(model_, nearest, p, &last->choice);
}

CorrespondenceResult CpuSurfaceCorrespondence::run(const std::vector<Vec3>& points, const RigidPose& pose,
                                                   DeviceCloud*, double within) {
  const auto start = Clock::now();
  CorrespondenceResult result;
  const RigidPose to_template = pose.inverse();
  result.closest.resize(points.size());
  const bool bounded = std::isfinite(within);
  parallel_for(points.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const Vec3 p = to_template.apply(points[i]);
      // Farther than `within` from every triangle, the one-ring search (never nearer than the
      // closest point) would find it farther too.
      if (bounded && !any_within(p, within))
        result.closest[i].distance = within;
      else
        result.closest[i] = closest(p);
    }
  });
  result.wall_ms = ms_since(start);
  return result;
}

// ---- Embree --------------------------------------------------------------------------------

namespace {

// One Embree device for the process, made on first use, on Embree's default threading: its
// "threads=N" config caps TBB's parallelism process-wide, OpenCV's stereo included.
RTCDevice embree_device() {
  static const std::unique_ptr<RTCDeviceTy, decltype(&rtcReleaseDevice)> device(rtcNewDevice(nullptr),
                                                                                 &rtcReleaseDevice);
  if (!device) throw std::runtime_error("embree: rtcNewDevice failed");
  return device.get();
}

// Embree's boxes are float: a double triangle may poke out of its box by float rounding of
// coordinates a few metres from the origin (about 2e-7 m), so query radii keep that much over
// the distance they stand for, and ties within kTie of the best are still visited.
constexpr double kBoxSlack = 1e-6;
constexpr double kTie = 1e-12;  // m: as point_on_triangle's

}  // namespace

struct EmbreeTriangles::Scene {
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;  // owned by the scene
  const SurfaceModel* model = nullptr;
  std::vector<Triangle> triangles;  // of the tree, to tell a new shape from a new surface
  ~Scene() {
    if (scene) rtcReleaseScene(scene);
  }
};

namespace {

struct QueryState {
  const SurfaceModel* model;
  Vec3 p;
  SurfacePoint best;
  bool any = false;  // any_within: stop at the first triangle within reach
};

bool closest_point_callback(RTCPointQueryFunctionArguments* args) {
  auto* state = static_cast<QueryState*>(args->userPtr);
  SurfacePoint& best = state->best;
  if (state->any && best.triangle >= 0) return false;
  const auto t = static_cast<std::int32_t>(args->primID);
  const SurfaceModel& m = *state->model;
  if (ball_distance(m, args->primID, state->p) > best.distance + kTie) return false;
  const Triangle& f = m.triangles[args->primID];
  const Vec3 x = closest_point_on_triangle(state->p, m.vertices[static_cast<std::size_t>(f[0])],
                                           m.vertices[static_cast<std::size_t>(f[1])],
                                           m.vertices[static_cast<std::size_t>(f[2])]);
  const double d = (state->p - x).norm();
  // Nearest wins; a tie (a point on an edge or a vertex two triangles share) goes to the
  // smaller index, whatever order the tree visits them in.
  const bool nearer = best.triangle < 0 ? d <= best.distance
                                        : d < best.distance - kTie || (d <= best.distance + kTie && t < best.triangle);
  if (!nearer) return false;
  best.distance = d;
  best.point = x;
  best.triangle = t;
  args->query->radius = state->any ? 0.0f : static_cast<float>(d + kBoxSlack);
  return true;
}

}  // namespace

EmbreeTriangles::EmbreeTriangles() = default;
EmbreeTriangles::~EmbreeTriangles() = default;

void EmbreeTriangles::set(const SurfaceModel& model) {
  // A new shape of the same template (every call within a shot) refits the tree to the moved
  // vertices; new triangles build it.
  const bool refit = scene_ && scene_->triangles == model.triangles;
  if (!refit) {
    auto s = std::make_unique<Scene>();
    s->scene = rtcNewScene(embree_device());
    s->geometry = rtcNewGeometry(embree_device(), RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(s->geometry, RTC_BUILD_QUALITY_REFIT);
    rtcSetNewGeometryBuffer(s->geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                            model.vertices.size());
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(s->geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), model.triangles.size()));
    for (std::size_t t = 0; t < model.triangles.size(); ++t)
      for (std::size_t k = 0; k < 3; ++k) ib[3 * t + k] = static_cast<unsigned>(model.triangles[t][k]);
    rtcAttachGeometry(s->scene, s->geometry);
    rtcReleaseGeometry(s->geometry);
    s->triangles = model.triangles;
    scene_ = std::move(s);
  }
  Scene& s = *scene_;
  s.model = &model;
  auto* vb = static_cast<float*>(rtcGetGeometryBufferData(s.geometry, RTC_BUFFER_TYPE_VERTEX, 0));
  for (std::size_t v = 0; v < model.vertices.size(); ++v)
    for (int k = 0; k < 3; ++k) vb[3 * v + static_cast<std::size_t>(k)] = static_cast<float>(model.vertices[v][k]);
  if (refit) rtcUpdateGeometryBuffer(s.geometry, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(s.geometry);
  rtcCommitScene(s.scene);
}

SurfacePoint EmbreeTriangles::query(const Vec3& p, double within, bool any) const {
  const Scene* s = scene_.get();
  if (!s) throw std::logic_error("EmbreeTriangles: set() first");
  QueryState state{s->model, p, {}, any};
  state.best.distance = within;
  RTCPointQuery q;
  q.x = static_cast<float>(p.x());
  q.y = static_cast<float>(p.y());
  q.z = static_cast<float>(p.z());
  q.radius = std::isfinite(within) ? static_cast<float>(within + kBoxSlack) : std::numeric_limits<float>::infinity();
  q.time = 0.0f;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(s->scene, &q, &context, closest_point_callback, &state);
  if (state.best.triangle >= 0) state.best.normal = s->model->normals[static_cast<std::size_t>(state.best.triangle)];
  return state.best;
}

SurfacePoint EmbreeTriangles::closest(const Vec3& p, double within) const { return query(p, within, false); }

bool EmbreeTriangles::any_within(const Vec3& p, double within) const { return query(p, within, true).triangle >= 0; }

EmbreeClosestPoint::EmbreeClosestPoint() = default;
EmbreeClosestPoint::~EmbreeClosestPoint() = default;

void EmbreeClosestPoint::set_surface(const TriangleMesh& surface) {
  model_ = SurfaceModel::from_mesh(surface);
  triangles_.set(model_);
}

CorrespondenceResult EmbreeClosestPoint::run(const std::vector<Vec3>& points, const RigidPose& pose, DeviceCloud*,
                                             double within) {
  const auto start = Clock::now();
  CorrespondenceResult result;
  const RigidPose to_template = pose.inverse();
  result.closest.resize(points.size());
  parallel_for(points.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) result.closest[i] = triangles_.closest(to_template.apply(points[i]), within);
  });
  result.wall_ms = ms_since(start);
  return result;
}

// ---- Second pruning ------------------------------------------------------------------------

std::string prune_failure(std::size_t points, std::size_t kept, const SurfacePruneOptions& options) {
  if (points == 0) return "surface prune: empty cloud (the stick is out of view)";
  if (kept >= options.min_points) return "";
  return "surface prune: " + std::to_string(kept) + " points within " + std::to_string(options.max_distance * 1000) +
         " mm of the template (fewer than " + std::to_string(options.min_points) +
         "): the stick is out of view or the pose is lost";
}

SurfacePruneResult SurfacePrune::run(const PointCloud& cloud, const RigidPose& pose, DeviceCloud* resident) {
  const auto start = Clock::now();
  SurfacePruneResult result;
  if (cloud.points.empty()) {
    result.failure = prune_failure(0, 0, options_);
    result.wall_ms = ms_since(start);
    return result;
  }
  CorrespondenceResult closest = closest_.run(cloud.points, pose, resident, options_.max_distance);
  result.gpu_ms = closest.gpu_ms;
  result.distances.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const SurfacePoint& s = closest.closest[i];
    result.distances[i] = static_cast<float>(s.distance);
    if (s.triangle < 0 || !(s.distance <= options_.max_distance)) continue;  // none within it
    result.kept.push_back(static_cast<std::uint32_t>(i));
    result.cloud.points.push_back(cloud.points[i]);
    result.cloud.normals.push_back(pose.rotation * s.normal);
    if (cloud.has_pixels()) result.cloud.pixels.push_back(cloud.pixels[i]);
    result.surface.push_back(s);
  }
  result.failure = prune_failure(cloud.size(), result.kept.size(), options_);
  result.ok = result.failure.empty();
  result.wall_ms = ms_since(start);
  return result;
}

}  // namespace sb
