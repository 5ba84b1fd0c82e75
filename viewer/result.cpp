#include "viewer/result.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "capture/shot.h"
#include "geometry/mesh_io.h"
#include "stick_template/tetgen_format.h"

namespace sb::viewer {
namespace fs = std::filesystem;
namespace {

// "000042.ply" -> 42; anything else (temp files of an atomic write included) -> nullopt.
std::optional<int> frame_number(const fs::path& file) {
  const std::string name = file.filename().string();
  if (name.size() != 10 || file.extension() != ".ply") return std::nullopt;
  if (!std::all_of(name.begin(), name.begin() + 6, [](char c) { return c >= '0' && c <= '9'; })) return std::nullopt;
  return std::stoi(name.substr(0, 6));
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    if (!cell.empty() && cell.back() == '\r') cell.pop_back();
    out.push_back(cell);
  }
  return out;
}

// The named columns of a CSV file with a header, as numbers, one vector per row; `expected`
// says in the error what the header should look like.
std::vector<std::vector<double>> read_csv_columns(const fs::path& path, const std::vector<std::string>& names,
                                                  const std::string& expected) {
  std::ifstream in(path);
  if (!in) throw ResultError(path.string() + ": cannot be opened for reading.");
  std::string line;
  if (!std::getline(in, line)) return {};
  const std::vector<std::string> header = split_csv_line(line);
  std::vector<std::size_t> column;
  for (const std::string& name : names) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
      throw ResultError(path.string() + ": no column '" + name + "' in the header; expected " + expected +
                        " (docs/output-format.md).");
    }
    column.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  std::vector<std::vector<double>> rows;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = split_csv_line(line);
    try {
      std::vector<double> row;
      for (std::size_t c : column) row.push_back(std::stod(cells.at(c)));
      rows.push_back(std::move(row));
    } catch (const std::exception&) {
      throw ResultError(path.string() + ":" + std::to_string(line_number) +
                        ": not a row of numbers with every header column; the file is damaged.");
    }
  }
  return rows;
}

// angles.csv of either layout (process output or a shot's truth): the columns are found by name.
std::vector<AngleSample> read_angles(const fs::path& path) {
  std::vector<AngleSample> out;
  for (const std::vector<double>& row :
       read_csv_columns(path, {"frame", "angle_ab_deg", "angle_ac_deg"}, "frame,...,angle_ab_deg,angle_ac_deg")) {
    AngleSample a;
    a.frame = static_cast<int>(row[0]);
    a.angle_ab_deg = row[1];
    a.angle_ac_deg = row[2];
    out.push_back(a);
  }
  return out;
}

// curves.csv: frame,s_min,s_max,c0x,c0y,c0z,...,c3z,knot,jx,jy,jz.
std::vector<FittedCurve> read_curves(const fs::path& path) {
  std::vector<std::string> names = {"frame", "s_min", "s_max"};
  for (int k = 0; k < 4; ++k) {
    for (const char axis : {'x', 'y', 'z'}) names.push_back(std::string{'c', static_cast<char>('0' + k), axis});
  }
  for (const char* name : {"knot", "jx", "jy", "jz"}) names.push_back(name);
  std::vector<FittedCurve> out;
  for (const std::vector<double>& row : read_csv_columns(path, names, "frame,s_min,s_max,c0x,...,c3z,knot,jx,jy,jz")) {
    FittedCurve c;
    c.frame = static_cast<int>(row[0]);
    c.axis.s_min = row[1];
    c.axis.s_max = row[2];
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t a = 0; a < 3; ++a) c.axis.c[k][static_cast<Eigen::Index>(a)] = row[3 + 3 * k + a];
    c.axis.knot = row[15];
    c.axis.jump = Vec3(row[16], row[17], row[18]);
    out.push_back(c);
  }
  return out;
}

void check_same_layout(const TriangleMesh& mesh, const TriangleMesh& reference, const fs::path& path,
                       const std::string& reference_name) {
  if (mesh.vertices.size() != reference.vertices.size()) {
    throw ResultError(path.string() + " has " + std::to_string(mesh.vertices.size()) + " vertices but " +
                      reference_name + " has " + std::to_string(reference.vertices.size()) +
                      "; every frame must carry the template's vertices. Re-run `stickbend process` on this shot.");
  }
  if (mesh.triangles != reference.triangles) {
    throw ResultError(path.string() + " has other triangles than " + reference_name +
                      "; every frame must carry the template's triangles. Re-run `stickbend process` on this shot.");
  }
}

}  // namespace

