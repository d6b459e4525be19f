//===- image_io.h - writing rendered images ---------------------*- C++ -*-===//
//
// Images are row-major from the top, linear RGB in float4 (w ignored).
// EXR keeps the floats (OpenEXR, 32-bit float channels R, G, B); PNG is
// tone-mapped: clamped to [0, 1] and encoded with the sRGB transfer
// function (stb_image_write). Failures throw std::runtime_error naming the
// file.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/core/basic_types.h>

#include <filesystem>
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

/// The sRGB transfer function of a linear value in [0, 1].
float srgb_encode(float linear) noexcept;

} // namespace luisa::render
