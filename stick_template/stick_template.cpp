#include "stick_template/stick_template.h"

#include "geometry/files.h"
#include "geometry/json_errors.h"
#include "geometry/mesh_io.h"
#include "stick_template/surface.h"
#include "stick_template/template_error.h"
#include "stick_template/tetgen_format.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <unordered_map>

namespace sb {

namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string format(const char* fmt, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

constexpr const char* kManifest = "template.json";
constexpr const char* kSurface = "surface.ply";
constexpr const char* kNodes = "volume.node";
constexpr const char* kTets = "volume.ele";
constexpr const char* kLabels = "labels.json";
// How far from unit and from perpendicular the labels' directions may be (written in full
// double precision, they are within 1e-15; a hand-edited file within 1e-3 is accepted).
constexpr double kLabelDirectionTolerance = 1e-3;

}  // namespace

TemplateBuild build_template(const TriangleMesh& input, const TemplateOptions& options) {
  // Cheap checks first: a bad option should not wait for the slow steps.
  validate(options.remesh);
  validate(options.labels);
  const auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  TemplateBuild build;
  TemplateBuildReport& report = build.report;
  report.input_vertices = static_cast<int>(input.vertices.size());
  report.input_triangles = static_cast<int>(input.triangles.size());

  StickSurface prepared = prepare_stick_surface(input);
  TriangleMesh& mesh = prepared.mesh;
  report.flipped_input = prepared.flipped;
  for (const std::string& w : prepared.warnings) {
    if (options.warning) options.warning(w);
    report.warnings.push_back(w);
  }
  Vec3 lo = mesh.vertices.front(), hi = lo;
  for (const Vec3& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double length = (hi - lo).maxCoeff();
  // CAD and scanners mostly write millimetres: a stick's length in them is unmistakable.
  if (length / 1000 >= options.min_length && length / 1000 <= options.max_length)
    throw TemplateError(format("mesh is %.0f units long: it looks like millimetres; pass --scale 0.001 (a stick is %g to "
                               "%g m long)",
                               length, options.min_length, options.max_length));
  if (length < options.min_length || length > options.max_length)
    throw TemplateError(format("mesh is %g long, not %g to %g m: is it in meters? (--scale converts, e.g. 0.0254 for "
                               "inches)",
                               length, options.min_length, options.max_length));

  // TetGen occasionally needs a Steiner point for an unlucky vertex arrangement; another
  // jitter seed gives another arrangement of the same quality.
  StickTemplate& stick = build.stick;
  constexpr int kAttempts = 3;
  for (int attempt = 1;; ++attempt) {
    RemeshOptions remesh_options = options.remesh;
    remesh_options.seed += static_cast<unsigned>(attempt - 1);
    RemeshResult remeshed = remesh_to_vertex_count(mesh, remesh_options);
    if (self_intersects(remeshed.mesh))
      throw TemplateError("the remeshed surface intersects itself (is the input self-intersecting? else try more vertices)");
    report.remesh_edge_length = remeshed.edge_length;
    report.remesh_rounds = remeshed.rounds;
    report.remesh_seconds += remeshed.seconds;
    say(format("remeshed: %zu vertices, %zu triangles (edge %.1f mm, %d rounds) in %.2f s",
               remeshed.mesh.vertices.size(), remeshed.mesh.triangles.size(), remeshed.edge_length * 1e3,
               remeshed.rounds, remeshed.seconds));
    stick.surface = std::move(remeshed.mesh);
    // Float-exact coordinates survive any mesh file format unchanged, so a saved template's
    // tet vertices still equal its surface vertices after loading.
    for (Vec3& p : stick.surface.vertices) p = p.cast<float>().cast<double>();
    try {
      TetgenResult tets = tetrahedralize(stick.surface, options.tetgen);
      report.tetgen_seconds += tets.seconds;
      say(format("tetrahedralized: %zu tets on the same %zu vertices in %.2f s%s", tets.mesh.tets.size(),
                 tets.mesh.vertices.size(), tets.seconds,
                 tets.retried ? " (rerun with more flips: the first run left flat slivers)" : ""));
      stick.volume = std::move(tets.mesh);
      report.attempts = attempt;
      break;
    } catch (const SteinerPointsError& e) {
      if (attempt == kAttempts)
        throw SteinerPointsError(std::string(e.what()) + " in " + std::to_string(kAttempts) +
                                 " attempts: try more vertices");
      say(std::string(e.what()) + "; remeshing with another jitter seed");
    }
  }

  const auto label_start = std::chrono::steady_clock::now();
  stick.labels = find_labels(stick.surface, options.labels);
  report.label_seconds = seconds_since(label_start);
  say(format("labelled: shaft %.3f m, %zu shaft and %zu blade vertices, constraint line of %zu, %zu marker frames "
             "in %.3f s",
             stick.labels.shaft_length, stick.labels.shaft_vertices.size(), stick.labels.blade_vertices.size(),
             stick.labels.constraint_line.size(), stick.labels.markers.size(), report.label_seconds));

  const TemplateCheck check = check_template(stick);
  if (!check.ok) throw TemplateError("the built template fails its own check: " + check.problems.front());
  return build;
}

std::string TemplateCheck::summary() const {
  std::string text;
  for (const std::string& problem : problems) text += (text.empty() ? "" : "; ") + problem;
  return text;
}

TemplateCheck check_template(const StickTemplate& stick) {
  TemplateCheck check;
  const auto fail = [&](const std::string& problem) {
    check.ok = false;
    check.problems.push_back(problem);
  };
  const TriangleMesh& surface = stick.surface;
  const TetMesh& volume = stick.volume;
  const std::size_t nv = surface.vertices.size();

  if (const std::string problem = analyse_surface(surface).stick_problem(); !problem.empty()) fail("surface: " + problem);
  if (volume.vertices.size() != nv) {
    fail(format("tet mesh has %zu vertices, the surface %zu", volume.vertices.size(), nv));
  } else {
    std::size_t differ = 0;
    for (std::size_t i = 0; i < nv; ++i) differ += volume.vertices[i] != surface.vertices[i];
    if (differ > 0) fail(format("%zu tet vertices differ from the surface vertices", differ));
  }
  if (volume.tets.empty()) fail("tet mesh has no tets");

  // Tets: valid indices, positive volume; every vertex used; the tets' boundary faces are
  // exactly the surface triangles.
  std::size_t bad_index = 0, not_positive = 0;
  std::vector<bool> used(nv, false);
  std::unordered_map<std::uint64_t, int> face_uses;
  const auto face_key = [](std::array<std::int32_t, 3> f) {
    std::sort(f.begin(), f.end());
    return (static_cast<std::uint64_t>(f[0]) << 42) | (static_cast<std::uint64_t>(f[1]) << 21) |
           static_cast<std::uint64_t>(f[2]);
  };
  const auto& x = volume.vertices;
  for (const Tet& t : volume.tets) {
    if (std::any_of(t.begin(), t.end(), [&](std::int32_t v) { return v < 0 || static_cast<std::size_t>(v) >= x.size(); })) {
      ++bad_index;
      continue;
    }
    if (!(tet_volume(x[t[0]], x[t[1]], x[t[2]], x[t[3]]) > 0)) ++not_positive;
    for (std::int32_t v : t)
      if (static_cast<std::size_t>(v) < nv) used[v] = true;
    for (int k = 0; k < 4; ++k) ++face_uses[face_key({t[(k + 1) % 4], t[(k + 2) % 4], t[(k + 3) % 4]})];
  }
  if (bad_index > 0) fail(format("%zu tets index vertices that do not exist", bad_index));
  if (not_positive > 0) fail(format("%zu tets have zero or negative volume", not_positive));
  if (const auto unused = static_cast<std::size_t>(std::count(used.begin(), used.end(), false)); unused > 0)
    fail(format("%zu surface vertices belong to no tet", unused));
  if (nv < (std::size_t{1} << 21)) {
    std::size_t missing = 0, boundary = 0;
    for (const Triangle& t : surface.triangles) {
      const auto it = face_uses.find(face_key(t));
      if (it == face_uses.end() || it->second != 1) ++missing;
    }
    for (const auto& [key, uses] : face_uses) boundary += uses == 1;
    if (missing > 0 || boundary != surface.triangles.size())
      fail(format("the tets' boundary (%zu faces) is not the surface (%zu triangles, %zu not on the boundary)",
                  boundary, surface.triangles.size(), missing));
  }

  // Labels: indices in range, shaft and blade partition the vertices, frames span a plane.
  const TemplateLabels& l = stick.labels;
  const auto out_of_range = [&](const std::vector<std::int32_t>& list) {
    return std::any_of(list.begin(), list.end(), [&](std::int32_t v) { return v < 0 || static_cast<std::size_t>(v) >= nv; });
  };
  const std::pair<const char*, const std::vector<std::int32_t>*> lists[] = {{"shaft_vertices", &l.shaft_vertices},
                                                                             {"blade_vertices", &l.blade_vertices},
                                                                             {"constraint line", &l.constraint_line},
                                                                             {"constraint strip", &l.constraint_strip}};
  bool indices_ok = true;
  for (const auto& [name, list] : lists) {
    if (list->empty()) fail(std::string("labels: ") + name + " is empty");
    if (out_of_range(*list)) {
      fail(std::string("labels: ") + name + " indexes vertices that do not exist");
      indices_ok = false;
    }
  }
  if (indices_ok) {
    std::vector<int> region(nv, 0);
    for (std::int32_t v : l.shaft_vertices) region[v] += 1;
    for (std::int32_t v : l.blade_vertices) region[v] += 2;
    if (std::any_of(region.begin(), region.end(), [](int r) { return r != 1 && r != 2; }))
      fail("labels: shaft and blade vertices do not split the vertices in two");
    if (std::any_of(l.constraint_line.begin(), l.constraint_line.end(), [&](std::int32_t v) { return region[v] != 1; }))
      fail("labels: the constraint line leaves the shaft");
  }
  if (l.constraint_line_offsets.size() != l.constraint_line.size())
    fail("labels: constraint line and its offsets differ in length");
  // The frame the tracker and the angles are measured in: unit, perpendicular directions, and a
  // shaft that lies along its axis (a zero or wrong axis crashed the global alignment, or made
  // every frame fail with no word of why).
  bool frame_ok = true;
  const std::pair<const char*, const Vec3*> directions[] = {
      {"axis_direction", &l.axis_direction}, {"blade_direction", &l.blade_direction}, {"plane_normal", &l.plane_normal}};
  for (const auto& [name, d] : directions)
    if (!d->allFinite() || std::abs(d->norm() - 1) > kLabelDirectionTolerance) {
      fail(format("labels: %s has length %g, a unit vector wanted", name, d->norm()));
      frame_ok = false;
    }
  if (frame_ok && (std::abs(l.axis_direction.dot(l.blade_direction)) > kLabelDirectionTolerance ||
                   (l.axis_direction.cross(l.blade_direction) - l.plane_normal).norm() > kLabelDirectionTolerance))
    fail("labels: axis_direction, blade_direction and plane_normal are not a right-handed frame "
         "(plane_normal = axis_direction x blade_direction, the first two perpendicular)");
  if (!(l.shaft_length > 0) || !std::isfinite(l.shaft_length)) {
    fail(format("labels: shaft_length %g, a positive length in m wanted", l.shaft_length));
    frame_ok = false;
  }
  if (frame_ok && indices_ok && l.butt_end.allFinite() && !l.shaft_vertices.empty()) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, off_axis = 0;
    for (const std::int32_t v : l.shaft_vertices) {
      const Vec3 r = surface.vertices[static_cast<std::size_t>(v)] - l.butt_end;
      const double s = r.dot(l.axis_direction);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
      off_axis = std::max(off_axis, (r - s * l.axis_direction).norm());
    }
    if (hi - lo < 0.8 * l.shaft_length || off_axis > 0.1 * l.shaft_length)
      fail(format("labels: the shaft does not lie along axis_direction from butt_end: it spans %.3f m along it "
                  "(shaft_length %.3f m) and reaches %.3f m off it",
                  hi - lo, l.shaft_length, off_axis));
  }
  if (l.markers.size() < 3) fail("labels: " + std::to_string(l.markers.size()) + " marker frames; the bend angles need A, B and C");
  // A marker's fraction says where along the shaft it sits (synth bends by it; 0 where marker
  // frames were given by their vertices alone, which is all the angles read).
  for (const MarkerFrame& m : l.markers)
    if (!(m.fraction >= 0 && m.fraction < 1))
      fail(format("labels: marker frame %s at fraction %g of the shaft, 0 to 1 wanted", m.name.c_str(), m.fraction));
  for (const MarkerFrame& m : l.markers) {
    const std::vector<std::int32_t> v(m.vertices.begin(), m.vertices.end());
    if (out_of_range(v)) {
      fail("labels: marker frame " + m.name + " indexes vertices that do not exist");
      continue;
    }
    const Vec3 a = surface.vertices[v[1]] - surface.vertices[v[0]];
    const Vec3 b = surface.vertices[v[2]] - surface.vertices[v[0]];
    if (!(a.cross(b).norm() > 1e-6 * a.norm() * b.norm()) || a.norm() == 0)
      fail("labels: marker frame " + m.name + " has collinear vertices");
  }
  return check;
}

const ProductKind& template_product() {
  static const ProductKind kind{"template", kManifest, {kManifest, kSurface, kNodes, kTets, kLabels},
                                [](const fs::path& dir) {
                                  std::ifstream in(dir / kManifest);
                                  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
                                  return j.is_object() && j.value("format", "") == kTemplateFormat;
                                }};
  return kind;
}

void save_template(const fs::path& dir, const StickTemplate& stick, bool force) {
  if (const TemplateCheck check = check_template(stick); !check.ok)
    throw TemplateError("refusing to save a template that fails its check: " + check.problems.front());
  write_directory_atomically(dir, template_product(), force, [&](const fs::path& tmp) {
    write_triangle_mesh(tmp / kSurface, stick.surface);
    write_file_atomically(tmp / kNodes, [&](std::ostream& out) { write_tetgen_nodes(out, stick.volume.vertices); }, false);
    write_file_atomically(tmp / kTets, [&](std::ostream& out) { write_tetgen_tets(out, stick.volume.tets); }, false);
    write_file_atomically(tmp / kLabels, [&](std::ostream& out) { out << to_json(stick.labels).dump(1) << '\n'; }, false);
    const nlohmann::json manifest = {
        {"format", kTemplateFormat},
        {"version", kTemplateVersion},
        {"files", {{"surface", kSurface}, {"nodes", kNodes}, {"tets", kTets}, {"labels", kLabels}}},
        {"counts",
         {{"vertices", stick.surface.vertices.size()},
          {"triangles", stick.surface.triangles.size()},
          {"tets", stick.volume.tets.size()}}}};
    write_file_atomically(tmp / kManifest, [&](std::ostream& out) { out << manifest.dump(2) << '\n'; }, false);
  });
}

namespace {

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in = open_for_reading(path);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw FileError(path, json_problem(e));
  }
}

}  // namespace