ResultIndex scan_result(const fs::path& requested, bool allow_empty) {
  ResultIndex index;
  index.dir = requested;
  if (!fs::is_directory(requested / "meshes") && fs::is_directory(requested / "truth" / "meshes")) {
    index.dir = requested / "truth";
  }
  const fs::path meshes = index.dir / "meshes";
  if (!fs::is_directory(meshes)) {
    throw ResultError(requested.string() + ": no meshes/ folder. Give the OUT directory of `stickbend process` "
                      "(or a synthetic shot, whose truth/meshes/ is used).");
  }
  std::vector<std::pair<int, fs::path>> found;
  for (const fs::directory_entry& entry : fs::directory_iterator(meshes)) {
    if (const auto k = frame_number(entry.path()); k && entry.is_regular_file()) found.emplace_back(*k, entry.path());
  }
  if (found.empty() && !allow_empty) {
    throw ResultError(meshes.string() + ": no frame meshes (NNNNNN.ply). Has `stickbend process` finished a frame? "
                      "A failed frame has no mesh; see report.json.");
  }
  std::sort(found.begin(), found.end());
  for (auto& [k, path] : found) {
    index.frames.push_back(k);
    index.mesh_paths.push_back(std::move(path));
  }
  if (fs::is_regular_file(index.dir / "template" / "surface.ply")) index.rest_path = index.dir / "template" / "surface.ply";
  if (fs::is_regular_file(index.dir / "angles.csv")) index.angles = read_angles(index.dir / "angles.csv");
  if (fs::is_regular_file(index.dir / "curves.csv")) index.curves = read_curves(index.dir / "curves.csv");
  if (fs::is_regular_file(index.dir / "template" / "volume.ele")) index.tets_path = index.dir / "template" / "volume.ele";
  if (index.dir.filename() == "truth" && fs::is_regular_file(index.dir.parent_path() / "shot.json")) {
    index.shot_dir = index.dir.parent_path();
  }
  return index;
}

TriangleMesh load_frame(const ResultIndex& index, std::size_t i, const TriangleMesh* reference) {
  if (i >= index.mesh_paths.size()) {
    throw ResultError(index.dir.string() + ": frame position " + std::to_string(i) + " is past the " +
                      std::to_string(index.mesh_paths.size()) + " frames with meshes.");
  }
  const fs::path& path = index.mesh_paths[i];
  TriangleMesh mesh;
  try {
    mesh = read_triangle_mesh(path);
  } catch (const std::exception& e) {
    throw ResultError(e.what());
  }
  if (mesh.vertices.empty() || mesh.triangles.empty()) {
    throw ResultError(path.string() + ": the mesh has no vertices or no triangles.");
  }
  for (const Triangle& t : mesh.triangles) {
    for (const std::int32_t v : t) {
      if (v < 0 || static_cast<std::size_t>(v) >= mesh.vertices.size()) {
        throw ResultError(path.string() + ": a triangle refers to vertex " + std::to_string(v) + " of " +
                          std::to_string(mesh.vertices.size()) + "; the file is damaged.");
      }
    }
  }
  if (reference) check_same_layout(mesh, *reference, path, "the rest shape");
  return mesh;
}

TriangleMesh load_rest(const ResultIndex& index) {
  TriangleMesh first = load_frame(index, 0, nullptr);
  if (!index.rest_path) return first;
  TriangleMesh rest;
  try {
    rest = read_triangle_mesh(*index.rest_path);
    check_same_layout(first, rest, index.mesh_paths[0], index.rest_path->string());
  } catch (const std::exception&) {
    // A template that does not match the frames (another remeshing) cannot serve as rest shape;
    // the first frame can, and the frame check then reports any real mismatch.
    return first;
  }
  return rest;
}

std::vector<Tet> load_tets(const ResultIndex& index) {
  if (!index.tets_path) return {};
  try {
    return read_tetgen_tets(*index.tets_path);
  } catch (const std::exception& e) {
    throw ResultError(std::string(e.what()) + " Strain cannot be shown without the tets.");
  }
}

std::vector<double> read_tet_strain(const fs::path& path, std::size_t tet_count) {
  std::ifstream in(path);
  if (!in) throw ResultError(path.string() + ": cannot be opened for reading.");
  std::string line;
  if (!std::getline(in, line) || split_csv_line(line) != std::vector<std::string>{"tet", "strain"}) {
    throw ResultError(path.string() + ": the header is not 'tet,strain' (docs/output-format.md).");
  }
  std::vector<double> out;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = split_csv_line(line);
    try {
      if (cells.size() != 2 || std::stoul(cells[0]) != out.size()) throw std::invalid_argument("row");
      out.push_back(std::stod(cells[1]));
    } catch (const std::exception&) {
      throw ResultError(path.string() + ":" + std::to_string(line_number) + ": expected the row 'tet,strain' for tet " +
                        std::to_string(out.size()) + "; the file is damaged.");
    }
  }
  if (out.size() != tet_count) {
    throw ResultError(path.string() + " has " + std::to_string(out.size()) + " rows but template/volume.ele has " +
                      std::to_string(tet_count) + " tets; the strain was written for another template.");
  }
  return out;
}

