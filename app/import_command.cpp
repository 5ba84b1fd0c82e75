#include "app/import_command.h"

#include "app/shot_labels.h"
#include "capture/import.h"

#include <cstdio>
#include <memory>

namespace sb::app {

namespace {

struct ImportCommandOptions {
  ImportOptions import;
  std::string pixel_format = "auto";
  std::string out;
};

}  // namespace

void add_import_command(CLI::App& app) {
  auto o = std::make_shared<ImportCommandOptions>();
  CLI::App* cmd = app.add_subcommand("import", "Import two videos or two image sequences as a shot");
  cmd->add_option("--left", o->import.left, "camera 0: a video file, or a quoted image pattern 'DIR/left*.png'")
      ->required();
  cmd->add_option("--right", o->import.right, "camera 1: a video file or an image pattern")->required();
  cmd->add_option("--calibration", o->import.calibration, "stereo calibration (stickbend calibrate's output)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--fps", o->import.fps, "frame rate (default: the left video's; 275 for images)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--pixel-format", o->pixel_format, "auto, mono8 or rgb8")
      ->check(CLI::IsMember({"auto", "mono8", "rgb8"}))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "shot directory to write: new, empty, or a shot (replaced)")->required();
  add_label_option(cmd, o->import.labels);
  cmd->add_flag("--force", o->import.force, "write into an --out that holds other files, replacing only a shot's files");
  cmd->callback([o] {
    if (o->pixel_format != "auto") {
      o->import.pixel_format = o->pixel_format == "mono8" ? PixelFormat::mono8 : PixelFormat::rgb8;
    }
    o->import.progress = [](int done) {
      if (done % 100 == 0) std::fprintf(stderr, "\rimport: %d frame pairs", done);
    };
    const ImportReport r = import_shot(o->import, o->out);
    std::fprintf(stderr, "\r");
    for (const std::string& w : r.warnings) std::fprintf(stderr, "stickbend: warning: %s\n", w.c_str());
    std::printf("wrote %s: %d frame pairs %dx%d %s at %.3f fps\n", r.shot_dir.c_str(), r.frames, r.width, r.height,
                r.pixel_format == PixelFormat::mono8 ? "mono8" : "rgb8", r.fps);
  });
}

}  // namespace sb::app
