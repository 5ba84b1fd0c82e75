#include "stick_template/tetgen.h"

#include "geometry/files.h"
#include "geometry/subprocess.h"
#include "stick_template/surface.h"
#include "stick_template/template_error.h"
#include "stick_template/tetgen_format.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include <unistd.h>

namespace sb {

namespace fs = std::filesystem;

fs::path default_tetgen_executable() { return STICKBEND_TETGEN_EXECUTABLE; }

namespace {

// A private scratch directory, removed with everything in it.
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern = (fs::temp_directory_path() / "stickbend-tetgen-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr)
      throw TemplateError("cannot create a temporary directory for tetgen: " + std::string(std::strerror(errno)));
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void write_smesh(const fs::path& path, const TriangleMesh& mesh) {
  std::ofstream out(path);
  write_tetgen_nodes(out, mesh.vertices);  // part 1: the nodes
  out << mesh.triangles.size() << " 0\n";  // part 2: the facets
  for (const Triangle& t : mesh.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  out << "0\n0\n";  // no holes, no regions
  if (!out.flush()) throw TemplateError("cannot write tetgen input " + path.string());
}

// The end of what tetgen printed, which carries its reason for failing.
std::string tail(const fs::path& log, std::size_t max_chars = 1500) {
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  if (text.size() > max_chars) text = "..." + text.substr(text.size() - max_chars);
  return text.empty() ? "(nothing)" : text;
}

// Runs tetgen with stdout and stderr going to `log`; returns a description of the failure,
// empty on success.
std::string run_tetgen(const TetgenOptions& options, const fs::path& input, const fs::path& log) {
  const ProgramRun run = run_program({options.executable.string(), "-" + options.switches, input.string()}, log);
  // Debian's tetgen aborts (SIGABRT, an uncaught exception) on bad input.
  if (!run.error.empty()) return run.error;
  if (!run.succeeded()) return "tetgen failed (" + run.describe() + ")";
  return {};
}

// One TetGen run with options.switches, tets oriented positively; flat ones (slivers) included.
TetgenResult run_once(const TriangleMesh& surface, const TetgenOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const ScratchDir dir;
  const fs::path input = dir.path() / "surface.smesh";
  const fs::path log = dir.path() / "tetgen.log";
  write_smesh(input, surface);
  if (const std::string failure = run_tetgen(options, input, log); !failure.empty())
    throw TemplateError(failure + "; tetgen said: " + tail(log));

  std::vector<Vec3> nodes;
  std::vector<Tet> tets;
  try {
    nodes = read_tetgen_nodes(dir.path() / "surface.1.node");
    tets = read_tetgen_tets(dir.path() / "surface.1.ele");
  } catch (const FileError& e) {
    throw TemplateError(std::string("unusable tetgen output: ") + e.what() + "; tetgen said: " + tail(log));
  }

  // The node file must hold exactly the input vertices, in order.
  const std::size_t nv = surface.vertices.size();
  if (nodes.size() != nv)
    throw SteinerPointsError("tetgen added " + std::to_string(static_cast<long>(nodes.size()) - static_cast<long>(nv)) +
                             " vertices to the surface's " + std::to_string(nv) +
                             " (long thin triangles, or edges much longer than the stick is thick, cause this)");
  double extent = 0;
  for (const Vec3& p : surface.vertices) extent = std::max(extent, p.cwiseAbs().maxCoeff());
  // Both sides print 17 significant digits, so this allows only the last digit's rounding.
  const double tolerance = 1e-14 * std::max(extent, 1.0);
  for (std::size_t i = 0; i < nv; ++i)
    if ((nodes[i] - surface.vertices[i]).cwiseAbs().maxCoeff() > tolerance)
      throw TemplateError("tetgen moved or reordered vertex " + std::to_string(i));

  TetgenResult result;
  result.mesh.vertices = surface.vertices;
  result.mesh.tets.reserve(tets.size());
  const auto& x = result.mesh.vertices;
  for (std::size_t r = 0; r < tets.size(); ++r) {
    Tet t = tets[r];
    for (std::int32_t v : t)
      if (static_cast<std::size_t>(v) >= nv) throw TemplateError("tetgen tet " + std::to_string(r) + " has a bad vertex index");
    if (tet_volume(x[t[0]], x[t[1]], x[t[2]], x[t[3]]) < 0) {
      std::swap(t[2], t[3]);
      ++result.flipped_tets;
    }
    result.mesh.tets.push_back(t);
  }
  if (result.mesh.tets.empty()) throw TemplateError("tetgen made no tets; tetgen said: " + tail(log));
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::vector<std::size_t> slivers(const TetMesh& mesh) {
  std::vector<std::size_t> out;
  const auto& x = mesh.vertices;
  for (std::size_t r = 0; r < mesh.tets.size(); ++r) {
    const Tet& t = mesh.tets[r];
    if (!(tet_shape_ratio(x[t[0]], x[t[1]], x[t[2]], x[t[3]]) > kFlatTetRatio)) out.push_back(r);
  }
  return out;
}

}  // namespace

TetgenResult tetrahedralize(const TriangleMesh& surface, const TetgenOptions& options) {
  require_closed(surface);
  TetgenResult result = run_once(surface, options);
  std::vector<std::size_t> flat = slivers(result.mesh);
  if (!flat.empty() && !options.sliver_switches.empty()) {
    TetgenOptions retry = options;
    retry.switches = options.sliver_switches;
    TetgenResult again = run_once(surface, retry);
    again.seconds += result.seconds;
    again.retried = true;
    result = std::move(again);
    flat = slivers(result.mesh);
  }
  if (!flat.empty()) {
    std::string which;
    for (std::size_t i = 0; i < flat.size() && i < 5; ++i) which += (i ? ", " : "") + std::to_string(flat[i]);
    throw TemplateError("tetgen made " + std::to_string(flat.size()) + " flat tets (" + which +
                        "), which the FEM rejects" +
                        (options.sliver_switches.empty() ? "" : ", also with -" + options.sliver_switches) +
                        "; try another --vertices");
  }
  return result;
}

}  // namespace sb
