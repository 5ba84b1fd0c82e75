#include "synth/ray_renderer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>

namespace sb::synth {

namespace {

std::uint64_t mix64(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  x ^= x >> 31;
  return x;
}

double lattice_value(std::int64_t x, std::int64_t y, std::int64_t z, std::uint32_t seed) {
  const std::uint64_t h = mix64(static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
                                mix64(static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^
                                      mix64(static_cast<std::uint64_t>(z) ^ seed)));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

double value_noise(const Vec3& p, std::uint32_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy),
             iz = static_cast<std::int64_t>(fz);
  auto smooth = [](double t) { return t * t * (3 - 2 * t); };
  const double tx = smooth(p.x() - fx), ty = smooth(p.y() - fy), tz = smooth(p.z() - fz);
  double c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d) c[a][b][d] = lattice_value(ix + a, iy + b, iz + d, seed);
  auto lerp = [](double u, double v, double t) { return u + (v - u) * t; };
  const double x00 = lerp(c[0][0][0], c[1][0][0], tx), x10 = lerp(c[0][1][0], c[1][1][0], tx);
  const double x01 = lerp(c[0][0][1], c[1][0][1], tx), x11 = lerp(c[0][1][1], c[1][1][1], tx);
  return lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz);
}

// A per-pixel-sample random stream: independent of thread scheduling.
struct SampleRandom {
  std::uint64_t state;
  double uniform() {
    state = mix64(state + 0x9E3779B97F4A7C15ull);
    return static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0);
  }
  double gaussian() {
    const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
};

}  // namespace

double texture_noise(const Vec3& p, std::uint32_t seed) {
  return 0.65 * value_noise(p, seed) + 0.35 * value_noise(2.7 * p + Vec3(17.1, 3.3, 9.7), seed + 1);
}

struct RayRenderer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<RenderMesh> meshes;  // by Embree geometry id

  Impl() {
    device = rtcNewDevice(nullptr);
    if (!device) throw std::runtime_error("Embree: cannot create a device");
  }
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }

  void check(const char* what) const {
    const RTCError e = rtcGetDeviceError(device);
    if (e != RTC_ERROR_NONE) throw std::runtime_error(std::string("Embree: ") + what + " failed (error " + std::to_string(e) + ")");
  }
};

RayRenderer::RayRenderer() : impl_(std::make_unique<Impl>()) {}
RayRenderer::~RayRenderer() = default;

void RayRenderer::set_scene(std::span<const RenderMesh> meshes) {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  impl_->scene = rtcNewScene(impl_->device);
  impl_->meshes.clear();
  for (const RenderMesh& m : meshes) {
    if (!m.mesh || m.mesh->triangles.empty()) continue;
    if (m.texture_space && m.texture_space->size() != m.mesh->vertices.size()) {
      throw std::invalid_argument("RayRenderer: texture space needs one point per vertex");
    }
    RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.mesh->vertices.size()));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), m.mesh->triangles.size()));
    for (std::size_t i = 0; i < m.mesh->vertices.size(); ++i) {
      for (int k = 0; k < 3; ++k) vertices[3 * i + static_cast<std::size_t>(k)] = static_cast<float>(m.mesh->vertices[i][k]);
    }
    for (std::size_t t = 0; t < m.mesh->triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) indices[3 * t + static_cast<std::size_t>(k)] = static_cast<unsigned>(m.mesh->triangles[t][static_cast<std::size_t>(k)]);
    }
    rtcCommitGeometry(geometry);
    const unsigned id = rtcAttachGeometry(impl_->scene, geometry);
    rtcReleaseGeometry(geometry);
    if (id >= impl_->meshes.size()) impl_->meshes.resize(id + 1);
    impl_->meshes[id] = m;
  }
  rtcCommitScene(impl_->scene);
  impl_->check("building the scene");
}

namespace {

std::uint64_t pixel_seed(std::uint64_t seed, int u, int v) {
  return mix64(seed ^ mix64((static_cast<std::uint64_t>(v) << 32) | static_cast<std::uint64_t>(u)));
}

// Runs rows [begin, end) of an image on up to `threads` threads.
template <typename RowFn>
void parallel_rows(int rows, int threads, RowFn&& fn) {
  const int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int t = 0; t < n; ++t) pool.emplace_back(fn, rows * t / n, rows * (t + 1) / n);
  for (std::thread& t : pool) t.join();
}

}  // namespace

