#include "app/template_command.h"

#include <cmath>

#include "geometry/mesh_io.h"
#include "stick_template/procedural.h"
#include "stick_template/stick_template.h"
#include "stick_template/template_error.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace sb {

namespace {

struct TemplateArgs {
  bool procedural = false;
  std::filesystem::path params;
  std::filesystem::path mesh;
  int vertices = RemeshOptions{}.target_vertices;
  double scale = 1.0;
  std::vector<double> markers = LabelOptions{}.marker_fractions;
  std::filesystem::path out;
  bool force = false;
};

void print(const char* fmt, auto... args) {
  std::printf(fmt, args...);
  std::fflush(stdout);  // progress lines should appear while the slow steps run
}

void run_template(const TemplateArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  TemplateOptions options;
  options.remesh.target_vertices = args.vertices;
  options.labels.marker_fractions = args.markers;
  options.progress = [](const std::string& line) { print("%s\n", line.c_str()); };
  options.warning = [](const std::string& w) { std::fprintf(stderr, "stickbend: warning: %s\n", w.c_str()); };
  // Option mistakes should not wait for the sweep or an import.
  validate(options.remesh);
  validate(options.labels);
  check_product_directory(args.out, template_product(), args.force);

  TriangleMesh input;
  if (args.procedural) {
    const StickParams params = args.params.empty() ? StickParams{} : read_stick_params(args.params);
    input = make_procedural_stick(params);
    print("procedural stick: %zu vertices, %zu triangles in %.2f s\n", input.vertices.size(), input.triangles.size(),
          elapsed());
  } else {
    if (!(args.scale > 0) || !std::isfinite(args.scale))
      throw TemplateError("--scale must be a positive finite number (0.001 for a mesh in millimetres)");
    input = read_triangle_mesh(args.mesh);
    for (Vec3& p : input.vertices) p *= args.scale;
    print("read %s: %zu vertices, %zu triangles\n", args.mesh.string().c_str(), input.vertices.size(),
          input.triangles.size());
  }
  const TemplateBuild build = build_template(input, options);
  save_template(args.out, build.stick, args.force);
  print("template %s: %zu vertices, %zu triangles, %zu tets (%.2f s in all)\n", args.out.string().c_str(),
        build.stick.surface.vertices.size(), build.stick.surface.triangles.size(), build.stick.volume.tets.size(),
        elapsed());
}

void run_check(const std::filesystem::path& dir) {
  const StickTemplate stick = load_template(dir);  // names every problem of one that fails
  print("template %s: %zu vertices, %zu tets\n", dir.string().c_str(), stick.surface.vertices.size(),
        stick.volume.tets.size());
  print("ok: tet vertices equal surface vertices, all tets have positive volume, labels valid\n");
}

}  // namespace

void add_template_command(CLI::App& app) {
  auto args = std::make_shared<TemplateArgs>();
  CLI::App* cmd = app.add_subcommand("template", "Build a stick template: remeshed surface, tets and labels");
  auto* procedural = cmd->add_flag("--procedural", args->procedural, "Sweep a procedural stick");
  cmd->add_option("--params", args->params, "Procedural stick parameters (JSON, meters and degrees)")
      ->needs(procedural)
      ->check(CLI::ExistingFile);
  auto* mesh = cmd->add_option("--mesh", args->mesh, "Closed stick surface to import (.obj, .ply, .stl)")
                   ->check(CLI::ExistingFile);
  procedural->excludes(mesh);
  cmd->add_option("--vertices", args->vertices, "Target vertex count of the remeshed surface")->capture_default_str();
  cmd->add_option("--scale", args->scale, "Factor from the mesh's units to meters (0.001 for mm)")
      ->needs(mesh)
      ->capture_default_str();
  cmd->add_option("--markers", args->markers,
                  "Marker frame positions A, B, C as fractions of the shaft from the butt (0.25 0.55 0.85 or 0.25,0.55,0.85)")
      ->expected(1, 26)
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Template directory to write: new, empty, or a template (replaced)")->required();
  cmd->add_flag("--force", args->force, "write into an --out that holds other files, replacing only a template's files");
  cmd->callback([args] {
    if (!args->procedural && args->mesh.empty()) throw CLI::RequiredError("template needs --procedural or --mesh FILE");
    run_template(*args);
  });

  auto dir = std::make_shared<std::filesystem::path>();
  CLI::App* check = app.add_subcommand("check-template", "Check a template bundle: tets on the surface vertices, positive volumes, labels");
  check->add_option("dir", *dir, "Template directory")->required()->check(CLI::ExistingDirectory);
  check->callback([dir] { run_check(*dir); });
}

}  // namespace sb
