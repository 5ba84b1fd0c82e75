#include "stick_template/tetgen_format.h"

#include "geometry/files.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>

namespace sb {

void write_tetgen_nodes(std::ostream& out, const std::vector<Vec3>& vertices) {
  out << std::setprecision(std::numeric_limits<double>::max_digits10);
  out << vertices.size() << " 3 0 0\n";
  for (std::size_t i = 0; i < vertices.size(); ++i)
    out << i << ' ' << vertices[i].x() << ' ' << vertices[i].y() << ' ' << vertices[i].z() << '\n';
}

void write_tetgen_tets(std::ostream& out, const std::vector<Tet>& tets) {
  out << tets.size() << " 4 0\n";
  for (std::size_t i = 0; i < tets.size(); ++i)
    out << i << ' ' << tets[i][0] << ' ' << tets[i][1] << ' ' << tets[i][2] << ' ' << tets[i][3] << '\n';
}

namespace {

// The numbers of a file, '#' comments skipped.
std::vector<double> read_numbers(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open");
  std::vector<double> numbers;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line.substr(0, line.find('#')));
    double v = 0;
    while (ls >> v) numbers.push_back(v);
    if (!ls.eof()) throw FileError(path, "not a number in line \"" + line + "\"");
  }
  return numbers;
}

// Splits header and rows; `row_size` gets the header and returns the numbers per row.
template <typename RowSize>
std::vector<double> rows_of(const std::filesystem::path& path, std::size_t header_size, RowSize row_size,
                            std::size_t& rows, std::size_t& columns) {
  std::vector<double> n = read_numbers(path);
  if (n.size() < header_size) throw FileError(path, "header is missing");
  rows = static_cast<std::size_t>(n[0]);
  columns = row_size(n);
  if (n.size() != header_size + rows * columns)
    throw FileError(path, "expected " + std::to_string(rows) + " rows of " + std::to_string(columns) + " numbers");
  for (std::size_t r = 0; r < rows; ++r)
    if (n[header_size + r * columns] != static_cast<double>(r))
      throw FileError(path, "row " + std::to_string(r) + " is not numbered " + std::to_string(r));
  return {n.begin() + static_cast<std::ptrdiff_t>(header_size), n.end()};
}

}  // namespace

std::vector<Vec3> read_tetgen_nodes(const std::filesystem::path& path) {
  std::size_t rows = 0, columns = 0;
  const std::vector<double> v = rows_of(path, 4, [&](const std::vector<double>& h) {
    if (h[1] != 3) throw FileError(path, "not three-dimensional");
    return 4 + static_cast<std::size_t>(h[2]) + static_cast<std::size_t>(h[3]);
  }, rows, columns);
  std::vector<Vec3> points(rows);
  for (std::size_t r = 0; r < rows; ++r) points[r] = Vec3(v[r * columns + 1], v[r * columns + 2], v[r * columns + 3]);
  return points;
}

std::vector<Tet> read_tetgen_tets(const std::filesystem::path& path) {
  std::size_t rows = 0, columns = 0;
  const std::vector<double> v = rows_of(path, 3, [&](const std::vector<double>& h) {
    if (h[1] != 4) throw FileError(path, "not four nodes per tet (linear tets expected)");
    return 5 + static_cast<std::size_t>(h[2]);
  }, rows, columns);
  std::vector<Tet> tets(rows);
  for (std::size_t r = 0; r < rows; ++r)
    for (int k = 0; k < 4; ++k) {
      const double idx = v[r * columns + 1 + k];
      if (idx < 0 || idx != std::floor(idx) || idx > std::numeric_limits<std::int32_t>::max())
        throw FileError(path, "tet " + std::to_string(r) + " has a bad vertex index");
      tets[r][k] = static_cast<std::int32_t>(idx);
    }
  return tets;
}

}  // namespace sb
