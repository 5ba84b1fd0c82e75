// stickbend: one program, one subcommand per job. Each subcommand registers itself here.
#include "app/batch_command.h"
#include "app/bench_command.h"
#include "app/calibrate_command.h"
#include "app/compare_command.h"
#include "app/capture_command.h"
#include "app/demo_command.h"
#include "app/devices_command.h"
#include "app/eval_command.h"
#include "app/import_command.h"
#include "app/live_command.h"
#include "app/process_command.h"
#include "app/summary_command.h"
#include "app/synth_command.h"
#include "app/template_command.h"
#include "viewer/commands.h"

#include <CLI/CLI.hpp>

#include <cctype>
#include <csignal>
#include <exception>
#include <iostream>
#include <sstream>
#include <string>

namespace {

// CLI11 quotes an offending value whole: a 300-digit number would fill the screen.
std::string shorten_long_numbers(const std::string& message) {
  constexpr std::size_t kLongest = 20;
  std::string out;
  for (std::size_t i = 0; i < message.size();) {
    std::size_t j = i;
    while (j < message.size() && std::isdigit(static_cast<unsigned char>(message[j]))) ++j;
    if (j - i > kLongest) {
      out += message.substr(i, 6) + "... (a " + std::to_string(j - i) + "-digit number)";
      i = j;
    } else if (j > i) {
      out += message.substr(i, j - i);
      i = j;
    } else {
      out += message[i++];
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  // capture and live take SIGUSR1 as a trigger once they are ready; a script's signal sent
  // earlier (while the cameras open) is ignored rather than fatal.
  std::signal(SIGUSR1, SIG_IGN);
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
  sb::app::add_summary_command(app);
  sb::app::add_batch_command(app, device);
  sb::app::add_demo_command(app, device);
  sb::add_devices_command(app, device);
  sb::app::add_calibrate_command(app);
  sb::app::add_import_command(app);
  sb::app::add_cameras_command(app);
  sb::app::add_capture_command(app);
  sb::app::add_live_command(app, device);
  sb::app::add_capture_bench_command(app);
  sb::viewer::add_viewer_commands(app, device);
  sb::app::add_bench_command(app, device);
  sb::app::add_compare_command(app, device);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::ostringstream err;
    const int code = app.exit(e, std::cout, err);
    std::cerr << shorten_long_numbers(err.str());
    return code;
  } catch (const std::exception& e) {
    std::cerr << "stickbend: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
