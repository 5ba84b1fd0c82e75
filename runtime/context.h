// A small Vulkan compute runtime: device selection and the device that buffers, pipelines and
// batches belong to. No Vulkan type appears in these headers (pimpl), so stage code and the app
// compile without vulkan.hpp and run without a Vulkan loader until a Context is created.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace sb::gpu {

struct DeviceOptions {
  // Substring of the device name. Empty: STICKBEND_DEVICE, else the first of discrete >
  // integrated > virtual > cpu.
  std::string name_filter;
  // Khronos validation (with synchronization validation) and a messenger that counts errors.
  // Also on when STICKBEND_VALIDATION=1.
  bool validation = false;
  // Copy through staging buffers even where device memory is host-visible: lavapipe has one
  // memory type, and only this makes its tests run the staging path.
  bool force_staging = false;
  // Flush and invalidate mapped ranges even on coherent memory, so validation checks their
  // alignment on lavapipe (whose memory is coherent and would hide a missing flush).
  bool force_flush = false;
};

struct DeviceInfo {
  std::string name;
  std::string type;         // "discrete", "integrated", "virtual", "cpu" or "other"
  std::string api_version;  // "major.minor.patch"
  bool usable = false;      // Vulkan >= 1.1 and a compute queue
  std::uint32_t subgroup_size = 0;
  std::array<std::uint32_t, 3> max_workgroup_count{};
  std::array<std::uint32_t, 3> max_workgroup_size{};
  std::uint32_t max_workgroup_invocations = 0;
  std::uint32_t max_shared_memory_bytes = 0;
  std::uint32_t max_push_constant_bytes = 0;
  std::uint64_t max_storage_buffer_bytes = 0;
  bool timestamps = false;  // the compute queue has timestampValidBits > 0
  double timestamp_period_ns = 0.0;
  bool shader_float64 = false;  // doubles in shaders (enabled on the device where offered)
};

// What a Context has done since it was created. A frame's or a stage's share is the difference
// of two readings: `after - before`.
struct GpuCounters {
  std::uint64_t submissions = 0;  // queue submissions
  std::uint64_t waits = 0;        // host waits on a fence
  std::uint64_t dispatches = 0;
  std::uint64_t bytes_up = 0;     // host -> device
  std::uint64_t bytes_down = 0;   // device -> host
  double wait_ms = 0;             // host time blocked in those waits
  double gpu_ms = 0;              // dispatch time from timestamps (0 where the queue has none)
  std::uint64_t memory_allocations = 0;  // vkAllocateMemory calls: a block of many buffers each
};
GpuCounters operator-(const GpuCounters& after, const GpuCounters& before);

// No usable Vulkan device: no loader, no driver, or none matching the name filter. The message
// lists what was seen and what to install; the CPU backend keeps working.
class NoDeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Every physical device the loader reports; empty when there is no loader or driver, and then
// `why` (where given) says what the loader reported.
std::vector<DeviceInfo> list_devices(std::string* why = nullptr);

// Index of the device Context::create picks among `devices` for `name_filter` (a
// case-insensitive substring; empty: by type). Throws NoDeviceError when none qualifies.
std::size_t select_device(const std::vector<DeviceInfo>& devices, const std::string& name_filter);

// The filter Context::create applies: `name_filter`, else STICKBEND_DEVICE, else empty.
std::string effective_name_filter(const std::string& name_filter);

// Validation messages of one Context; shared so that a test can still read it after the Context
// is gone (leaks are reported while the device is destroyed).
class ValidationLog {
 public:
  void add(bool is_error, std::string message);
  std::size_t error_count() const;
  std::vector<std::string> messages() const;  // errors and warnings, in order

 private:
  mutable std::mutex mutex_;
  std::size_t errors_ = 0;
  std::vector<std::string> messages_;
};

// Owns the instance, device and queue. Buffers, pipelines and batches keep a reference to it and
// must be destroyed first. Not thread-safe: one thread records and submits.
class Context {
 public:
  // Throws NoDeviceError, or std::runtime_error when validation was asked for but the layer is
  // missing (install vulkan-validationlayers).
  static std::unique_ptr<Context> create(const DeviceOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceInfo& device() const;
  const std::string& device_name() const { return device().name; }
  const DeviceOptions& options() const;  // as applied, environment included
  std::size_t validation_error_count() const;
  std::vector<std::string> validation_messages() const;
  std::shared_ptr<const ValidationLog> validation_log() const;
  GpuCounters counters() const;

  struct Impl;  // defined in runtime/vulkan_impl.h, for the runtime's own .cpp files
  Impl& impl() { return *impl_; }

 private:
  explicit Context(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sb::gpu
