#include "viewer/offscreen.h"

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstring>
#include <iomanip>
#include <sstream>

#include "viewer/vulkan_device.h"

namespace sb::viewer {

struct OffscreenRenderer::Impl {
  std::unique_ptr<GraphicsDevice> gpu;
  vk::Format depth_format = vk::Format::eUndefined;
  vk::raii::RenderPass render_pass = nullptr;
  std::unique_ptr<SceneDrawers> drawers;
  // Recreated when the size changes.
  vk::Extent2D extent{0, 0};
  Image colour;
  Image depth;
  vk::raii::Framebuffer framebuffer = nullptr;
  HostBuffer readback;

  void resize(vk::Extent2D size) {
    if (size == extent) return;
    framebuffer = nullptr;
    colour = Image(*gpu, size, vk::Format::eR8G8B8A8Unorm,
                   vk::ImageUsageFlagBits::eColorAttachment | vk::ImageUsageFlagBits::eTransferSrc,
                   vk::ImageAspectFlagBits::eColor);
    depth = Image(*gpu, size, depth_format, vk::ImageUsageFlagBits::eDepthStencilAttachment,
                  vk::ImageAspectFlagBits::eDepth);
    const std::array views = {*colour.view, *depth.view};
    framebuffer = vk::raii::Framebuffer(gpu->device,
                                        vk::FramebufferCreateInfo({}, *render_pass, views, size.width, size.height, 1));
    readback = HostBuffer(*gpu, vk::DeviceSize{size.width} * size.height * 4, vk::BufferUsageFlagBits::eTransferDst);
    extent = size;
  }
};

OffscreenRenderer::OffscreenRenderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OffscreenRenderer::~OffscreenRenderer() = default;

std::unique_ptr<OffscreenRenderer> OffscreenRenderer::create(const OffscreenOptions& options) {
  auto impl = std::make_unique<Impl>();
  DeviceSetup setup;
  setup.name_filter = options.device;
  setup.validation = options.validation;
  impl->gpu = GraphicsDevice::create(setup);
  impl->depth_format = impl->gpu->depth_format();
  impl->render_pass = make_render_pass(*impl->gpu, vk::Format::eR8G8B8A8Unorm, impl->depth_format,
                                       vk::ImageLayout::eTransferSrcOptimal);
  impl->drawers = std::make_unique<SceneDrawers>(*impl->gpu, impl->render_pass);
  return std::unique_ptr<OffscreenRenderer>(new OffscreenRenderer(std::move(impl)));
}

cv::Mat OffscreenRenderer::render(const DrawScene& scene, const Camera& camera, int width, int height, RenderStats* stats) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192) {
    throw std::invalid_argument("image size " + std::to_string(width) + "x" + std::to_string(height) +
                                " is outside 16x16 .. 8192x8192");
  }
  const auto start = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  const vk::Extent2D extent(static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height));
  m.resize(extent);
  m.drawers->upload(scene);
  m.gpu->submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    const auto clear = scene_clear_values();
    const vk::Rect2D area({0, 0}, extent);
    cmd.beginRenderPass(vk::RenderPassBeginInfo(*m.render_pass, *m.framebuffer, area, clear), vk::SubpassContents::eInline);
    m.drawers->draw(cmd, camera, area);
    cmd.endRenderPass();
    const vk::BufferImageCopy region(0, 0, 0, vk::ImageSubresourceLayers(vk::ImageAspectFlagBits::eColor, 0, 0, 1),
                                     {0, 0, 0}, vk::Extent3D(extent, 1));
    cmd.copyImageToBuffer(*m.colour.image, vk::ImageLayout::eTransferSrcOptimal, *m.readback.buffer, region);
    const vk::BufferMemoryBarrier to_host(vk::AccessFlagBits::eTransferWrite, vk::AccessFlagBits::eHostRead,
                                          VK_QUEUE_FAMILY_IGNORED, VK_QUEUE_FAMILY_IGNORED, *m.readback.buffer, 0,
                                          VK_WHOLE_SIZE);
    cmd.pipelineBarrier(vk::PipelineStageFlagBits::eTransfer, vk::PipelineStageFlagBits::eHost, {}, {}, to_host, {});
  });
  const cv::Mat rgba(height, width, CV_8UC4, m.readback.mapped);
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  if (stats) stats->milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return bgr;
}

const std::string& OffscreenRenderer::device_name() const { return impl_->gpu->device_name; }
std::size_t OffscreenRenderer::validation_error_count() const { return impl_->gpu->log->error_count(); }
std::string OffscreenRenderer::validation_messages() const {
  std::string text;
  for (const std::string& line : impl_->gpu->log->messages()) text += line + "\n";
  return text;
}

LegendScale legend_scale(bool strain, double max_deflection_m, double max_strain) {
  if (strain) return {"strain", "mm/m", max_strain * 1000.0};
  return {"deflection", "mm", max_deflection_m * 1000.0};
}

cv::Rect draw_legend(cv::Mat& image, double max_value, const std::string& title, const std::string& unit) {
  const int bar_w = std::max(8, image.cols / 60);
  const int bar_h = image.rows / 2;
  const int margin = std::max(6, image.cols / 80);
  const double font = std::clamp(image.rows / 900.0, 0.35, 1.0);
  int baseline = 0;
  const cv::Size label_size = cv::getTextSize("000.0 " + unit, cv::FONT_HERSHEY_SIMPLEX, font, 1, &baseline);
  const cv::Size title_size = cv::getTextSize(title, cv::FONT_HERSHEY_SIMPLEX, font, 1, &baseline);
  const int box_w = std::max(bar_w + margin + label_size.width, title_size.width) + 2 * margin;
  const cv::Rect box(image.cols - box_w - margin, (image.rows - bar_h) / 2 - title_size.height - 2 * margin, box_w,
                     bar_h + title_size.height + label_size.height + 3 * margin);
  const cv::Rect clipped = box & cv::Rect(0, 0, image.cols, image.rows);
  const cv::Scalar text_colour(230, 230, 230);
  cv::putText(image, title, {box.x + margin, box.y + margin + title_size.height}, cv::FONT_HERSHEY_SIMPLEX, font,
              text_colour, 1, cv::LINE_AA);
  const int bar_x = box.x + margin;
  const int bar_y = box.y + 2 * margin + title_size.height;
  for (int y = 0; y < bar_h; ++y) {
    const auto c = colour_map(1.0 - static_cast<double>(y) / (bar_h - 1));  // maximum at the top
    cv::line(image, {bar_x, bar_y + y}, {bar_x + bar_w - 1, bar_y + y}, cv::Scalar(c[2] * 255, c[1] * 255, c[0] * 255));
  }
  // Two decimals below 10 units (strain in mm/m, small deflections), one above.
  const int decimals = max_value < 10 ? 2 : 1;
  const auto label = [&](double value, int y) {
    std::ostringstream text;
    text << std::fixed << std::setprecision(decimals) << value << " " << unit;
    cv::putText(image, text.str(), {bar_x + bar_w + margin, y + label_size.height / 2}, cv::FONT_HERSHEY_SIMPLEX, font,
                text_colour, 1, cv::LINE_AA);
  };
  label(max_value, bar_y);
  label(max_value / 2, bar_y + bar_h / 2);
  label(0, bar_y + bar_h - 1);
  return clipped;
}

}  // namespace sb::viewer
