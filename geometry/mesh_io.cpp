// PLY, OBJ and STL are hand-read here rather than through Open3D's readers: those drop the
// per-point source pixel a stereo cloud carries and report a truncated file only as a generic
// warning, while every stage here needs to know which file is wrong and why.
#include "geometry/mesh_io.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
#include <unordered_map>

namespace sb {

namespace fs = std::filesystem;

namespace {

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void check_finite(const fs::path& path, const std::vector<Vec3>& points, const char* what) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw FileError(path, std::string("non-finite ") + what + " at index " + std::to_string(i));
    }
  }
}

void check_triangles(const fs::path& path, const TriangleMesh& mesh) {
  const auto n = static_cast<std::int64_t>(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (std::int32_t v : mesh.triangles[t]) {
      if (v < 0 || v >= n) {
        throw FileError(path, "triangle " + std::to_string(t) + " refers to vertex " +
                                  std::to_string(v) + " but the file has " + std::to_string(n) +
                                  " vertices");
      }
    }
  }
}

// Fans a polygon (corner indices) into triangles.
void append_fan(std::vector<Triangle>& out, const std::vector<std::int32_t>& corners) {
  for (std::size_t i = 1; i + 1 < corners.size(); ++i) {
    out.push_back({corners[0], corners[i], corners[i + 1]});
  }
}

// ----------------------------------------------------------------------------------------------
// PLY

enum class PlyType { i8, u8, i16, u16, i32, u32, f32, f64 };

std::optional<PlyType> parse_ply_type(const std::string& name) {
  static const std::map<std::string, PlyType> types = {
      {"char", PlyType::i8},    {"int8", PlyType::i8},     {"uchar", PlyType::u8},
      {"uint8", PlyType::u8},   {"short", PlyType::i16},   {"int16", PlyType::i16},
      {"ushort", PlyType::u16}, {"uint16", PlyType::u16},  {"int", PlyType::i32},
      {"int32", PlyType::i32},  {"uint", PlyType::u32},    {"uint32", PlyType::u32},
      {"float", PlyType::f32},  {"float32", PlyType::f32}, {"double", PlyType::f64},
      {"float64", PlyType::f64}};
  auto it = types.find(name);
  if (it == types.end()) return std::nullopt;
  return it->second;
}

std::size_t ply_type_size(PlyType t) {
  switch (t) {
    case PlyType::i8:
    case PlyType::u8: return 1;
    case PlyType::i16:
    case PlyType::u16: return 2;
    case PlyType::i32:
    case PlyType::u32:
    case PlyType::f32: return 4;
    case PlyType::f64: return 8;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::f32;
  bool is_list = false;
  PlyType count_type = PlyType::u8;
};

struct PlyElement {
  std::string name;
  std::int64_t count = 0;
  std::vector<PlyProperty> properties;

  int index_of(std::string_view property) const {
    for (std::size_t i = 0; i < properties.size(); ++i) {
      if (properties[i].name == property) return static_cast<int>(i);
    }
    return -1;
  }
};

enum class PlyFormat { ascii, binary_le, binary_be };

struct PlyHeader {
  PlyFormat format = PlyFormat::ascii;
  std::vector<PlyElement> elements;
};

PlyHeader read_ply_header(const fs::path& path, std::istream& in) {
  std::string line;
  if (!std::getline(in, line) || (line != "ply" && line != "ply\r")) {
    throw FileError(path, "not a PLY file (first line is not 'ply')");
  }
  PlyHeader header;
  bool have_format = false;
  int line_no = 1;
  while (true) {
    if (!std::getline(in, line)) throw FileError(path, "PLY header has no 'end_header'");
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    const std::string where = "PLY header line " + std::to_string(line_no) + ": ";
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") break;
    if (keyword == "format") {
      std::string format, version;
      words >> format >> version;
      if (format == "ascii") header.format = PlyFormat::ascii;
      else if (format == "binary_little_endian") header.format = PlyFormat::binary_le;
      else if (format == "binary_big_endian") header.format = PlyFormat::binary_be;
      else throw FileError(path, where + "unknown format '" + format + "'");
      have_format = true;
    } else if (keyword == "element") {
      PlyElement element;
      if (!(words >> element.name >> element.count) || element.count < 0) {
        throw FileError(path, where + "malformed element line '" + line + "'");
      }
      header.elements.push_back(element);
    } else if (keyword == "property") {
      if (header.elements.empty()) throw FileError(path, where + "property before any element");
      PlyProperty property;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> property.name;
        auto ct = parse_ply_type(count_type);
        auto it = parse_ply_type(item_type);
        if (!ct || !it || property.name.empty()) {
          throw FileError(path, where + "malformed list property '" + line + "'");
        }
        property.is_list = true;
        property.count_type = *ct;
        property.type = *it;
      } else {
        words >> property.name;
        auto t = parse_ply_type(type);
        if (!t || property.name.empty()) {
          throw FileError(path, where + "malformed property '" + line + "'");
        }
        property.type = *t;
      }
      header.elements.back().properties.push_back(property);
    } else {
      throw FileError(path, where + "unknown keyword '" + keyword + "'");
    }
  }
  if (!have_format) throw FileError(path, "PLY header has no 'format' line");
  return header;
}

