#include "fem_gpu/calculix.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace sb::fem {
namespace {

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::string tail(const std::string& text, std::size_t chars = 2000) {
  return text.size() > chars ? "..." + text.substr(text.size() - chars) : text;
}

void write_deck(const std::filesystem::path& path, const TetMesh& mesh, const Material& material,
                std::span<const PrescribedDisplacement> prescribed, const CalculixOptions& options) {
  std::ofstream out(path);
  out.precision(12);  // ccx reads at most 20 characters per number
  out << "*HEADING\nstickbend fem cross-check\n*NODE, NSET=NALL\n";
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3& p = mesh.vertices[v];
    out << v + 1 << ", " << p.x() << ", " << p.y() << ", " << p.z() << '\n';
  }
  // C3D4 node order matches TetMesh's: node 4 on the positive side of face 1-2-3.
  out << "*ELEMENT, TYPE=C3D4, ELSET=EALL\n";
  for (std::size_t e = 0; e < mesh.tets.size(); ++e) {
    const Tet& t = mesh.tets[e];
    out << e + 1 << ", " << t[0] + 1 << ", " << t[1] + 1 << ", " << t[2] + 1 << ", " << t[3] + 1 << '\n';
  }
  out << "*MATERIAL, NAME=MAT\n*ELASTIC\n"
      << material.youngs_modulus << ", " << material.poisson_ratio << '\n'
      << "*SOLID SECTION, ELSET=EALL, MATERIAL=MAT\n";
  const double increment = 1.0 / options.increments;
  out << "*STEP" << (options.nonlinear_geometry ? ", NLGEOM" : "") << ", INC=" << 10 * options.increments
      << "\n*STATIC, DIRECT\n" << increment << ", 1.0\n*BOUNDARY\n";
  for (const PrescribedDisplacement& p : prescribed) {
    out << p.vertex + 1 << ", " << p.axis + 1 << ", " << p.axis + 1 << ", " << p.value << '\n';
  }
  out << "*NODE PRINT, NSET=NALL\nU\n*END STEP\n";
  if (!out) throw std::runtime_error("calculix: cannot write " + path.string());
}

// The last "displacements (vx,vy,vz) for set NALL and time ..." block of the .dat file.
std::vector<Vec3> read_displacements(const std::string& dat, std::size_t vertex_count) {
  const std::size_t header = dat.rfind("displacements (vx,vy,vz)");
  if (header == std::string::npos) throw std::runtime_error("calculix: no displacements in the .dat file");
  std::istringstream in(dat.substr(dat.find('\n', header) + 1));
  std::vector<Vec3> u(vertex_count, Vec3::Constant(NAN));
  std::size_t read = 0;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    long node = 0;
    Vec3 d;
    if (!(fields >> node >> d.x() >> d.y() >> d.z())) {
      if (read == 0) continue;  // blank line after the header
      break;
    }
    if (node < 1 || static_cast<std::size_t>(node) > vertex_count) {
      throw std::runtime_error("calculix: node " + std::to_string(node) + " out of range in the .dat file");
    }
    u[static_cast<std::size_t>(node - 1)] = d;
    ++read;
  }
  if (read != vertex_count) {
    throw std::runtime_error("calculix: read " + std::to_string(read) + " displacements for " +
                             std::to_string(vertex_count) + " nodes");
  }
  return u;
}

}  // namespace

bool calculix_available() { return std::system("command -v ccx > /dev/null 2>&1") == 0; }

std::vector<Vec3> run_calculix_static(const TetMesh& mesh, const Material& material,
                                      std::span<const PrescribedDisplacement> prescribed,
                                      const CalculixOptions& options,
                                      const std::filesystem::path& work_dir) {
  std::filesystem::create_directories(work_dir);
  std::filesystem::remove(work_dir / "deck.dat");
  write_deck(work_dir / "deck.inp", mesh, material, prescribed, options);
  // One thread: other builds share the machine, and the deck is small.
  const std::string command = "cd '" + work_dir.string() +
                              "' && OMP_NUM_THREADS=1 CCX_NPROC_EQUATION_SOLVER=1 ccx -i deck > ccx.log 2>&1";
  const int status = std::system(command.c_str());
  const std::string log = read_text(work_dir / "ccx.log");
  if (status != 0 || log.find("*ERROR") != std::string::npos || !std::filesystem::exists(work_dir / "deck.dat")) {
    throw std::runtime_error("calculix: ccx failed (status " + std::to_string(status) + "):\n" + tail(log));
  }
  return read_displacements(read_text(work_dir / "deck.dat"), mesh.vertices.size());
}

}  // namespace sb::fem
