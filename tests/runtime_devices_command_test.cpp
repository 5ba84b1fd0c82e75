// `stickbend devices`: the listing, and a clear message where no device qualifies.
#include <gtest/gtest.h>

#include <sstream>

#include "app/devices_command.h"
#include "runtime/context.h"

namespace sb {
namespace {

TEST(RuntimeDevicesCommand, ListsEveryDeviceAndMarksTheSelectedOne) {
  const auto devices = gpu::list_devices();
  std::ostringstream out;
  const bool found = print_devices(out);
  if (devices.empty()) {
    EXPECT_FALSE(found);
    EXPECT_NE(out.str().find("mesa-vulkan-drivers"), std::string::npos) << out.str();
    return;
  }
  for (const auto& d : devices) EXPECT_NE(out.str().find(d.name), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("subgroup size"), std::string::npos);
  if (found) {
    EXPECT_NE(out.str().find("\n* "), std::string::npos) << "marks the selected device:\n" << out.str();
  }
}

TEST(RuntimeDevicesCommand, SaysWhenNoDeviceMatches) {
  std::ostringstream out;
  EXPECT_FALSE(print_devices(out, "no-such-gpu-42"));
  EXPECT_NE(out.str().find("no-such-gpu-42"), std::string::npos) << out.str();
}

}  // namespace
}  // namespace sb