// Reads values of one PLY body, ASCII or binary, with the element and instance for errors.
class PlyBodyReader {
 public:
  PlyBodyReader(const fs::path& path, std::istream& in, PlyFormat format)
      : path_(path), in_(in), format_(format) {}

  void at(const PlyElement& element, std::int64_t instance) {
    element_ = &element;
    instance_ = instance;
  }

  double read(PlyType type) {
    if (format_ == PlyFormat::ascii) {
      std::string token;
      if (!(in_ >> token)) fail("file ends early (truncated?)");
      double value = 0;
      const char* first = token.data();
      const char* last = token.data() + token.size();
      auto [ptr, ec] = std::from_chars(first, last, value);
      if (ec != std::errc() || ptr != last) fail("'" + token + "' is not a number");
      return value;
    }
    unsigned char bytes[8];
    const std::size_t size = ply_type_size(type);
    in_.read(reinterpret_cast<char*>(bytes), static_cast<std::streamsize>(size));
    if (in_.gcount() != static_cast<std::streamsize>(size)) fail("file ends early (truncated?)");
    const bool swap = (format_ == PlyFormat::binary_be) != (std::endian::native == std::endian::big);
    if (swap) std::reverse(bytes, bytes + size);
    return decode(type, bytes);
  }

  [[noreturn]] void fail(const std::string& problem) const {
    throw FileError(path_, "PLY element '" + element_->name + "' " + std::to_string(instance_) +
                               " of " + std::to_string(element_->count) + ": " + problem);
  }

 private:
  template <typename T>
  static double as(const unsigned char* bytes) {
    T v;
    std::memcpy(&v, bytes, sizeof(T));
    return static_cast<double>(v);
  }
  static double decode(PlyType type, const unsigned char* b) {
    switch (type) {
      case PlyType::i8: return as<std::int8_t>(b);
      case PlyType::u8: return as<std::uint8_t>(b);
      case PlyType::i16: return as<std::int16_t>(b);
      case PlyType::u16: return as<std::uint16_t>(b);
      case PlyType::i32: return as<std::int32_t>(b);
      case PlyType::u32: return as<std::uint32_t>(b);
      case PlyType::f32: return as<float>(b);
      case PlyType::f64: return as<double>(b);
    }
    return 0;
  }

  const fs::path& path_;
  std::istream& in_;
  PlyFormat format_;
  const PlyElement* element_ = nullptr;
  std::int64_t instance_ = 0;
};

struct PlyContents {
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;
  std::vector<Pixel> pixels;
  std::vector<Triangle> triangles;
};

