//===- image_io.h - reading and writing images ------------------*- C++ -*-===//
//
// Images are row-major from the top, linear RGB in float4 (w ignored), or
// named float channels (ImageData, what renders with AOVs write).
// EXR keeps the floats (OpenEXR, 32-bit float channels R, G, B); PNG is
// tone-mapped: clamped to [0, 1] and encoded with the sRGB transfer
// function (stb_image_write). Failures throw std::runtime_error naming the
// file.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/core/basic_types.h>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace luisa::render {

void save_exr(const std::filesystem::path &path, uint2 resolution,
              const std::vector<float4> &pixels);
void save_png(const std::filesystem::path &path, uint2 resolution,
              const std::vector<float4> &pixels);
/// Picks the format from the extension (.exr or .png).
void save_image(const std::filesystem::path &path, uint2 resolution,
                const std::vector<float4> &pixels);
/// Reads an EXR written by save_exr (or any RGB EXR) back; for tests.
std::vector<float4> load_exr(const std::filesystem::path &path, uint2 &resolution);

/// An image of named float channels, interleaved per pixel, row-major from
/// the top.
struct ImageData {
  uint2 size{0u, 0u};
  std::vector<std::string> channels;
  std::vector<float> pixels;
  /// Whether the values are sRGB-encoded (8- and 16-bit PNG, JPEG, ...):
  /// texture lookups decode them unless asked not to.
  bool srgb = false;
  [[nodiscard]] size_t channel_count() const noexcept { return channels.size(); }
  /// The index of a channel, or -1.
  [[nodiscard]] int channel(std::string_view name) const noexcept;
};

/// Any format OpenImageIO reads (EXR, HDR, PNG, JPEG, BMP, TGA, TIFF, ...),
/// every channel as float under the file's channel names; 8- and 16-bit
/// values scaled to [0, 1] and marked sRGB unless the file says linear.
/// Throws std::runtime_error naming the file.
[[nodiscard]] ImageData load_image(const std::filesystem::path &path);
/// Writes every channel as 32-bit float (the EXR of a render with AOVs).
void save_exr(const std::filesystem::path &path, const ImageData &image);

/// The sRGB transfer function of a linear value in [0, 1].
float srgb_encode(float linear) noexcept;

} // namespace luisa::render
