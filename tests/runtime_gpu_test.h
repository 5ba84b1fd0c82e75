// Fixture for every GPU test: a Context with validation on, a skip (with the reason) when the
// machine has no Vulkan device (a failure under STICKBEND_REQUIRE_GPU=1), a failure when
// validation was asked for but the layer is missing, and a failure on any validation error,
// including those reported while the Context is destroyed (leaks).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "runtime/context.h"

namespace sb::gpu::testing {

// What every GPU test does without a Vulkan device: skips, or fails where STICKBEND_REQUIRE_GPU=1
// (.ci/run sets it: lavapipe is always installed there, so a missing device is a broken machine,
// and GPU tests must not pass there by skipping). The caller returns right after:
// `return skip_or_fail_without_gpu(why);`.
inline void skip_or_fail_without_gpu(const std::string& reason) {
  const char* required = std::getenv("STICKBEND_REQUIRE_GPU");
  if (required && std::string_view(required) == "1") {
    GTEST_FAIL() << reason << " (STICKBEND_REQUIRE_GPU=1: a GPU test must not skip)";
  }
  GTEST_SKIP() << reason;
}

class GpuTest : public ::testing::Test {
 protected:
  // Options of the context SetUp creates; validation is forced on.
  virtual DeviceOptions options() const { return {}; }

  void SetUp() override {
    DeviceOptions o = options();
    o.validation = true;
    try {
      context_ = Context::create(o);
    } catch (const NoDeviceError& e) {
      return skip_or_fail_without_gpu(std::string("no Vulkan device: ") + e.what());
    }
    log_ = context_->validation_log();
  }

  void TearDown() override {
    context_.reset();
    if (!log_) return;
    const std::size_t errors = log_->error_count();
    if (expect_validation_errors_) {
      EXPECT_GT(errors, 0u) << "the test expected validation errors, the layer reported none";
      return;
    }
    std::string text;
    for (const std::string& m : log_->messages()) text += m + "\n";
    EXPECT_EQ(errors, 0u) << "Vulkan validation messages:\n" << text;
  }

  Context& context() { return *context_; }
  // For a test that provokes an error on purpose: TearDown then requires at least one.
  void expect_validation_errors() { expect_validation_errors_ = true; }

 private:
  std::unique_ptr<Context> context_;
  std::shared_ptr<const ValidationLog> log_;
  bool expect_validation_errors_ = false;
};

// GpuTest run once per transfer path: direct mapping (where the device has it) and staging.
class GpuTransferTest : public GpuTest, public ::testing::WithParamInterface<bool> {
 protected:
  DeviceOptions options() const override {
    DeviceOptions o;
    o.force_staging = GetParam();
    o.force_flush = true;
    return o;
  }
};

inline std::string transfer_name(const ::testing::TestParamInfo<bool>& info) {
  return info.param ? "staging" : "mapped";
}

}  // namespace sb::gpu::testing
