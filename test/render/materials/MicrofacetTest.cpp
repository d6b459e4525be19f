//===- MicrofacetTest.cpp - roughconductor, roughdielectric, roughplastic ===//
//
// The microfacet BSDFs on every backend, through the BSDF harness
// (bsdf_harness.h), and what they assert:
//
// - Mitsuba: evaluate and pdf at 48 direction pairs for each of 16
//   configurations against Mitsuba 3.9.1 (MicrofacetMitsubaReference.inc,
//   from MicrofacetMitsubaReference.py), both transport modes: within 2e-3
//   (GGX) and 1e-2 (Beckmann: Mitsuba's G1 is a rational fit, ours exact),
//   relative to the largest value of the configuration.
// - chi-square of the sampling against the pdf (the harness's, over the
//   sphere) for a grid with the hard cases: roughness 1e-3 and 1, cos
//   theta_i = 1e-4, 0.5 and 1, anisotropy 1:10, sample_visible off, IORs
//   1.5 and 3 from both sides (total internal reflection inside), and
//   IOR 1.0001. Lobes narrower than the harness's cells (alpha 1e-3 at
//   normal incidence, the transmission of IOR 1.0001) get a chi-square in a
//   small window around the lobe instead (local_chi_square below).
// - consistency: a sample's weight is evaluate / pdf and its pdf is pdf().
// - reciprocity f(wi, wo) = f(wo, wi) of every reflection, and for
//   roughdielectric's transmission the adjoint relation f_rad(wi, wo) /
//   |cos_o| = f_imp(wo, wi) / |cos_i|.
// - white furnace: the directional albedo (Monte Carlo, stratified) equals
//   the single-scattering albedo that the host quadrature of microfacet.h
//   integrates (to 4 standard errors plus 1e-3): a conductor with F = 1
//   loses only what single scattering loses (albedo 1 at alpha 1e-3, less
//   at alpha 1: GGX loses 0.07 at normal incidence, 0.4 at grazing), a
//   dielectric's reflection plus transmission (importance transport) is 1
//   at alpha 1e-3 from both sides and below 1 when rough; roughplastic
//   with white base is the coating's rough reflectance plus the base seen
//   through it, below 1. Every albedo is at most 1.
// - robustness: no NaN, Inf or negative value over 10^6 random and
//   degenerate inputs (200 000 on opencl and vulkan), including alpha 0
//   (clamped to 1e-4), 1 and 1:10, IOR 1.0001.
//
// The whole grid runs on cpu; opencl and vulkan run its hard cases
// (runs_on below), a third of the Mitsuba configurations and the furnaces
// at two roughnesses. MICROFACET_LONG=1 runs everything everywhere and
// widens the chi-square grid (more angles and roughnesses, 2^21 samples);
// MICROFACET_BACKENDS=cpu,vulkan restricts the backends.
//
//===----------------------------------------------------------------------===//

#include "materials/bsdf_harness.h"
#include "support/render_support.h"

#include "../../../renderer/src/materials/microfacet.h"

#include <luisa/core/math.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

#include "MicrofacetMitsubaReference.inc"

bool long_run() {
  const char *v = std::getenv("MICROFACET_LONG");
  return v && *v && std::string{v} != "0";
}

std::string backend(Device &device) { return std::string{device.backend_name()}; }

/// devices(), or those MICROFACET_BACKENDS names (comma-separated).
std::vector<Device *> backends() {
  std::vector<Device *> all = devices();
  const char *only = std::getenv("MICROFACET_BACKENDS");
  if (!only || !*only)
    return all;
  std::string list = std::string{","} + only + ",";
  std::vector<Device *> chosen;
  for (Device *d : all)
    if (list.find("," + backend(*d) + ",") != std::string::npos)
      chosen.push_back(d);
  return chosen;
}

size_t per_backend(Device &device, size_t on_cpu, size_t elsewhere) {
  return backend(device) == "cpu" ? on_cpu : elsewhere;
}

/// The whole grid runs on cpu; opencl and vulkan compile the same DSL code
/// and run the hard cases of it (the peaked, grazing, anisotropic,
/// index-matched and both-sided ones), which keeps the tests to minutes
/// (MICROFACET_LONG=1 runs everything everywhere).
bool runs_on(Device &device, const std::string &bsdf_name) {
  static const char *const hard[] = {
      "roughconductor ggx 1e-3",        "roughconductor ggx 0.05 x 0.5",
      "roughconductor beckmann 0.1 x 1 all normals", "roughconductor beckmann 0.01",
      "roughdielectric beckmann 0.1 bk7", "roughdielectric ggx 0.3 eta 3",
      "roughdielectric ggx 0.5 eta 1.0001", "roughplastic ggx 0.3 eta 1.9",
      "roughplastic beckmann 1e-3"};
  if (backend(device) == "cpu" || long_run())
    return true;
  return std::find(std::begin(hard), std::end(hard), bsdf_name) != std::end(hard);
}

