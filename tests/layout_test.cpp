// The stage tables of reconstruction/README.md and fem_gpu/README.md name the files as they
// are: every file a table names exists, and every GPU twin and production kernel is in a table.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
const fs::path kRoot = STICKBEND_SOURCE_DIR;

// The files one table row's cells name: `a.h/.cpp` is a.h and a.cpp; a bare name is in the
// folder of the cell's last path, or in the README's own folder.
std::set<fs::path> files_named(const fs::path& readme) {
  std::ifstream in(kRoot / readme);
  std::set<fs::path> files;
  const std::regex code("`([A-Za-z0-9_./]+\\.(h|cpp|comp|glsl)(/\\.cpp)?)`");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| ", 0) != 0 || line.find("`") == std::string::npos) continue;
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, '|');) {
      fs::path folder = readme.parent_path();
      for (auto m = std::sregex_iterator(cell.begin(), cell.end(), code); m != std::sregex_iterator(); ++m) {
        std::string name = (*m)[1];
        const bool both = name.size() > 7 && name.compare(name.size() - 7, 7, ".h/.cpp") == 0;
        if (both) name.resize(name.size() - 5);
        fs::path path = name.find('/') != std::string::npos ? fs::path(name) : folder / name;
        folder = path.parent_path();
        files.insert(path);
        if (both) files.insert(fs::path(path).replace_extension(".cpp"));
      }
    }
  }
  return files;
}

TEST(Layout, StageTablesNameTheFilesAsTheyAre) {
  std::set<fs::path> named;
  for (const char* readme : {"reconstruction/README.md", "fem_gpu/README.md"}) {
    const std::set<fs::path> files = files_named(readme);
    EXPECT_GT(files.size(), 10u) << readme;
    for (const fs::path& f : files) EXPECT_TRUE(fs::exists(kRoot / f)) << readme << " names " << f << ", which is not there";
    named.insert(files.begin(), files.end());
  }
  for (const auto& e : fs::directory_iterator(kRoot / "reconstruction")) {
    const std::string name = e.path().filename().string();
    if (name.size() > 8 && name.compare(name.size() - 8, 8, "_gpu.cpp") == 0) {
      EXPECT_TRUE(named.count(fs::path("reconstruction") / name)) << name << " is a GPU twin no stage table names";
    }
  }
  for (const auto& e : fs::directory_iterator(kRoot / "compute_shaders")) {
    if (e.path().extension() == ".comp") {
      EXPECT_TRUE(named.count(fs::path("compute_shaders") / e.path().filename()))
          << e.path().filename() << " is a production kernel no stage table names";
    }
  }
}

}  // namespace