cv::Mat to_sensor_image(const cv::Mat& radiance, double noise_sigma, std::uint64_t seed) {
  cv::Mat image(radiance.rows, radiance.cols, CV_8UC1);
  parallel_rows(radiance.rows, 0, [&](int row_begin, int row_end) {
    for (int v = row_begin; v < row_end; ++v) {
      for (int u = 0; u < radiance.cols; ++u) {
        // A stream of its own (the pixel seed is offset), independent of the sampling stream.
        SampleRandom random{pixel_seed(seed ^ 0x5bd1e995u, u, v)};
        const double grey = radiance.at<float>(v, u) + noise_sigma * random.gaussian();
        image.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(std::clamp(std::lround(grey), 0L, 255L));
      }
    }
  });
  return image;
}

RenderedView RayRenderer::render(const PinholeCamera& camera, const RenderOptions& options, int threads) const {
  RadianceView r = render_radiance(camera, options, threads);
  return {to_sensor_image(r.radiance, options.noise_sigma, options.seed), std::move(r.labels)};
}

RadianceView RayRenderer::render_radiance(const PinholeCamera& camera, const RenderOptions& options, int threads) const {
  if (!impl_->scene) throw std::logic_error("RayRenderer: render before set_scene");
  RadianceView view;
  view.radiance = cv::Mat(camera.height, camera.width, CV_32FC1);
  view.labels = cv::Mat(camera.height, camera.width, CV_8UC1);
  const RigidPose camera_to_world = camera.world_to_camera.inverse();
  const Eigen::Matrix3d K_inv = camera.K.inverse();
  const Vec3 origin = camera_to_world.translation;
  const Vec3 light = options.light_direction.normalized();
  const int spp = std::max(1, options.samples_per_pixel);

  auto render_rows = [&](int row_begin, int row_end) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (int v = row_begin; v < row_end; ++v) {
      for (int u = 0; u < camera.width; ++u) {
        SampleRandom random{pixel_seed(options.seed, u, v)};
        double radiance = 0;
        std::uint8_t centre_label = 0;
        for (int s = 0; s < spp; ++s) {
          // Sample 0 is the pixel centre (it decides the label); the others are jittered.
          const double du = s == 0 ? 0.5 : random.uniform(), dv = s == 0 ? 0.5 : random.uniform();
          const Vec3 dir = (camera_to_world.rotation * (K_inv * Vec3(u + du, v + dv, 1.0))).normalized();
          RTCRayHit rh{};
          rh.ray.org_x = static_cast<float>(origin.x());
          rh.ray.org_y = static_cast<float>(origin.y());
          rh.ray.org_z = static_cast<float>(origin.z());
          rh.ray.dir_x = static_cast<float>(dir.x());
          rh.ray.dir_y = static_cast<float>(dir.y());
          rh.ray.dir_z = static_cast<float>(dir.z());
          rh.ray.tnear = 0.0f;
          rh.ray.tfar = std::numeric_limits<float>::infinity();
          rh.ray.mask = 0xFFFFFFFFu;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rtcIntersect1(impl_->scene, &context, &rh);
          if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;  // black sky beyond the scene
          const RenderMesh& m = impl_->meshes[rh.hit.geomID];
          if (s == 0) centre_label = m.label;
          Vec3 normal = Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
          if (normal.dot(dir) > 0) normal = -normal;
          const Triangle& tri = m.mesh->triangles[rh.hit.primID];
          const std::vector<Vec3>& space = m.texture_space ? *m.texture_space : m.mesh->vertices;
          const double b1 = rh.hit.u, b2 = rh.hit.v;
          const Vec3 tex = (1 - b1 - b2) * space[static_cast<std::size_t>(tri[0])] +
                           b1 * space[static_cast<std::size_t>(tri[1])] + b2 * space[static_cast<std::size_t>(tri[2])];
          const double pattern = texture_noise(tex / m.look.texture_scale_m, m.look.texture_seed);
          const double albedo = m.look.albedo * (1 - m.look.texture_contrast + 2 * m.look.texture_contrast * pattern);
          const double shade = options.ambient + (1 - options.ambient) * std::max(0.0, normal.dot(light));
          radiance += albedo * shade;
        }
        view.radiance.at<float>(v, u) = static_cast<float>(255.0 * radiance / spp);
        view.labels.at<std::uint8_t>(v, u) = centre_label;
      }
    }
  };

  parallel_rows(camera.height, threads, render_rows);
  return view;
}

}  // namespace sb::synth
