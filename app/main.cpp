// stickbend: one program, one subcommand per job. Each subcommand registers itself here.
#include "app/bench_command.h"
#include "app/calibrate_command.h"
#include "app/compare_command.h"
#include "app/capture_command.h"
#include "app/demo_command.h"
#include "app/devices_command.h"
#include "app/eval_command.h"
#include "app/import_command.h"
#include "app/process_command.h"
#include "app/synth_command.h"
#include "app/template_command.h"
#include "viewer/commands.h"

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
  CLI::App app{
      "stickbend: 3D shape of a bending hockey stick from two synchronized high-speed cameras.\n"
      "Run 'stickbend <command> --help' for the options of a command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "stickbend 0.1.0");
  std::string device;
  app.add_option("--device", device, "Vulkan device to use: a substring of its name (also STICKBEND_DEVICE)");

  sb::add_template_command(app);
  sb::app::add_synth_command(app);
  sb::app::add_process_command(app, device);
  sb::app::add_eval_command(app);
  sb::app::add_demo_command(app, device);
  sb::add_devices_command(app, device);
  sb::app::add_calibrate_command(app);
  sb::app::add_import_command(app);
  sb::app::add_cameras_command(app);
  sb::app::add_capture_command(app);
  sb::app::add_capture_bench_command(app);
  sb::viewer::add_viewer_commands(app, device);
  sb::app::add_bench_command(app, device);
  sb::app::add_compare_command(app, device);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "stickbend: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