// Collects vertex positions (x,y,z), normals (nx,ny,nz), source pixels (pixel_u,pixel_v) and
// faces (vertex_indices or vertex_index); other elements and properties are read past.
PlyContents read_ply(const fs::path& path) {
  std::ifstream in = open_for_reading(path);
  const PlyHeader header = read_ply_header(path, in);
  // The counts the header declares must fit in the bytes after it (a binary item takes at least
  // its scalars and list counts, an ASCII one two characters a property), before anything is
  // allocated for them: a damaged count would otherwise ask for gigabytes.
  const auto body_bytes = static_cast<long double>(fs::file_size(path)) - static_cast<long double>(in.tellg());
  long double needed = 0;
  for (const PlyElement& element : header.elements) {
    std::size_t item = 0;
    for (const PlyProperty& p : element.properties)
      item += header.format == PlyFormat::ascii ? 2 : ply_type_size(p.is_list ? p.count_type : p.type);
    needed += static_cast<long double>(element.count) * static_cast<long double>(item);
  }
  if (needed > body_bytes)
    throw FileError(path, "ends early: its header declares more elements than the " +
                              std::to_string(static_cast<long long>(body_bytes)) +
                              " bytes after it can hold (truncated, or a wrong count)");
  PlyBodyReader reader(path, in, header.format);
  PlyContents out;
  bool have_vertices = false;

  for (const PlyElement& element : header.elements) {
    const bool is_vertex = element.name == "vertex";
    const bool is_face = element.name == "face";
    int xyz[3] = {-1, -1, -1}, nxyz[3] = {-1, -1, -1}, uv[2] = {-1, -1}, face_list = -1;
    if (is_vertex) {
      have_vertices = true;
      const char* names[3] = {"x", "y", "z"};
      const char* normal_names[3] = {"nx", "ny", "nz"};
      for (int k = 0; k < 3; ++k) {
        xyz[k] = element.index_of(names[k]);
        nxyz[k] = element.index_of(normal_names[k]);
        if (xyz[k] < 0) throw FileError(path, std::string("PLY vertex has no '") + names[k] + "'");
      }
      uv[0] = element.index_of("pixel_u");
      uv[1] = element.index_of("pixel_v");
      out.positions.resize(static_cast<std::size_t>(element.count));
      if (nxyz[0] >= 0 && nxyz[1] >= 0 && nxyz[2] >= 0) {
        out.normals.resize(out.positions.size());
      }
      if (uv[0] >= 0 && uv[1] >= 0) out.pixels.resize(out.positions.size());
    }
    if (is_face) {
      face_list = element.index_of("vertex_indices");
      if (face_list < 0) face_list = element.index_of("vertex_index");
      if (face_list < 0 || !element.properties[static_cast<std::size_t>(face_list)].is_list) {
        throw FileError(path, "PLY face has no 'vertex_indices' list");
      }
      out.triangles.reserve(static_cast<std::size_t>(element.count));
    }

    // An element without properties takes no bytes, however many it declares (a damaged
    // header can declare billions): nothing to read past.
    if (element.properties.empty()) continue;
    std::vector<double> scalars(element.properties.size());
    std::vector<std::int32_t> corners;
    for (std::int64_t i = 0; i < element.count; ++i) {
      reader.at(element, i);
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        if (!property.is_list) {
          scalars[p] = reader.read(property.type);
          continue;
        }
        const double count = reader.read(property.count_type);
        if (count < 0 || count != std::floor(count)) reader.fail("bad list length");
        const bool keep = is_face && static_cast<int>(p) == face_list;
        if (keep) corners.clear();
        for (std::int64_t c = 0; c < static_cast<std::int64_t>(count); ++c) {
          const double value = reader.read(property.type);
          if (keep) corners.push_back(static_cast<std::int32_t>(value));
        }
        if (keep) {
          if (corners.size() < 3) reader.fail("face with fewer than 3 corners");
          append_fan(out.triangles, corners);
        }
      }
      if (is_vertex) {
        const auto v = static_cast<std::size_t>(i);
        out.positions[v] = Vec3(scalars[static_cast<std::size_t>(xyz[0])],
                                scalars[static_cast<std::size_t>(xyz[1])],
                                scalars[static_cast<std::size_t>(xyz[2])]);
        if (!out.normals.empty()) {
          out.normals[v] = Vec3(scalars[static_cast<std::size_t>(nxyz[0])],
                                scalars[static_cast<std::size_t>(nxyz[1])],
                                scalars[static_cast<std::size_t>(nxyz[2])]);
        }
        if (!out.pixels.empty()) {
          out.pixels[v] = {static_cast<std::int32_t>(scalars[static_cast<std::size_t>(uv[0])]),
                           static_cast<std::int32_t>(scalars[static_cast<std::size_t>(uv[1])])};
        }
      }
    }
  }
  if (!have_vertices) throw FileError(path, "PLY file has no 'vertex' element");
  check_finite(path, out.positions, "vertex position");
  return out;
}

