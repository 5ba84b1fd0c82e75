#include "geometry/mesh_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>

namespace fs = std::filesystem;

namespace {

fs::path tmp_dir(const std::string& name) {
  fs::path dir = fs::path(STICKBEND_TEST_TMP) / ("mesh_io_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A closed tetrahedron with one quad-free triangle list.
sb::TriangleMesh unit_tet() {
  sb::TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1.25}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  return m;
}

void expect_same_mesh(const sb::TriangleMesh& a, const sb::TriangleMesh& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles, b.triangles);
  for (std::size_t i = 0; i < a.vertices.size(); ++i) EXPECT_EQ(a.vertices[i], b.vertices[i]);
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const sb::FileError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MeshIo, PlyBinaryAndAsciiRoundTripExactly) {
  const fs::path dir = tmp_dir("ply");
  const sb::TriangleMesh mesh = unit_tet();
  for (auto encoding : {sb::PlyEncoding::binary_little_endian, sb::PlyEncoding::ascii}) {
    const fs::path p = dir / "m.ply";
    sb::write_triangle_mesh(p, mesh, {.ply_encoding = encoding});
    expect_same_mesh(mesh, sb::read_triangle_mesh(p));
  }
}

TEST(MeshIo, ObjRoundTripAndQuadsAreFanned) {
  const fs::path dir = tmp_dir("obj");
  sb::write_triangle_mesh(dir / "m.obj", unit_tet());
  expect_same_mesh(unit_tet(), sb::read_triangle_mesh(dir / "m.obj"));

  write_text(dir / "quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 -1//1\n");
  const sb::TriangleMesh quad = sb::read_triangle_mesh(dir / "quad.obj");
  ASSERT_EQ(quad.triangles.size(), 2u);
  EXPECT_EQ(quad.triangles[1], (sb::Triangle{0, 2, 3}));
}

TEST(MeshIo, AsciiAndBinaryStlAreWelded) {
  const fs::path dir = tmp_dir("stl");
  const sb::TriangleMesh mesh = unit_tet();
  std::string ascii = "solid t\n";
  std::ofstream bin(dir / "m.stl", std::ios::binary);
  char header[80] = "binary";
  bin.write(header, 80);
  const std::uint32_t n = 4;
  bin.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : mesh.triangles) {
    float values[12] = {};
    ascii += "facet normal 0 0 0\nouter loop\n";
    for (int c = 0; c < 3; ++c) {
      const auto& v = mesh.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(c)])];
      for (int k = 0; k < 3; ++k) values[3 + 3 * c + k] = static_cast<float>(v[k]);
      ascii += "vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
    }
    ascii += "endloop\nendfacet\n";
    bin.write(reinterpret_cast<const char*>(values), sizeof(values));
    bin.write("\0\0", 2);
  }
  bin.close();
  write_text(dir / "a.stl", ascii + "endsolid t\n");
  for (const char* name : {"m.stl", "a.stl"}) {
    const sb::TriangleMesh read = sb::read_triangle_mesh(dir / name);
    EXPECT_EQ(read.vertices.size(), 4u) << name;
    EXPECT_EQ(read.triangles.size(), 4u) << name;
  }
}

TEST(MeshIo, PointCloudKeepsNormalsAndPixels) {
  const fs::path dir = tmp_dir("cloud");
  sb::PointCloud cloud;
  cloud.points = {{0.5, 0.25, 3.0}, {-1.0, 2.0, 4.5}};
  cloud.normals = {{0, 0, 1}, {1, 0, 0}};
  cloud.pixels = {{10, 20}, {671, 607}};
  for (auto encoding : {sb::PlyEncoding::binary_little_endian, sb::PlyEncoding::ascii}) {
    sb::write_point_cloud(dir / "c.ply", cloud, {.ply_encoding = encoding});
    const sb::PointCloud read = sb::read_point_cloud(dir / "c.ply");
    ASSERT_EQ(read.size(), 2u);
    EXPECT_EQ(read.pixels, cloud.pixels);
    EXPECT_EQ(read.normals, cloud.normals);
    EXPECT_EQ(read.points, cloud.points);  // all values are exact in float
  }
}

TEST(MeshIo, TruncatedBinaryPlyNamesFileAndElement) {
  const fs::path dir = tmp_dir("truncated");
  const fs::path p = dir / "m.ply";
  sb::write_triangle_mesh(p, unit_tet());
  fs::resize_file(p, fs::file_size(p) - 7);
  const std::string error = error_of([&] { sb::read_triangle_mesh(p); });
  EXPECT_NE(error.find(p.string()), std::string::npos) << error;
  EXPECT_NE(error.find("face"), std::string::npos) << error;
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
}

TEST(MeshIo, MalformedFilesGiveClearErrors) {
  const fs::path dir = tmp_dir("malformed");
  struct Case {
    const char* name;
    std::string text;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"not.ply", "solid\n", "not a PLY file"},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "end_header"},
      {"badnum.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                     "property float z\nend_header\n0 abc 0\n", "'abc' is not a number"},
      {"range.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                    "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "refers to vertex 7"},
      {"short.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                    "property float z\nend_header\n0 0 0\n1 0\n", "ends early"},
      {"bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "line 4"},
      {"trunc.stl", std::string(80, 'x') + std::string("\x05\0\0\0", 4) + std::string(60, '\0'), "truncated"},
      {"mesh.xyz", "0 0 0\n", "unknown mesh format"},
  };
  for (const Case& c : cases) {
    write_text(dir / c.name, c.text);
    const std::string error = error_of([&] { sb::read_triangle_mesh(dir / c.name); });
    EXPECT_NE(error.find(c.expect), std::string::npos) << c.name << ": " << error;
    EXPECT_NE(error.find(c.name), std::string::npos) << c.name << ": " << error;
  }
  EXPECT_NE(error_of([&] { sb::read_triangle_mesh(dir / "missing.ply"); }).find("no such file"),
            std::string::npos);
}

TEST(MeshIo, FailedWriteLeavesNothingBehind) {
  const fs::path dir = tmp_dir("atomic");
  const fs::path p = dir / "m.ply";
  EXPECT_THROW(sb::write_file_atomically(p, [](std::ostream& out) {
                 out << "ply\n";
                 throw std::runtime_error("interrupted");
               }),
               std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir));
  EXPECT_THROW(sb::write_directory_atomically(dir / "bundle", {"bundle", "m.json", {"m.json", "a.txt"}, {}}, false,
                                              [](const fs::path& tmp) {
                                                std::ofstream(tmp / "a.txt") << "half";
                                                throw std::runtime_error("interrupted");
                                              }),
               std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir));
}

