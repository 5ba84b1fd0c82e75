// A Vulkan layer that counts what reaches the driver: queue submissions, fence waits, the
// dispatches recorded and device memory allocations. The GPU counter test (tests/gpu_counters_test.cpp) enables it through
// VK_LAYER_PATH and VK_INSTANCE_LAYERS and checks the runtime's own tally against it, so that
// the frame counters in report.json and the bench JSON are not the code grading itself.
// One instance and one device at a time, which is all the test makes.
#include <vulkan/vk_layer.h>
#include <vulkan/vulkan.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

std::atomic<std::uint64_t> submissions{0}, waits{0}, dispatches{0}, allocations{0};

// With STICKBEND_COUNTING_LAYER_REPORT set, the totals go to stderr when the process ends: a
// count for any program, an earlier build's included.
struct ReportAtExit {
  ~ReportAtExit() {
    if (std::getenv("STICKBEND_COUNTING_LAYER_REPORT"))
      std::fprintf(stderr, "queue counting layer: %llu submissions, %llu waits, %llu dispatches, %llu allocations\n",
                   static_cast<unsigned long long>(submissions.load()), static_cast<unsigned long long>(waits.load()),
                   static_cast<unsigned long long>(dispatches.load()), static_cast<unsigned long long>(allocations.load()));
  }
} report_at_exit;

PFN_vkGetInstanceProcAddr next_instance_proc = nullptr;
PFN_vkGetDeviceProcAddr next_device_proc = nullptr;
PFN_vkQueueSubmit next_queue_submit = nullptr;
PFN_vkWaitForFences next_wait_for_fences = nullptr;
PFN_vkCmdDispatch next_cmd_dispatch = nullptr;
PFN_vkCmdDispatchBase next_cmd_dispatch_base = nullptr;
PFN_vkCmdDispatchIndirect next_cmd_dispatch_indirect = nullptr;
PFN_vkAllocateMemory next_allocate_memory = nullptr;

template <class Info>
Info* link_info(const void* next, VkStructureType type) {
  auto* info = static_cast<Info*>(const_cast<void*>(next));
  while (info && !(info->sType == type && info->function == VK_LAYER_LINK_INFO))
    info = static_cast<Info*>(const_cast<void*>(info->pNext));
  return info;
}

VKAPI_ATTR VkResult VKAPI_CALL CreateInstance(const VkInstanceCreateInfo* create, const VkAllocationCallbacks* allocator,
                                              VkInstance* instance) {
  auto* link = link_info<VkLayerInstanceCreateInfo>(create->pNext, VK_STRUCTURE_TYPE_LOADER_INSTANCE_CREATE_INFO);
  if (!link) return VK_ERROR_INITIALIZATION_FAILED;
  next_instance_proc = link->u.pLayerInfo->pfnNextGetInstanceProcAddr;
  link->u.pLayerInfo = link->u.pLayerInfo->pNext;
  const auto create_next = reinterpret_cast<PFN_vkCreateInstance>(next_instance_proc(nullptr, "vkCreateInstance"));
  return create_next(create, allocator, instance);
}

VKAPI_ATTR VkResult VKAPI_CALL CreateDevice(VkPhysicalDevice physical, const VkDeviceCreateInfo* create,
                                            const VkAllocationCallbacks* allocator, VkDevice* device) {
  auto* link = link_info<VkLayerDeviceCreateInfo>(create->pNext, VK_STRUCTURE_TYPE_LOADER_DEVICE_CREATE_INFO);
  if (!link) return VK_ERROR_INITIALIZATION_FAILED;
  const PFN_vkGetInstanceProcAddr instance_proc = link->u.pLayerInfo->pfnNextGetInstanceProcAddr;
  next_device_proc = link->u.pLayerInfo->pfnNextGetDeviceProcAddr;
  link->u.pLayerInfo = link->u.pLayerInfo->pNext;
  const auto create_next = reinterpret_cast<PFN_vkCreateDevice>(instance_proc(nullptr, "vkCreateDevice"));
  const VkResult result = create_next(physical, create, allocator, device);
  if (result != VK_SUCCESS) return result;
  const auto load = [&](const char* name) { return next_device_proc(*device, name); };
  next_queue_submit = reinterpret_cast<PFN_vkQueueSubmit>(load("vkQueueSubmit"));
  next_wait_for_fences = reinterpret_cast<PFN_vkWaitForFences>(load("vkWaitForFences"));
  next_cmd_dispatch = reinterpret_cast<PFN_vkCmdDispatch>(load("vkCmdDispatch"));
  next_cmd_dispatch_base = reinterpret_cast<PFN_vkCmdDispatchBase>(load("vkCmdDispatchBase"));
  next_cmd_dispatch_indirect = reinterpret_cast<PFN_vkCmdDispatchIndirect>(load("vkCmdDispatchIndirect"));
  next_allocate_memory = reinterpret_cast<PFN_vkAllocateMemory>(load("vkAllocateMemory"));
  return result;
}

