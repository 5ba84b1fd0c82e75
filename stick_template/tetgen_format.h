// TetGen's .node and .ele text formats, 0-based (tetgen -z), full double precision. The
// template bundle stores its tets this way too, so TetGen's tools read it.
#pragma once

#include "geometry/types.h"

#include <filesystem>
#include <ostream>
#include <vector>

namespace sb {

// "<count> 3 0 0" and one "<index> x y z" row per vertex; also part 1 of a .smesh file.
void write_tetgen_nodes(std::ostream& out, const std::vector<Vec3>& vertices);
// "<count> 4 0" and one "<index> a b c d" row per tet.
void write_tetgen_tets(std::ostream& out, const std::vector<Tet>& tets);

// Both throw FileError for a missing, truncated or malformed file. Rows must be numbered
// 0, 1, 2, ...; attributes and boundary markers are skipped.
std::vector<Vec3> read_tetgen_nodes(const std::filesystem::path& path);
std::vector<Tet> read_tetgen_tets(const std::filesystem::path& path);

}  // namespace sb