/// A scene-file fragment for a rough BSDF.
std::string rough(const std::string &plugin, const std::string &body) {
  return "<bsdf type=\"" + plugin + "\">" + body + "</bsdf>";
}
std::string distribution(const std::string &d) { return "<string name=\"distribution\" value=\"" + d + "\"/>"; }
std::string number(const std::string &name, double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", v);
  return "<float name=\"" + name + "\" value=\"" + text + "\"/>";
}
std::string all_normals() { return "<boolean name=\"sample_visible\" value=\"false\"/>"; }

void report(const std::string &what, Device &device) {
  std::printf("[ measured ] %s on %s\n", what.c_str(), backend(device).c_str());
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// --- a chi-square test in a small window -------------------------------------

// --- the grids ------------------------------------------------------------------

struct ChiSquareCase {
  BsdfUnderTest bsdf;
  std::vector<float> cosines;
  /// Cosines for local_chi_square: the window's centre is the mirror
  /// direction (reflect) or -wi (transmission), of half-width `radius`;
  /// at grazing incidence (cos < 0.01) it is `grazing`, above the mirror
  /// direction: there the lobe is some alpha wide in elevation but only
  /// about alpha^2 in azimuth. (At alpha 1e-3 and cos 1e-4 that is 1e-6:
  /// float32 directions do not resolve it, nor the half vector, a
  /// difference of unit vectors at 1e-6; consistency and robustness cover
  /// that case, the chi-square tests alpha 0.01 at grazing.)
  std::vector<float> local_cosines = {};
  double radius = 0.0;
  bool local_transmission = false;
  Window grazing = {};
};

const char *const eta_k = R"(<rgb name="eta" value="0.2, 0.4, 1.4"/><rgb name="k" value="3.6, 2.4, 1.8"/>)";

std::vector<ChiSquareCase> conductor_cases() {
  std::vector<ChiSquareCase> cases = {
      {{"roughconductor beckmann 0.1", rough("roughconductor", "")}, {1.f, 0.5f, 1e-4f}},
      {{"roughconductor ggx 0.1 eta/k", rough("roughconductor", distribution("ggx") + number("alpha", 0.1) + eta_k)},
       {1.f, 0.5f, 1e-4f}},
      {{"roughconductor ggx 1", rough("roughconductor", distribution("ggx") + number("alpha", 1.0))},
       {1.f, 0.5f, 1e-4f}},
      {{"roughconductor beckmann 1", rough("roughconductor", distribution("beckmann") + number("alpha", 1.0))},
       {0.5f, 1e-4f}},
      {{"roughconductor ggx 1e-3", rough("roughconductor", distribution("ggx") + number("alpha", 1e-3))},
       {}, {1.f, 0.5f}, 6e-3},
      {{"roughconductor beckmann 1e-3", rough("roughconductor", distribution("beckmann") + number("alpha", 1e-3))},
       {}, {1.f, 0.5f, 0.2f}, 6e-3},
      {{"roughconductor ggx 0.01", rough("roughconductor", distribution("ggx") + number("alpha", 0.01))},
       {}, {1e-4f}, 0.0, false, {-2e-3, 2e-3, -1e-4, 0.06}},
      {{"roughconductor beckmann 0.01", rough("roughconductor", distribution("beckmann") + number("alpha", 0.01))},
       {}, {1e-4f}, 0.0, false, {-1e-3, 1e-3, -1e-4, 0.04}},
      {{"roughconductor ggx 0.05 x 0.5",
        rough("roughconductor", distribution("ggx") + number("alpha_u", 0.05) + number("alpha_v", 0.5))},
       {1.f, 0.5f, 1e-4f}},
      {{"roughconductor beckmann 0.5 x 0.05",
        rough("roughconductor", distribution("beckmann") + number("alpha_u", 0.5) + number("alpha_v", 0.05))},
       {1.f, 0.5f, 1e-4f}},
      {{"roughconductor ggx 0.3 all normals",
        rough("roughconductor", distribution("ggx") + number("alpha", 0.3) + all_normals())},
       {1.f, 0.5f, 1e-4f}},
      {{"roughconductor beckmann 0.1 x 1 all normals",
        rough("roughconductor", distribution("beckmann") + number("alpha_u", 0.1) + number("alpha_v", 1.0) + all_normals())},
       {0.5f, 1e-4f}},
  };
  if (long_run())
    for (double a : {0.01, 0.03, 0.3, 0.6})
      for (const char *d : {"ggx", "beckmann"})
        cases.push_back({{std::string{"roughconductor "} + d + " " + std::to_string(a),
                          rough("roughconductor", distribution(d) + number("alpha", a))},
                         {1.f, 0.9f, 0.5f, 0.2f, 0.05f, 1e-4f}});
  return cases;
}

std::vector<ChiSquareCase> dielectric_cases() {
  std::vector<ChiSquareCase> cases = {
      {{"roughdielectric beckmann 0.1 bk7", rough("roughdielectric", "")}, {1.f, 0.5f, 1e-4f, -1.f, -0.5f, -1e-4f}},
      {{"roughdielectric ggx 0.3 eta 3",
        rough("roughdielectric", distribution("ggx") + number("alpha", 0.3) + number("int_ior", 3.0) + number("ext_ior", 1.0))},
       {0.8f, 0.1f, -0.9f, -0.3f}},
      {{"roughdielectric ggx 1 eta 1.5",
        rough("roughdielectric", distribution("ggx") + number("alpha", 1.0) + number("int_ior", 1.5) + number("ext_ior", 1.0))},
       {1.f, 0.5f, 1e-4f, -0.5f}},
      {{"roughdielectric beckmann 1 eta 1.5",
        rough("roughdielectric", distribution("beckmann") + number("alpha", 1.0) + number("int_ior", 1.5) + number("ext_ior", 1.0))},
       {0.5f, -0.5f}},
      {{"roughdielectric ggx 0.05 x 0.5 eta 1.5",
        rough("roughdielectric", distribution("ggx") + number("alpha_u", 0.05) + number("alpha_v", 0.5) +
                                     number("int_ior", 1.5) + number("ext_ior", 1.0))},
       {0.7f, -0.7f, 1e-4f}},
      {{"roughdielectric beckmann 0.5 x 0.05 all normals",
        rough("roughdielectric", distribution("beckmann") + number("alpha_u", 0.5) + number("alpha_v", 0.05) + all_normals())},
       {0.7f, -0.7f}},
      {{"roughdielectric ggx 0.2 all normals eta 1/1.33",
        rough("roughdielectric", distribution("ggx") + number("alpha", 0.2) + all_normals() +
                                     number("int_ior", 1.0) + number("ext_ior", 1.33))},
       {0.6f, -0.6f}},
      // An index-matched interface: transmission is a lobe of width ~1e-4
      // around -wi (the tangential deviation is (eta - 1) tan theta_m).
      {{"roughdielectric ggx 0.5 eta 1.0001",
        rough("roughdielectric", distribution("ggx") + number("alpha", 0.5) + number("int_ior", 1.0001) + number("ext_ior", 1.0))},
       {}, {0.8f, -0.5f}, 6e-4, true},
  };
  if (long_run())
    for (double a : {0.01, 0.05, 0.3, 0.6})
      for (const char *d : {"ggx", "beckmann"})
        cases.push_back({{std::string{"roughdielectric "} + d + " " + std::to_string(a),
                          rough("roughdielectric", distribution(d) + number("alpha", a))},
                         {1.f, 0.7f, 0.3f, 0.05f, -1.f, -0.8f, -0.66f, -0.3f, -0.05f}});
  return cases;
}

std::vector<ChiSquareCase> plastic_cases() {
  std::vector<ChiSquareCase> cases = {
      {{"roughplastic beckmann 0.1", rough("roughplastic", "")}, {1.f, 0.5f, 1e-4f}},
      {{"roughplastic ggx 0.3 eta 1.9", rough("roughplastic", distribution("ggx") + number("alpha", 0.3) +
                                                                  number("int_ior", 1.9) +
                                                                  "<rgb name=\"diffuse_reflectance\" value=\"0.1, 0.27, 0.36\"/>")},
       {1.f, 0.5f, 1e-4f}},
      {{"roughplastic ggx 1 nonlinear", rough("roughplastic", distribution("ggx") + number("alpha", 1.0) +
                                                                  "<boolean name=\"nonlinear\" value=\"true\"/>")},
       {0.5f, 1e-4f}},
      {{"roughplastic beckmann 0.05 black", rough("roughplastic", number("alpha", 0.05) +
                                                                      "<rgb name=\"diffuse_reflectance\" value=\"0\"/>")},
       {0.5f}},
      {{"roughplastic beckmann 1e-3", rough("roughplastic", number("alpha", 1e-3) + number("int_ior", 3.0))},
       {}, {1.f, 0.5f}, 6e-3},
      {{"roughplastic ggx 0.01", rough("roughplastic", distribution("ggx") + number("alpha", 0.01) + number("int_ior", 3.0))},
       {}, {1e-4f}, 0.0, false, {-2e-3, 2e-3, -1e-4, 0.06}},
      {{"roughplastic ggx 0.2 all normals", rough("roughplastic", distribution("ggx") + number("alpha", 0.2) + all_normals())},
       {1.f, 0.3f}},
  };
  if (long_run())
    for (double a : {0.01, 0.5})
      for (const char *d : {"ggx", "beckmann"})
        cases.push_back({{std::string{"roughplastic "} + d + " " + std::to_string(a),
                          rough("roughplastic", distribution(d) + number("alpha", a))},
                         {1.f, 0.7f, 0.3f, 0.05f, 1e-4f}});
  return cases;
}

int chi_square_count(const std::vector<ChiSquareCase> &cases) {
  size_t n = 0;
  for (Device *device : backends())
    for (const ChiSquareCase &c : cases)
      if (runs_on(*device, c.bsdf.name))
        n += c.cosines.size() + c.local_cosines.size();
  return int(n);
}

void run_chi_square(const std::vector<ChiSquareCase> &cases) {
  int tests = chi_square_count(cases);
  size_t samples = long_run() ? size_t(1) << 21 : size_t(1) << 19;
  for (Device *device : backends())
    for (const ChiSquareCase &c : cases) {
      if (!runs_on(*device, c.bsdf.name))
        continue;
      auto start = std::chrono::steady_clock::now();
      BsdfProbe probe{*device, c.bsdf};
      for (float cos_theta : c.cosines) {
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(cos_theta), samples, tests);
        report(r.summary, *device);
        EXPECT_TRUE(r.passed) << r.summary << " on " << backend(*device);
        // The lobe must reach the histogram: a sampler that returned no
        // samples would pass the test vacuously.
        EXPECT_GT(r.histogram_samples, samples / 4) << r.summary;
      }
      for (float cos_theta : c.local_cosines) {
        float3 wi = direction_from_cos_theta(cos_theta);
        double3 center = c.local_transmission ? double3{-wi.x, -wi.y, -wi.z} : double3{-wi.x, -wi.y, wi.z};
        Window window = std::abs(cos_theta) < 0.01f ? c.grazing : Window{-c.radius, c.radius, -c.radius, c.radius};
        ChiSquareResult r = local_chi_square(probe, wi, center, window, samples, tests);
        report(r.summary, *device);
        EXPECT_TRUE(r.passed) << r.summary << " on " << backend(*device);
      }
      std::printf("[ measured ] %s: %.2f s on %s\n", c.bsdf.name.c_str(), seconds_since(start),
                  backend(*device).c_str());
    }
}

