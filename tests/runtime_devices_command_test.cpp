// `stickbend devices`: the listing, and a clear message where no device qualifies.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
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

// Issue 14.9: the loader answers a malformed driver manifest with VK_ERROR_OUT_OF_HOST_MEMORY;
// the message says where to look. (ctest runs each test in a process of its own.)
TEST(RuntimeDevicesCommand, AMalformedDriverManifestIsNamed) {
  const std::string manifest = std::string(STICKBEND_TEST_TMP) + "/malformed_icd.json";
  std::filesystem::create_directories(STICKBEND_TEST_TMP);
  std::ofstream(manifest) << "{\"file_format_version\": \"1.0.0\", \"ICD\": {\"library_path\": ";
  setenv("VK_ICD_FILENAMES", manifest.c_str(), 1);
  std::ostringstream out;
  EXPECT_FALSE(print_devices(out));
  EXPECT_NE(out.str().find("malformed driver manifest"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find(manifest), std::string::npos) << out.str();
  try {
    gpu::Context::create();
    ADD_FAILURE() << "a Context without a driver";
  } catch (const gpu::NoDeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("malformed driver manifest"), std::string::npos) << e.what();
  }
  unsetenv("VK_ICD_FILENAMES");
}

}  // namespace
}  // namespace sb