// One vertex property to write: its PLY name and type, and how to get its value.
struct PlyColumn {
  const char* name;
  const char* type;  // "double", "float" or "int"
  std::function<double(std::size_t)> value;
};

template <typename T>
void put_binary(std::ostream& out, double v) {
  const T t = static_cast<T>(v);
  char bytes[sizeof(T)];
  std::memcpy(bytes, &t, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(bytes, bytes + sizeof(T));
  out.write(bytes, sizeof(T));
}

void put_value(std::ostream& out, PlyEncoding encoding, std::string_view type, double v) {
  if (encoding == PlyEncoding::ascii) {
    out << v;
    return;
  }
  if (type == "double") put_binary<double>(out, v);
  else if (type == "float") put_binary<float>(out, v);
  else put_binary<std::int32_t>(out, v);
}

void write_ply(const fs::path& path, std::size_t vertex_count,
               const std::vector<PlyColumn>& columns, const std::vector<Triangle>& triangles,
               const MeshWriteOptions& options) {
  write_file_atomically(path, [&](std::ostream& out) {
    const bool ascii = options.ply_encoding == PlyEncoding::ascii;
    out << "ply\nformat " << (ascii ? "ascii" : "binary_little_endian") << " 1.0\n"
        << "comment written by stickbend\n"
        << "element vertex " << vertex_count << "\n";
    for (const PlyColumn& c : columns) out << "property " << c.type << " " << c.name << "\n";
    if (!triangles.empty()) {
      out << "element face " << triangles.size() << "\nproperty list uchar int vertex_indices\n";
    }
    out << "end_header\n";
    out.precision(17);
    for (std::size_t i = 0; i < vertex_count; ++i) {
      for (std::size_t c = 0; c < columns.size(); ++c) {
        if (ascii && c > 0) out << ' ';
        put_value(out, options.ply_encoding, columns[c].type, columns[c].value(i));
      }
      if (ascii) out << '\n';
    }
    for (const Triangle& t : triangles) {
      if (ascii) {
        out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
      } else {
        out.put(3);
        for (std::int32_t v : t) put_binary<std::int32_t>(out, v);
      }
    }
  });
}

std::vector<PlyColumn> position_columns(const std::vector<Vec3>& p, const char* type) {
  return {{"x", type, [&p](std::size_t i) { return p[i].x(); }},
          {"y", type, [&p](std::size_t i) { return p[i].y(); }},
          {"z", type, [&p](std::size_t i) { return p[i].z(); }}};
}

// ----------------------------------------------------------------------------------------------
// OBJ

// Parses one OBJ face corner ("7", "7/2", "7//3", "-1/..."), 1-based or negative-relative.
std::int32_t parse_obj_corner(const fs::path& path, int line_no, const std::string& token,
                              std::size_t vertex_count) {
  const std::string index_text = token.substr(0, token.find('/'));
  long long index = 0;
  auto [ptr, ec] = std::from_chars(index_text.data(), index_text.data() + index_text.size(), index);
  if (ec != std::errc() || ptr != index_text.data() + index_text.size() || index == 0) {
    throw FileError(path, "OBJ line " + std::to_string(line_no) + ": bad face corner '" + token + "'");
  }
  const long long resolved = index > 0 ? index - 1 : static_cast<long long>(vertex_count) + index;
  if (resolved < 0 || resolved >= static_cast<long long>(vertex_count)) {
    throw FileError(path, "OBJ line " + std::to_string(line_no) + ": face corner " + token +
                              " refers to a vertex not defined before it");
  }
  return static_cast<std::int32_t>(resolved);
}

TriangleMesh read_obj(const fs::path& path) {
  std::ifstream in = open_for_reading(path);
  TriangleMesh mesh;
  std::string line;
  int line_no = 0;
  std::vector<std::int32_t> corners;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "v") {
      Vec3 p;
      if (!(words >> p.x() >> p.y() >> p.z())) {
        throw FileError(path, "OBJ line " + std::to_string(line_no) + ": malformed vertex '" + line + "'");
      }
      mesh.vertices.push_back(p);
    } else if (keyword == "f") {
      corners.clear();
      std::string token;
      while (words >> token) {
        corners.push_back(parse_obj_corner(path, line_no, token, mesh.vertices.size()));
      }
      if (corners.size() < 3) {
        throw FileError(path, "OBJ line " + std::to_string(line_no) + ": face with fewer than 3 corners");
      }
      append_fan(mesh.triangles, corners);
    }
    // Normals, texture coordinates, groups and materials carry nothing a stage uses.
  }
  if (mesh.vertices.empty()) throw FileError(path, "OBJ file has no vertices");
  check_finite(path, mesh.vertices, "vertex position");
  return mesh;
}