std::optional<AngleMaximum> angle_maximum(const std::vector<AngleSample>& angles) {
  if (angles.empty()) return std::nullopt;
  AngleMaximum m{angles[0].frame, angles[0].angle_ab_deg, angles[0].frame, angles[0].angle_ac_deg};
  for (const AngleSample& s : angles) {
    if (std::abs(s.angle_ab_deg) > std::abs(m.angle_ab_deg)) m.frame_ab = s.frame, m.angle_ab_deg = s.angle_ab_deg;
    if (std::abs(s.angle_ac_deg) > std::abs(m.angle_ac_deg)) m.frame_ac = s.frame, m.angle_ac_deg = s.angle_ac_deg;
  }
  return m;
}

}  // namespace sb::viewer

#include "viewer/scene.h"

namespace sb::viewer {

LoadedFrame load_deflected_frame(const ResultIndex& index, std::size_t i, const TriangleMesh& rest,
                                 const std::vector<Tet>& tets) {
  LoadedFrame out;
  out.frame = index.frames.at(i);
  out.mesh = load_frame(index, i, &rest);
  out.rest_fitted = rest_fitted_to(out.mesh, rest, grip_vertices(rest));
  out.deflection.resize(out.mesh.vertices.size());
  for (std::size_t v = 0; v < out.deflection.size(); ++v) {
    out.deflection[v] = (out.mesh.vertices[v] - out.rest_fitted[v]).norm();
    out.max_deflection = std::max(out.max_deflection, out.deflection[v]);
  }
  const fs::path cloud = index.dir / "clouds" / frame_file_name(out.frame, ".ply");
  if (fs::is_regular_file(cloud)) {
    try {
      out.cloud = read_point_cloud(cloud);
    } catch (const std::exception& e) {
      out.cloud_error = e.what();
    }
  }
  const fs::path strain = index.dir / "strain" / frame_file_name(out.frame, ".csv");
  if (!tets.empty() && fs::is_regular_file(strain)) {
    try {
      out.strain = strain_per_vertex(tets, read_tet_strain(strain, tets.size()), out.mesh.vertices.size());
      out.max_strain = *std::max_element(out.strain.begin(), out.strain.end());
    } catch (const std::exception& e) {
      out.strain_error = e.what();
    }
  }
  for (const FittedCurve& c : index.curves) {
    if (c.frame == out.frame) out.curve = c;
  }
  return out;
}

ColourBy parse_colour(const std::string& name) {
  if (name == "deflection") return ColourBy::deflection;
  if (name == "strain") return ColourBy::strain;
  throw std::invalid_argument("unknown colouring '" + name + "': use deflection or strain");
}

}  // namespace sb::viewer

namespace sb::viewer {

DrawScene make_scene(const LoadedFrame& frame, const SceneOptions& options) {
  DrawScene scene;
  scene.mesh = options.colour == ColourBy::strain ? make_draw_mesh(frame.mesh, frame.strain, options.max_strain)
                                                  : make_draw_mesh(frame.mesh, frame.deflection, options.max_deflection);
  if (options.ghost) scene.ghost = make_ghost_lines(frame.rest_fitted, frame.mesh.triangles);
  if (options.cloud && frame.cloud) scene.points = make_cloud_points(*frame.cloud);
  if (options.curve && frame.curve) scene.curve = make_curve_lines(*frame.curve);
  return scene;
}

const LoadedFrame* ResultCache::at(std::size_t position) const {
  if (position >= index.frames.size()) return nullptr;
  const auto it = frames.find(index.frames[position]);
  return it == frames.end() ? nullptr : &it->second;
}

std::string ResultCache::error_at(std::size_t position) const {
  if (position >= index.frames.size()) return {};
  const auto it = frame_errors.find(index.frames[position]);
  return it == frame_errors.end() ? std::string() : it->second;
}

void refresh(const fs::path& dir, ResultCache& cache) {
  try {
    cache.index = scan_result(dir, /*allow_empty=*/true);
    cache.error.clear();
    if (cache.index.frames.empty()) {
      cache.error = (cache.index.dir / "meshes").string() +
                    ": no frame meshes yet (waiting for `stickbend process`; a failed frame has no mesh, see report.json).";
      return;
    }
    if (!cache.rest) {
      cache.rest = load_rest(cache.index);
      try {
        cache.tets = load_tets(cache.index);
      } catch (const std::exception& e) {
        cache.tets_error = e.what();  // the meshes are still shown, without strain
      }
    }
  } catch (const std::exception& e) {
    cache.error = e.what();
    return;
  }
  for (std::size_t i = 0; i < cache.index.frames.size(); ++i) {
    const int frame = cache.index.frames[i];
    if (cache.frames.count(frame) || cache.frame_errors.count(frame)) continue;
    try {
      LoadedFrame loaded = load_deflected_frame(cache.index, i, *cache.rest, cache.tets);
      cache.max_deflection = std::max(cache.max_deflection, loaded.max_deflection);
      cache.max_strain = std::max(cache.max_strain, loaded.max_strain);
      cache.bounds.add(loaded.mesh);
      cache.frames.emplace(frame, std::move(loaded));
    } catch (const std::exception& e) {
      cache.frame_errors.emplace(frame, e.what());
    }
  }
}

}  // namespace sb::viewer