StickTemplate load_template(const fs::path& dir) {
  const fs::path manifest_path = dir / kManifest;
  if (!fs::exists(manifest_path)) throw FileError(dir, "not a stick template (no " + std::string(kManifest) + ")");
  const nlohmann::json manifest = read_json(manifest_path);
  if (!manifest.is_object() || manifest.value("format", "") != kTemplateFormat)
    throw FileError(manifest_path, std::string("not a ") + kTemplateFormat + " manifest");
  if (manifest.value("version", 0) != kTemplateVersion)
    throw FileError(manifest_path, "unsupported version " + manifest.value("version", nlohmann::json()).dump() +
                                       " (this build reads " + std::to_string(kTemplateVersion) + ")");
  StickTemplate stick;
  stick.surface = read_triangle_mesh(dir / kSurface);
  stick.volume.vertices = read_tetgen_nodes(dir / kNodes);
  stick.volume.tets = read_tetgen_tets(dir / kTets);
  try {
    stick.labels = labels_from_json(read_json(dir / kLabels));
  } catch (const TemplateError& e) {
    throw FileError(dir / kLabels, e.what());
  }
  const auto count = [&](const char* name) {
    const nlohmann::json c = manifest.value("counts", nlohmann::json::object()).value(name, nlohmann::json());
    if (!c.is_number_unsigned()) throw FileError(manifest_path, std::string("counts.") + name + " is missing");
    return c.get<std::size_t>();
  };
  if (count("vertices") != stick.surface.vertices.size() || count("triangles") != stick.surface.triangles.size() ||
      count("tets") != stick.volume.tets.size())
    throw FileError(dir, "files do not match the counts in " + std::string(kManifest) + " (a partial copy?)");
  // Every reader indexes the surface with the labels and the tets: an edited labels.json with an
  // index past the vertices would read past them.
  if (const TemplateCheck check = check_template(stick); !check.ok)
    throw FileError(dir, "not a usable stick template: " + check.summary());
  return stick;
}

}  // namespace sb