const std::vector<BsdfUnderTest> &everything() {
  static const std::vector<BsdfUnderTest> all = [] {
    std::vector<BsdfUnderTest> v;
    for (auto cases : {conductor_cases(), dielectric_cases(), plastic_cases()})
      for (const ChiSquareCase &c : cases)
        v.push_back(c.bsdf);
    return v;
  }();
  return all;
}

} // namespace

// --- host quadrature (the references below rely on it) ----------------------------

TEST(Microfacet, HostDistributionIsNormalizedAndQuadratureConverges) {
  for (MicrofacetType type : {MicrofacetType::BECKMANN, MicrofacetType::GGX})
    for (double alpha : {0.05, 0.3, 1.0}) {
      host::MicrofacetDistribution d{type, alpha};
      for (double mu : {1.0, 0.5, 0.05}) {
        // The visible normals' density integrates to 1 (Smith's G1 and D
        // agree): quadrature over m in (theta^2, phi), refined near the pole.
        double3 wi{std::sqrt(1.0 - mu * mu), 0.0, mu};
        std::vector<double> x, w;
        host::gauss_legendre(400, x, w);
        double sum = 0.0;
        for (int i = 0; i < 400; ++i)
          for (int j = 0; j < 400; ++j) {
            // theta = (pi / 2) s^2 resolves narrow lobes at the pole.
            double s = x[i], theta = 0.5 * std::numbers::pi * s * s, phi = 2.0 * std::numbers::pi * x[j];
            double3 m{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
            double jacobian = std::sin(theta) * std::numbers::pi * s * 2.0 * std::numbers::pi;
            sum += w[i] * w[j] * d.pdf_visible(wi, m) * jacobian;
          }
        EXPECT_NEAR(sum, 1.0, 2e-4) << microfacet_type_name(type) << " alpha " << alpha << " mu " << mu;
        for (double eta : {1.5, 1.0 / 1.5}) {
          double t64 = host::microfacet_transmittance(d, mu, eta, 64);
          double t256 = host::microfacet_transmittance(d, mu, eta, 256);
          double r128 = host::microfacet_reflectance(d, mu, eta, 128);
          double r256 = host::microfacet_reflectance(d, mu, eta, 256);
          std::printf("[ measured ] host quadrature, %s alpha %g mu %g eta %.3f: t %.6f (order 64 - 256: "
                      "%.1e), r %.6f (order 128 - 256: %.1e)\n",
                      std::string{microfacet_type_name(type)}.c_str(), alpha, mu, eta, t256, t64 - t256,
                      r256, r128 - r256);
          EXPECT_NEAR(t64, t256, eta > 1.0 ? 1e-4 : 2e-3) << "transmittance, eta " << eta;
          EXPECT_NEAR(r128, r256, eta > 1.0 ? 1e-4 : 2e-3) << "reflectance, eta " << eta;
          EXPECT_LE(t256 + r256, 1.0 + 1e-9);
        }
      }
    }
  // Smooth limit: a perfect mirror keeps everything; a smooth dielectric
  // splits it by Fresnel.
  host::MicrofacetDistribution smooth{MicrofacetType::GGX, 1e-3};
  EXPECT_NEAR(host::microfacet_reflectance(smooth, 0.6, 0.0, 64), 1.0, 1e-4);
  EXPECT_NEAR(host::microfacet_reflectance(smooth, 0.6, 1.5, 64) +
                  host::microfacet_transmittance(smooth, 0.6, 1.5, 64),
              1.0, 1e-4);
}

// --- against Mitsuba ---------------------------------------------------------------

TEST(Microfacet, EvaluateAndPdfMatchMitsuba) {
  for (Device *device : backends())
    for (int config = 0; config < int(std::size(mitsuba_configs)); ++config) {
      if (backend(*device) != "cpu" && !long_run() && config % 3 != 0)
        continue; // a third of the configurations elsewhere
      std::string xml = mitsuba_configs[config];
      BsdfProbe probe{*device, {"mitsuba config " + std::to_string(config), xml}};
      bool beckmann = xml.find("ggx") == std::string::npos;
      bool plastic = xml.find("roughplastic") != std::string::npos;
      double tolerance = beckmann ? 1e-2 : plastic ? 3e-3 : 2e-3;
      std::vector<const MitsubaValue *> values;
      for (const MitsubaValue &v : mitsuba_values)
        if (v.config == config)
          values.push_back(&v);
      for (TransportMode mode : {TransportMode::RADIANCE, TransportMode::IMPORTANCE}) {
        auto [worst_f, worst_pdf] = compare_with_mitsuba(probe, values, mode);
        char text[300];
        std::snprintf(text, sizeof text, "Mitsuba config %d (%s transport): worst f error %.2e, pdf %.2e",
                      config, mode == TransportMode::RADIANCE ? "radiance" : "importance", worst_f, worst_pdf);
        report(text, *device);
        EXPECT_LT(worst_f, tolerance) << text << "\n" << xml;
        EXPECT_LT(worst_pdf, tolerance) << text << "\n" << xml;
      }
    }
}

// --- chi-square ----------------------------------------------------------------------

TEST(Microfacet, RoughConductorSamplingFitsThePdf) { run_chi_square(conductor_cases()); }
TEST(Microfacet, RoughDielectricSamplingFitsThePdf) { run_chi_square(dielectric_cases()); }
TEST(Microfacet, RoughPlasticSamplingFitsThePdf) { run_chi_square(plastic_cases()); }

// --- consistency and reciprocity --------------------------------------------------------

TEST(Microfacet, WeightsArePdfConsistentAndReciprocal) {
  for (Device *device : backends())
    for (const BsdfUnderTest &bsdf : everything()) {
      if (!runs_on(*device, bsdf.name))
        continue;
      BsdfProbe probe{*device, bsdf};
      ConsistencyResult c = consistency(probe, 1 << 15);
      EXPECT_TRUE(c.passed) << c.summary << " on " << backend(*device);
      EXPECT_GT(c.samples, size_t(1) << 12) << c.summary;
      double e = reciprocity_error(probe, 1 << 12);
      char text[64];
      std::snprintf(text, sizeof text, ", reciprocity error %.2g", e);
      report(c.summary + text, *device);
      // An index-matched interface reflects F ~ 1e-9, itself a cancellation
      // in float32 (cos_i - eta cos_t), different from either side.
      bool matched = bsdf.name.find("1.0001") != std::string::npos;
      EXPECT_LT(e, matched ? 2e-3 : 1e-4) << bsdf.name << " on " << backend(*device);
    }
}

TEST(Microfacet, RoughDielectricTransmissionIsTheAdjointOfImportance) {
  std::mt19937_64 rng{23};
  UnitUniform<float> uniform;
  std::vector<float3> a, b;
  std::normal_distribution<float> gauss{0.f, 0.3f};
  for (int i = 0; i < 4096; ++i) {
    float3 x = direction_from_cos_theta(2.f * uniform(rng) - 1.f, 6.2831853f * uniform(rng));
    // Near the refraction of x (through the macro-surface) so that values are large.
    float eta = x.z > 0.f ? 1.f / 1.5f : 1.5f;
    float t2 = 1.f - eta * eta * (1.f - x.z * x.z);
    float3 y = t2 > 0.f ? float3{-eta * x.x, -eta * x.y, -std::copysign(std::sqrt(t2), x.z)}
                        : float3{-x.x, -x.y, -x.z};
    y = luisa::normalize(float3{y.x + gauss(rng), y.y + gauss(rng), y.z + gauss(rng)});
    if (y.z * x.z >= 0.f)
      y.z = -y.z;
    a.push_back(x);
    b.push_back(y);
  }
  for (Device *device : backends())
    for (const char *d : {"ggx", "beckmann"}) {
      BsdfProbe probe{*device, {std::string{"roughdielectric "} + d,
                                rough("roughdielectric", distribution(d) + number("alpha", 0.4))}};
      std::vector<BsdfProbe::Eval> radiance = probe.evaluate(a, b, TransportMode::RADIANCE);
      std::vector<BsdfProbe::Eval> importance = probe.evaluate(b, a, TransportMode::IMPORTANCE);
      double worst = 0.0;
      size_t checked = 0;
      for (size_t i = 0; i < a.size(); ++i) {
        double f1 = radiance[i].f.x / std::abs(b[i].z), f2 = importance[i].f.x / std::abs(a[i].z);
        if (std::max(f1, f2) > 1e-3) {
          // Relative to the value, or to 0.05 in the tails. The worst pairs
          // lie within 1e-4 of the critical angle, where 1 - F goes as a
          // square root: the float32 cosines of the two sides differ there.
          worst = std::max(worst, std::abs(f1 - f2) / std::max({f1, f2, 0.05}));
          ++checked;
        }
      }
      char text[160];
      std::snprintf(text, sizeof text, "roughdielectric %s: adjoint error %.2g over %zu pairs", d, worst, checked);
      report(text, *device);
      EXPECT_GT(checked, 2000u);
      EXPECT_LT(worst, 5e-4) << d << " on " << backend(*device);
    }
}

// --- white furnace ---------------------------------------------------------------------

namespace {

/// The albedo the host quadrature gives; `eta` 0 is F = 1.
double host_albedo(MicrofacetType type, double alpha, double mu, double eta, bool transmission) {
  host::MicrofacetDistribution d{type, alpha};
  double r = host::microfacet_reflectance(d, mu, eta, 192);
  return transmission ? r + host::microfacet_transmittance(d, mu, eta, 192) : r;
}

void expect_albedo(const Albedo &a, double expected, const std::string &what, Device &device) {
  char text[300];
  std::snprintf(text, sizeof text, "%s: albedo %.5f +- %.5f, expected %.5f", what.c_str(), a.mean[1],
                a.standard_error[1], expected);
  report(text, device);
  EXPECT_NEAR(a.mean[1], expected, 4.0 * a.standard_error[1] + 1e-3) << text;
  EXPECT_LE(a.mean[1], 1.0 + 4.0 * a.standard_error[1] + 1e-4) << text;
}

} // namespace

TEST(Microfacet, RoughConductorWhiteFurnace) {
  for (Device *device : backends())
    for (MicrofacetType type : {MicrofacetType::GGX, MicrofacetType::BECKMANN})
      for (double alpha : {1e-3, 0.1, 0.5, 1.0}) {
        if (backend(*device) != "cpu" && !long_run() && alpha != 1e-3 && alpha != 0.5)
          continue;
        std::string name = std::string{"roughconductor "} + std::string{microfacet_type_name(type)} + " " +
                           std::to_string(alpha);
        BsdfProbe probe{*device, {name, rough("roughconductor", distribution(std::string{microfacet_type_name(type)}) +
                                                                     number("alpha", alpha))}};
        for (float mu : {1.f, 0.5f, 0.1f, 1e-4f}) {
          Albedo a = albedo(probe, direction_from_cos_theta(mu), size_t(1) << 18);
          expect_albedo(a, host_albedo(type, alpha, mu, 0.0, false), name + ", cos " + std::to_string(mu), *device);
          if (alpha <= 1e-3 && mu >= 0.1f)
            EXPECT_NEAR(a.mean[1], 1.0, 1e-3) << "a smooth mirror keeps everything";
        }
      }
}

TEST(Microfacet, RoughDielectricWhiteFurnace) {
  for (Device *device : backends())
    for (MicrofacetType type : {MicrofacetType::GGX, MicrofacetType::BECKMANN})
      for (double alpha : {1e-3, 0.2, 1.0}) {
        if (backend(*device) != "cpu" && !long_run() && alpha == 1.0)
          continue;
        std::string name = std::string{"roughdielectric "} + std::string{microfacet_type_name(type)} + " " +
                           std::to_string(alpha);
        BsdfProbe probe{*device, {name, rough("roughdielectric", distribution(std::string{microfacet_type_name(type)}) +
                                                                      number("alpha", alpha) + number("int_ior", 1.5) +
                                                                      number("ext_ior", 1.0))}};
        for (float mu : {1.f, 0.5f, 0.1f, -1.f, -0.8f, -0.5f, -0.1f}) {
          // Importance transport: no eta^2 on transmission, so that energy
          // is conserved where the model conserves it.
          Albedo a = albedo(probe, direction_from_cos_theta(mu), size_t(1) << 18, TransportMode::IMPORTANCE);
          double expected = host_albedo(type, alpha, std::abs(mu), mu > 0.f ? 1.5 : 1.0 / 1.5, true);
          expect_albedo(a, expected, name + ", cos " + std::to_string(mu), *device);
          if (alpha <= 1e-3)
            EXPECT_NEAR(a.mean[1], 1.0, 2e-3) << "a smooth dielectric conserves energy";
        }
      }
}

TEST(Microfacet, RoughPlasticWhiteFurnace) {
  for (Device *device : backends())
    for (MicrofacetType type : {MicrofacetType::GGX, MicrofacetType::BECKMANN})
      for (double alpha : {0.01, 0.2, 1.0}) {
        if (backend(*device) != "cpu" && !long_run() && alpha == 1.0)
          continue;
        std::string d{microfacet_type_name(type)};
        std::string name = "roughplastic " + d + " " + std::to_string(alpha);
        BsdfProbe probe{*device, {name, rough("roughplastic", distribution(d) + number("alpha", alpha) +
                                                                   number("int_ior", 1.5) + number("ext_ior", 1.0) +
                                                                   "<rgb name=\"diffuse_reflectance\" value=\"1\"/>")}};
        // The reference: the coating's rough reflectance plus the white base
        // through it, t(mu) / (1 - R_int) (2 / eta^2) integral t mu dmu, with
        // t and R_int as the plugin tabulates them (Mitsuba's 64 cosines).
        host::MicrofacetDistribution dist{type, alpha};
        constexpr int n = 64;
        std::vector<double> t(n);
        double r_sum = 0.0;
        for (int j = 0; j < n; ++j) {
          double mu = std::max(1e-6, double(j) / (n - 1));
          t[j] = host::microfacet_transmittance(dist, mu, 1.5, 64);
          r_sum += mu * host::microfacet_reflectance(dist, mu, 1.0 / 1.5, 128);
        }
        double r_int = 2.0 * r_sum / n;
        auto table = [&](double mu) {
          double x = std::clamp(mu, 0.0, 1.0) * (n - 1);
          int i = std::min(int(x), n - 2);
          return t[i] + (t[i + 1] - t[i]) * (x - i);
        };
        double moment = 0.0; // integral_0^1 t(mu) mu dmu, piecewise exactly (Simpson per segment)
        for (int i = 0; i + 1 < n; ++i) {
          double a = double(i) / (n - 1), b = double(i + 1) / (n - 1), m = 0.5 * (a + b);
          moment += (b - a) / 6.0 * (table(a) * a + 4.0 * table(m) * m + table(b) * b);
        }
        for (float mu : {1.f, 0.5f, 0.1f}) {
          Albedo a = albedo(probe, direction_from_cos_theta(mu), size_t(1) << 18);
          double expected = host::microfacet_reflectance(dist, mu, 1.5, 192) +
                            table(mu) / (1.0 - r_int) * 2.0 / (1.5 * 1.5) * moment;
          expect_albedo(a, expected, name + ", cos " + std::to_string(mu), *device);
        }
      }
}

// --- robustness --------------------------------------------------------------------------

TEST(Microfacet, NoNaNInfOrNegativeValues) {
  std::vector<BsdfUnderTest> extremes = {
      {"roughconductor ggx 0", rough("roughconductor", distribution("ggx") + number("alpha", 0.0) + eta_k)},
      {"roughconductor beckmann 0", rough("roughconductor", number("alpha", 0.0))},
      {"roughconductor beckmann 1 x 0.1", rough("roughconductor", number("alpha_u", 1.0) + number("alpha_v", 0.1))},
      {"roughconductor ggx 1 all normals", rough("roughconductor", distribution("ggx") + number("alpha", 1.0) + all_normals())},
      {"roughdielectric ggx 0 eta 1.0001",
       rough("roughdielectric", distribution("ggx") + number("alpha", 0.0) + number("int_ior", 1.0001) + number("ext_ior", 1.0))},
      {"roughdielectric beckmann 1 eta 1.0001",
       rough("roughdielectric", number("alpha", 1.0) + number("int_ior", 1.0001) + number("ext_ior", 1.0))},
      {"roughdielectric ggx 1e-4 eta 3", rough("roughdielectric", distribution("ggx") + number("alpha", 1e-4) +
                                                                       number("int_ior", 3.0) + number("ext_ior", 1.0))},
      {"roughdielectric beckmann 0.1 x 1 all normals",
       rough("roughdielectric", number("alpha_u", 0.1) + number("alpha_v", 1.0) + all_normals())},
      {"roughdielectric ggx 1 all normals eta 1/3",
       rough("roughdielectric", distribution("ggx") + number("alpha", 1.0) + all_normals() + number("int_ior", 1.0) + number("ext_ior", 3.0))},
      {"roughplastic ggx 0", rough("roughplastic", distribution("ggx") + number("alpha", 0.0))},
      {"roughplastic beckmann 1 nonlinear",
       rough("roughplastic", number("alpha", 1.0) + "<boolean name=\"nonlinear\" value=\"true\"/>")},
      {"roughplastic ggx 1 all normals", rough("roughplastic", distribution("ggx") + number("alpha", 1.0) + all_normals())},
  };
  for (Device *device : backends())
    for (const BsdfUnderTest &bsdf : extremes) {
      BsdfProbe probe{*device, bsdf};
      RobustnessResult r = robustness(probe, per_backend(*device, 1000000, 200000));
      report(r.summary, *device);
      EXPECT_TRUE(r.passed()) << r.summary << " on " << backend(*device);
    }
}

// --- scene files ---------------------------------------------------------------------------

TEST(Microfacet, ParametersAreReadAsMitsubaReadsThem) {
  Device &device = cpu();
  auto loads = [&](const std::string &xml) {
    try {
      BsdfProbe probe{device, {"parameters", xml}};
      return std::string{};
    } catch (const SceneError &e) {
      return std::string{e.message()};
    }
  };
  EXPECT_EQ(loads(rough("roughconductor", distribution("GGX"))), "");
  EXPECT_NE(loads(rough("roughconductor", distribution("phong"))).find("valid choices"), std::string::npos);
  EXPECT_NE(loads(rough("roughconductor", number("alpha_u", 0.1))).find("alpha_v"), std::string::npos);
  EXPECT_NE(loads(rough("roughdielectric", number("alpha", 0.1) + number("alpha_u", 0.1) + number("alpha_v", 0.2)))
                .find("not both"),
            std::string::npos);
  EXPECT_NE(loads(rough("roughdielectric", number("int_ior", 1.2) + number("ext_ior", 1.2))).find("differ"),
            std::string::npos);
  EXPECT_NE(loads(rough("roughplastic", number("alpha_u", 0.1) + number("alpha_v", 0.2))).find("anisotropic"),
            std::string::npos);
  EXPECT_EQ(loads(rough("roughplastic", number("alpha_u", 0.2) + number("alpha_v", 0.2))), "");
  EXPECT_EQ(loads(rough("roughdielectric", "<string name=\"int_ior\" value=\"water\"/>"
                                           "<string name=\"ext_ior\" value=\"air\"/>")), "");
  EXPECT_EQ(loads(rough("roughconductor", "<texture name=\"alpha\" type=\"checkerboard\"/>")), "");
  // Lobe flags as Mitsuba sets them.
  EXPECT_EQ(BsdfProbe(device, {"f", rough("roughconductor", "")}).flags(), bsdf_flags::GLOSSY_REFLECTION);
  EXPECT_EQ(BsdfProbe(device, {"f", rough("roughdielectric", "")}).flags(),
            bsdf_flags::GLOSSY_REFLECTION | bsdf_flags::GLOSSY_TRANSMISSION);
  EXPECT_EQ(BsdfProbe(device, {"f", rough("roughplastic", "")}).flags(),
            bsdf_flags::GLOSSY_REFLECTION | bsdf_flags::DIFFUSE_REFLECTION);
}

TEST(Microfacet, RoughnessTexturesVaryTheLobe) {
  // A checkerboard alpha (0.05 and 0.5) at the probe's uv (0.5, 0.5): the
  // lobe must be that of one of the two constants, evaluated pointwise.
  Device &device = cpu();
  BsdfProbe textured{device, {"textured", rough("roughconductor", distribution("ggx") +
                                                                      "<texture name=\"alpha\" type=\"checkerboard\">"
                                                                      "<float name=\"color0\" value=\"0.05\"/>"
                                                                      "<float name=\"color1\" value=\"0.5\"/></texture>")}};
  BsdfProbe a{device, {"0.05", rough("roughconductor", distribution("ggx") + number("alpha", 0.05))}};
  BsdfProbe b{device, {"0.5", rough("roughconductor", distribution("ggx") + number("alpha", 0.5))}};
  std::vector<float3> wi(64), wo(64);
  for (int i = 0; i < 64; ++i) {
    wi[i] = direction_from_cos_theta(0.3f + 0.01f * i, 0.1f * i);
    wo[i] = direction_from_cos_theta(0.9f - 0.01f * i, 3.0f + 0.05f * i);
  }
  std::vector<BsdfProbe::Eval> t = textured.evaluate(wi, wo), x = a.evaluate(wi, wo), y = b.evaluate(wi, wo);
  bool like_a = true, like_b = true;
  for (int i = 0; i < 64; ++i) {
    like_a = like_a && std::abs(t[i].f.x - x[i].f.x) <= 1e-6f * std::max(1.f, x[i].f.x);
    like_b = like_b && std::abs(t[i].f.x - y[i].f.x) <= 1e-6f * std::max(1.f, y[i].f.x);
  }
  EXPECT_TRUE(like_a != like_b) << "the textured roughness is one of the checkerboard's values";
}

