#include "app/devices_command.h"

#include <CLI/CLI.hpp>

#include <iostream>
#include <optional>

#include "runtime/context.h"

namespace sb {

bool print_devices(std::ostream& out, const std::string& name_filter) {
  std::string why_empty;
  const std::vector<gpu::DeviceInfo> devices = gpu::list_devices(&why_empty);
  const std::string filter = gpu::effective_name_filter(name_filter);
  std::optional<std::size_t> selected;
  std::string why_none;
  try {
    selected = gpu::select_device(devices, filter);
  } catch (const gpu::NoDeviceError& e) {
    why_none = e.what();
  }
  if (!devices.empty()) {
    out << "Vulkan devices (* = used; choose with --device NAME or STICKBEND_DEVICE):\n";
  }
  for (std::size_t i = 0; i < devices.size(); ++i) {
    const gpu::DeviceInfo& d = devices[i];
    out << (selected == i ? "* " : "  ") << i << ": " << d.name << "\n"
        << "     type " << d.type << ", Vulkan " << d.api_version << (d.usable ? "" : " (unusable: needs Vulkan 1.1 and a compute queue)")
        << ", subgroup size " << d.subgroup_size << "\n"
        << "     max workgroups " << d.max_workgroup_count[0] << " x " << d.max_workgroup_count[1] << " x "
        << d.max_workgroup_count[2] << ", max workgroup size " << d.max_workgroup_size[0] << " ("
        << d.max_workgroup_invocations << " invocations), shared memory " << d.max_shared_memory_bytes / 1024 << " KiB\n"
        << "     timestamps ";
    if (d.timestamps) {
      out << "yes, period " << d.timestamp_period_ns << " ns\n";
    } else {
      out << "no\n";
    }
  }
  if (!selected) out << (devices.empty() && !why_empty.empty() ? why_empty : why_none) << "\n";
  return selected.has_value();
}

void add_devices_command(CLI::App& app, const std::string& device_filter) {
  CLI::App* devices = app.add_subcommand("devices", "List the Vulkan devices the GPU stages can use");
  devices->callback([&device_filter] {
    if (!print_devices(std::cout, device_filter)) throw CLI::RuntimeError(1);
  });
}

}  // namespace sb