void write_obj(const fs::path& path, const TriangleMesh& mesh) {
  write_file_atomically(path, [&](std::ostream& out) {
    out << "# written by stickbend\n";
    out.precision(17);
    for (const Vec3& v : mesh.vertices) out << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    for (const Triangle& t : mesh.triangles) {
      out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
    }
  }, false);
}

// ----------------------------------------------------------------------------------------------
// STL

// Welds STL's per-facet corners into shared vertices (exact coordinate match).
class VertexWelder {
 public:
  std::int32_t add(TriangleMesh& mesh, const Vec3& p) {
    const Key key{p.x(), p.y(), p.z()};
    auto [it, inserted] = index_.try_emplace(key, static_cast<std::int32_t>(mesh.vertices.size()));
    if (inserted) mesh.vertices.push_back(p);
    return it->second;
  }

 private:
  using Key = std::array<double, 3>;
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      std::size_t h = 0;
      for (double d : k) h = h * 1000003u ^ std::hash<double>()(d);
      return h;
    }
  };
  std::unordered_map<Key, std::int32_t, KeyHash> index_;
};

TriangleMesh read_stl(const fs::path& path) {
  std::ifstream in = open_for_reading(path);
  const auto file_size = static_cast<std::uint64_t>(fs::file_size(path));
  char header[80] = {};
  in.read(header, 80);
  std::uint32_t facet_count = 0;
  in.read(reinterpret_cast<char*>(&facet_count), 4);
  const bool looks_binary = in.gcount() == 4 && file_size == 84 + 50ull * facet_count;
  const bool starts_solid = std::strncmp(header, "solid", 5) == 0;

  TriangleMesh mesh;
  VertexWelder welder;
  if (looks_binary || !starts_solid) {
    if (file_size < 84) throw FileError(path, "binary STL shorter than its 84-byte header");
    if (file_size < 84 + 50ull * facet_count) {
      throw FileError(path, "binary STL truncated: header announces " + std::to_string(facet_count) +
                                " triangles (" + std::to_string(84 + 50ull * facet_count) +
                                " bytes) but the file has " + std::to_string(file_size) + " bytes");
    }
    for (std::uint32_t f = 0; f < facet_count; ++f) {
      float values[12];
      std::uint16_t attribute = 0;
      in.read(reinterpret_cast<char*>(values), sizeof(values));
      in.read(reinterpret_cast<char*>(&attribute), 2);
      Triangle t{};
      for (int c = 0; c < 3; ++c) {
        t[static_cast<std::size_t>(c)] =
            welder.add(mesh, Vec3(values[3 + 3 * c], values[4 + 3 * c], values[5 + 3 * c]));
      }
      mesh.triangles.push_back(t);
    }
  } else {
    in.clear();
    in.seekg(0);
    std::string word;
    int corner = 0;
    Triangle t{};
    while (in >> word) {
      if (word != "vertex") continue;
      Vec3 p;
      if (!(in >> p.x() >> p.y() >> p.z())) throw FileError(path, "ASCII STL: malformed vertex");
      t[static_cast<std::size_t>(corner++)] = welder.add(mesh, p);
      if (corner == 3) {
        mesh.triangles.push_back(t);
        corner = 0;
      }
    }
    if (corner != 0) throw FileError(path, "ASCII STL ends inside a facet (truncated?)");
  }
  if (mesh.triangles.empty()) throw FileError(path, "STL file has no triangles");
  check_finite(path, mesh.vertices, "vertex position");
  return mesh;
}

}  // namespace

