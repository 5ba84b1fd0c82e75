// `stickbend devices`: the Vulkan devices the GPU stages can run on.
#pragma once

#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace sb {

// Adds the `devices` subcommand to `app`. `device_filter` is the string the program's --device
// option fills; it is read when the command runs, so it must outlive app.parse().
void add_devices_command(CLI::App& app, const std::string& device_filter);

// Writes the device list (marking the one `name_filter`, else STICKBEND_DEVICE, selects), or
// says why there is none. Returns false when no device is usable.
bool print_devices(std::ostream& out, const std::string& name_filter = "");

}  // namespace sb