VKAPI_ATTR VkResult VKAPI_CALL QueueSubmit(VkQueue queue, std::uint32_t count, const VkSubmitInfo* submits,
                                           VkFence fence) {
  submissions += count;
  return next_queue_submit(queue, count, submits, fence);
}

VKAPI_ATTR VkResult VKAPI_CALL WaitForFences(VkDevice device, std::uint32_t count, const VkFence* fences,
                                             VkBool32 wait_all, std::uint64_t timeout) {
  ++waits;
  return next_wait_for_fences(device, count, fences, wait_all, timeout);
}

VKAPI_ATTR void VKAPI_CALL CmdDispatch(VkCommandBuffer cmd, std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  ++dispatches;
  next_cmd_dispatch(cmd, x, y, z);
}

VKAPI_ATTR void VKAPI_CALL CmdDispatchBase(VkCommandBuffer cmd, std::uint32_t bx, std::uint32_t by, std::uint32_t bz,
                                           std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  ++dispatches;
  next_cmd_dispatch_base(cmd, bx, by, bz, x, y, z);
}

VKAPI_ATTR void VKAPI_CALL CmdDispatchIndirect(VkCommandBuffer cmd, VkBuffer buffer, VkDeviceSize offset) {
  ++dispatches;
  next_cmd_dispatch_indirect(cmd, buffer, offset);
}

VKAPI_ATTR VkResult VKAPI_CALL AllocateMemory(VkDevice device, const VkMemoryAllocateInfo* info,
                                              const VkAllocationCallbacks* allocator, VkDeviceMemory* memory) {
  ++allocations;
  return next_allocate_memory(device, info, allocator, memory);
}

PFN_vkVoidFunction intercepted(const char* name) {
  const auto is = [name](const char* n) { return std::strcmp(name, n) == 0; };
  if (is("vkQueueSubmit")) return reinterpret_cast<PFN_vkVoidFunction>(&QueueSubmit);
  if (is("vkWaitForFences")) return reinterpret_cast<PFN_vkVoidFunction>(&WaitForFences);
  if (is("vkCmdDispatch")) return reinterpret_cast<PFN_vkVoidFunction>(&CmdDispatch);
  if (is("vkCmdDispatchBase") || is("vkCmdDispatchBaseKHR")) return reinterpret_cast<PFN_vkVoidFunction>(&CmdDispatchBase);
  if (is("vkCmdDispatchIndirect")) return reinterpret_cast<PFN_vkVoidFunction>(&CmdDispatchIndirect);
  if (is("vkAllocateMemory")) return reinterpret_cast<PFN_vkVoidFunction>(&AllocateMemory);
  return nullptr;
}

}  // namespace

extern "C" {

VKAPI_ATTR PFN_vkVoidFunction VKAPI_CALL stickbend_counting_GetDeviceProcAddr(VkDevice device, const char* name) {
  if (PFN_vkVoidFunction f = intercepted(name)) return f;
  if (std::strcmp(name, "vkGetDeviceProcAddr") == 0)
    return reinterpret_cast<PFN_vkVoidFunction>(&stickbend_counting_GetDeviceProcAddr);
  return next_device_proc ? next_device_proc(device, name) : nullptr;
}

VKAPI_ATTR PFN_vkVoidFunction VKAPI_CALL stickbend_counting_GetInstanceProcAddr(VkInstance instance, const char* name) {
  if (std::strcmp(name, "vkCreateInstance") == 0) return reinterpret_cast<PFN_vkVoidFunction>(&CreateInstance);
  if (std::strcmp(name, "vkCreateDevice") == 0) return reinterpret_cast<PFN_vkVoidFunction>(&CreateDevice);
  if (std::strcmp(name, "vkGetInstanceProcAddr") == 0)
    return reinterpret_cast<PFN_vkVoidFunction>(&stickbend_counting_GetInstanceProcAddr);
  if (std::strcmp(name, "vkGetDeviceProcAddr") == 0)
    return reinterpret_cast<PFN_vkVoidFunction>(&stickbend_counting_GetDeviceProcAddr);
  if (PFN_vkVoidFunction f = intercepted(name)) return f;
  return next_instance_proc ? next_instance_proc(instance, name) : nullptr;
}

// Read by the test through dlsym on the library the loader opened.
void stickbend_counting_layer_counts(std::uint64_t* submitted, std::uint64_t* waited, std::uint64_t* dispatched,
                                     std::uint64_t* allocated) {
  *submitted = submissions.load();
  *waited = waits.load();
  *dispatched = dispatches.load();
  *allocated = allocations.load();
}

}  // extern "C"