TriangleMesh read_triangle_mesh(const fs::path& path) {
  const std::string ext = lower_extension(path);
  TriangleMesh mesh;
  if (ext == ".ply") {
    PlyContents ply = read_ply(path);
    mesh.vertices = std::move(ply.positions);
    mesh.triangles = std::move(ply.triangles);
  } else if (ext == ".obj") {
    mesh = read_obj(path);
  } else if (ext == ".stl") {
    mesh = read_stl(path);
  } else {
    throw FileError(path, "unknown mesh format '" + ext + "' (expected .ply, .obj or .stl)");
  }
  if (mesh.triangles.empty()) throw FileError(path, "mesh has no triangles");
  check_triangles(path, mesh);
  return mesh;
}

void write_triangle_mesh(const fs::path& path, const TriangleMesh& mesh,
                         const MeshWriteOptions& options) {
  const std::string ext = lower_extension(path);
  if (ext == ".ply") {
    // Doubles: a template bundle must read back bit-exact, or tet volumes can change sign.
    write_ply(path, mesh.vertices.size(), position_columns(mesh.vertices, "double"), mesh.triangles,
              options);
  } else if (ext == ".obj") {
    write_obj(path, mesh);
  } else {
    throw FileError(path, "cannot write mesh format '" + ext + "' (expected .ply or .obj)");
  }
}

PointCloud read_point_cloud(const fs::path& path) {
  if (lower_extension(path) != ".ply") throw FileError(path, "point clouds are read from .ply only");
  PlyContents ply = read_ply(path);
  PointCloud cloud;
  cloud.points = std::move(ply.positions);
  cloud.normals = std::move(ply.normals);
  cloud.pixels = std::move(ply.pixels);
  check_finite(path, cloud.normals, "normal");
  return cloud;
}

void write_point_cloud(const fs::path& path, const PointCloud& cloud, const MeshWriteOptions& options) {
  if (lower_extension(path) != ".ply") throw FileError(path, "point clouds are written as .ply only");
  if ((cloud.has_normals() && cloud.normals.size() != cloud.size()) ||
      (cloud.has_pixels() && cloud.pixels.size() != cloud.size())) {
    throw FileError(path, "point cloud has normals or pixels for only some points");
  }
  // Floats: a stereo cloud is millimetre-noisy and large.
  std::vector<PlyColumn> columns = position_columns(cloud.points, "float");
  const auto& n = cloud.normals;
  const auto& px = cloud.pixels;
  if (cloud.has_normals()) {
    columns.push_back({"nx", "float", [&n](std::size_t i) { return n[i].x(); }});
    columns.push_back({"ny", "float", [&n](std::size_t i) { return n[i].y(); }});
    columns.push_back({"nz", "float", [&n](std::size_t i) { return n[i].z(); }});
  }
  if (cloud.has_pixels()) {
    columns.push_back({"pixel_u", "int", [&px](std::size_t i) { return px[i].u; }});
    columns.push_back({"pixel_v", "int", [&px](std::size_t i) { return px[i].v; }});
  }
  write_ply(path, cloud.size(), columns, {}, options);
}

}  // namespace sb