// A path under a file, or a directory where a file is to be written, is refused with the
// culprit named, not with std::filesystem's bare "Not a directory".
TEST(MeshIo, WritingUnderAFileOrOntoADirectoryNamesTheCulprit) {
  const fs::path dir = tmp_dir("culprit");
  std::ofstream(dir / "afile") << "x";
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const sb::FileError& e) {
      return std::string(e.what());
    }
    return std::string("no FileError");
  };
  const auto write_file = [](const fs::path& p) { sb::write_file_atomically(p, [](std::ostream& out) { out << "x"; }); };
  const std::string under = message([&] { write_file(dir / "afile" / "sub" / "m.json"); });
  EXPECT_NE(under.find((dir / "afile").string() + " is a file, not a directory"), std::string::npos) << under;
  const std::string onto = message([&] { write_file(dir); });
  EXPECT_NE(onto.find("is a directory"), std::string::npos) << onto;
  const std::string lock = message([&] { const sb::DirectoryLock l(dir / "afile" / "out"); });
  EXPECT_NE(lock.find("is a file, not a directory"), std::string::npos) << lock;
  const std::string on_file = message([&] { const sb::DirectoryLock l(dir / "afile"); });
  EXPECT_NE(on_file.find("not a directory"), std::string::npos) << on_file;
  const sb::ProductKind kind{"bundle", "m.json", {"m.json"}, {}};
  const std::string product = message([&] { sb::check_product_directory(dir / "afile" / "b", kind, false); });
  EXPECT_NE(product.find("is a file, not a directory"), std::string::npos) << product;
  const std::string made = message([&] { sb::make_directories(dir / "afile" / "out" / "logs"); });
  EXPECT_NE(made.find("afile is a file, not a directory"), std::string::npos) << made;
  const std::string made_on_file = message([&] { sb::make_directories(dir / "afile"); });
  EXPECT_NE(made_on_file.find("exists and is not a directory"), std::string::npos) << made_on_file;
  const std::string destination = message([&] { sb::check_file_destination(dir); });
  EXPECT_NE(destination.find("is a directory"), std::string::npos) << destination;
  EXPECT_NO_THROW(sb::check_file_destination(dir / "new" / "report.json")) << "a directory yet to be made is fine";
  EXPECT_FALSE(fs::exists(dir / "new")) << "checking makes nothing";
  EXPECT_EQ(std::ifstream(dir / "afile").get(), 'x');
}

// Issue 14.1: a command's --out replaces only its own kind of product; another directory is
// refused, and --force replaces only the product's entries in it.
TEST(ProductDirectory, ForeignDirectoryIsRefusedAndForceKeepsWhatIsNotTheProducts) {
  const fs::path dir = tmp_dir("product");
  const sb::ProductKind kind{"bundle", "m.json", {"m.json", "data.txt", "old.txt"},
                             [](const fs::path& d) { return fs::exists(d / "m.json"); }};
  const auto write = [&](const fs::path& at, bool force) {
    sb::write_directory_atomically(at, kind, force, [](const fs::path& tmp) {
      std::ofstream(tmp / "data.txt") << "new";
      std::ofstream(tmp / "m.json") << "{}";
    });
  };
  const auto text = [](const fs::path& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  fs::create_directories(dir / "home");
  std::ofstream(dir / "home" / "keep") << "x";
  std::ofstream(dir / "home" / "data.txt") << "mine";
  try {
    write(dir / "home", false);
    ADD_FAILURE() << "a directory that holds no bundle was replaced";
  } catch (const sb::FileError& e) {
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  EXPECT_EQ(text(dir / "home" / "keep"), "x");
  EXPECT_EQ(text(dir / "home" / "data.txt"), "mine");
  EXPECT_FALSE(fs::exists(dir / "home" / "m.json"));

  write(dir / "home", true);  // --force: the bundle's entries replaced, the rest kept
  EXPECT_EQ(text(dir / "home" / "keep"), "x");
  EXPECT_EQ(text(dir / "home" / "data.txt"), "new");
  std::ofstream(dir / "home" / "old.txt") << "an entry of the old bundle";
  write(dir / "home", false);  // now a bundle: replaced without --force, old entries gone
  EXPECT_FALSE(fs::exists(dir / "home" / "old.txt"));
  EXPECT_EQ(text(dir / "home" / "keep"), "x");

  write(dir / "new", false);  // absent, and empty: written
  fs::create_directories(dir / "empty");
  write(dir / "empty", false);
  EXPECT_EQ(text(dir / "empty" / "data.txt"), "new");
  EXPECT_THROW(write(dir / "home" / "keep", false), sb::FileError) << "a file is no directory";
  EXPECT_THROW(write("", false), sb::FileError);
  EXPECT_THROW(write(" ", false), sb::FileError);
}
