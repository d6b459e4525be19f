//===- spectrum.h - colour and spectra in scene files and kernels -*- C++ -*-===//
//
// Scene files give colours as <rgb> and as <spectrum> (a constant, or
// wavelength:value pairs). The renderer transports light in linear sRGB
// today; spectra are converted on the host exactly as Mitsuba 3's RGB
// variants convert them (properties.cpp there): reflectance-like spectra are
// integrated against the CIE 1931 matching functions under D65 and clamped
// to [0, 1]; emission spectra without D65 and unclamped; a constant emission
// spectrum becomes value * xyz_to_srgb(1, 1, 1).
//
// In kernels, SampledWavelengths is what a path carries besides its
// throughput: nothing in RGB mode. Textures and BSDFs take it so that the
// spectral mode (hero wavelengths) changes what it holds, not the plugin
// interfaces.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/scene_node.h"

#include <luisa/core/basic_types.h>

namespace luisa::render {

enum class SpectrumUsage {
  /// Reflectance, transmittance and other albedos: bounded by 1.
  ALBEDO,
  /// Parameters without bounds (IORs, absorption coefficients).
  UNBOUNDED,
  /// Radiance and intensity of emitters.
  EMISSION,
};

/// CIE 1931 XYZ of a tabulated spectrum (piecewise linear between its
/// points, zero outside), with or without the D65 illuminant, normalized as
/// Mitsuba normalizes (Y of the constant-1 spectrum under D65 is 1).
[[nodiscard]] double3 spectrum_to_xyz(const SpectrumValue &spectrum, bool d65);
[[nodiscard]] double3 xyz_to_linear_srgb(double3 xyz) noexcept;
[[nodiscard]] double3 linear_srgb_to_xyz(double3 rgb) noexcept;
/// The linear sRGB colour of a scene-file colour or spectrum for `usage`.
[[nodiscard]] double3 to_linear_srgb(const PropertyValue &value, SpectrumUsage usage);
/// Mitsuba's luminance of a linear sRGB colour (the Y of XYZ).
[[nodiscard]] double luminance(double3 rgb) noexcept;

} // namespace luisa::render

namespace luisa::render::device {

/// The wavelengths a path carries (none: RGB mode).
class SampledWavelengths {
public:
  [[nodiscard]] static constexpr bool spectral() noexcept { return false; }
};

} // namespace luisa::render::device
