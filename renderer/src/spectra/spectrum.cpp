//===- spectrum.cpp - colour and spectra in scene files -------------------===//

#include "luisa/render/base/spectrum.h"

#include <algorithm>
#include <cmath>

namespace luisa::render {

namespace {

#include "cie_tables.inc"

/// Linear interpolation in a 5 nm table, zero outside it.
double tabulated(const double (&table)[cie_samples], double wavelength) {
  double x = (wavelength - cie_min_wavelength) / 5.0;
  if (x < 0.0 || x > cie_samples - 1)
    return 0.0;
  int i = std::min(static_cast<int>(x), cie_samples - 2);
  double t = x - i;
  return table[i] * (1.0 - t) + table[i + 1] * t;
}

/// The integration of Mitsuba's spectrum_list_to_srgb: 1000 evenly spaced
/// wavelengths over the CIE range; the integrals below normalize by the
/// same rule, so that a constant 1 has Y = 1 (with or without D65).
constexpr int integration_steps = 1000;

template <typename F>
double3 integrate_xyz(F &&value) {
  double3 xyz{0.0, 0.0, 0.0};
  for (int i = 0; i < integration_steps; ++i) {
    double w = cie_min_wavelength +
               (cie_max_wavelength - cie_min_wavelength) * i / (integration_steps - 1);
    double v = value(w);
    xyz.x += tabulated(cie_x, w) * v;
    xyz.y += tabulated(cie_y, w) * v;
    xyz.z += tabulated(cie_z, w) * v;
  }
  return xyz;
}

double y_of_constant(bool d65) {
  static const double plain = integrate_xyz([](double) { return 1.0; }).y;
  static const double lit = integrate_xyz([](double w) { return tabulated(cie_d65, w); }).y;
  return d65 ? lit : plain;
}

} // namespace

double3 spectrum_to_xyz(const SpectrumValue &spectrum, bool d65) {
  if (spectrum.is_uniform()) {
    double v = spectrum.values.empty() ? 0.0 : spectrum.values[0];
    double3 xyz = integrate_xyz([&](double lambda) {
      return d65 ? v * tabulated(cie_d65, lambda) : v;
    });
    double norm = 1.0 / y_of_constant(d65);
    return xyz * double3{norm, norm, norm};
  }
  const std::vector<double> &w = spectrum.wavelengths;
  const std::vector<double> &v = spectrum.values;
  double3 xyz = integrate_xyz([&](double lambda) {
    if (lambda < w.front() || lambda > w.back())
      return 0.0;
    size_t i = std::upper_bound(w.begin(), w.end(), lambda) - w.begin();
    i = std::clamp<size_t>(i, 1, w.size() - 1) - 1;
    double t = (lambda - w[i]) / (w[i + 1] - w[i]);
    double value = v[i] * (1.0 - t) + v[i + 1] * t;
    return d65 ? value * tabulated(cie_d65, lambda) : value;
  });
  double norm = 1.0 / y_of_constant(d65);
  return xyz * double3{norm, norm, norm};
}

double3 xyz_to_linear_srgb(double3 xyz) noexcept {
  return {3.240479 * xyz.x - 1.537150 * xyz.y - 0.498535 * xyz.z,
          -0.969256 * xyz.x + 1.875991 * xyz.y + 0.041556 * xyz.z,
          0.055648 * xyz.x - 0.204043 * xyz.y + 1.057311 * xyz.z};
}

double3 linear_srgb_to_xyz(double3 rgb) noexcept {
  return {0.412453 * rgb.x + 0.357580 * rgb.y + 0.180423 * rgb.z,
          0.212671 * rgb.x + 0.715160 * rgb.y + 0.072169 * rgb.z,
          0.019334 * rgb.x + 0.119193 * rgb.y + 0.950227 * rgb.z};
}

double luminance(double3 rgb) noexcept {
  return 0.212671 * rgb.x + 0.715160 * rgb.y + 0.072169 * rgb.z;
}

double3 to_linear_srgb(const PropertyValue &value, SpectrumUsage usage) {
  bool emission = usage == SpectrumUsage::EMISSION;
  if (const double *f = std::get_if<double>(&value))
    return {*f, *f, *f};
  if (const int64_t *i = std::get_if<int64_t>(&value)) {
    double d = static_cast<double>(*i);
    return {d, d, d};
  }
  if (const RgbValue *rgb = std::get_if<RgbValue>(&value))
    return rgb->value;
  const SpectrumValue &spectrum = std::get<SpectrumValue>(value);
  if (spectrum.is_uniform()) {
    double v = spectrum.values.empty() ? 0.0 : spectrum.values[0];
    // A constant emission spectrum is not white in sRGB (whose white point
    // is D65); Mitsuba gives it the colour of XYZ (1, 1, 1) so that its RGB
    // and spectral variants agree.
    if (emission)
      return xyz_to_linear_srgb({v, v, v});
    return {v, v, v};
  }
  double3 rgb = xyz_to_linear_srgb(spectrum_to_xyz(spectrum, /*d65=*/!emission));
  for (int i = 0; i < 3; ++i) {
    rgb[i] = std::max(rgb[i], 0.0);
    if (usage == SpectrumUsage::ALBEDO)
      rgb[i] = std::min(rgb[i], 1.0);
  }
  return rgb;
}

} // namespace luisa::render
