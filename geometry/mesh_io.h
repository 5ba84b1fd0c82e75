// Reading and writing meshes and point clouds: PLY (ASCII and binary), OBJ, STL (read only).
// Every failure throws sb::FileError naming the file and what is wrong with it.
#pragma once

#include "geometry/files.h"
#include "geometry/types.h"

#include <filesystem>

namespace sb {

enum class PlyEncoding { binary_little_endian, ascii };

struct MeshWriteOptions {
  PlyEncoding ply_encoding = PlyEncoding::binary_little_endian;
};

// Chooses the format by extension: .ply, .obj, .stl (case-insensitive).
// Polygons with more than three corners are fanned into triangles.
TriangleMesh read_triangle_mesh(const std::filesystem::path& path);
// Chooses the format by extension: .ply or .obj. Written atomically (temp file, then rename).
void write_triangle_mesh(const std::filesystem::path& path, const TriangleMesh& mesh,
                         const MeshWriteOptions& options = {});

// PLY only: x,y,z, optional nx,ny,nz, optional u,v (int source pixel).
PointCloud read_point_cloud(const std::filesystem::path& path);
void write_point_cloud(const std::filesystem::path& path, const PointCloud& cloud,
                       const MeshWriteOptions& options = {});

}  // namespace sb
