//===- OrenNayarTest.cpp - roughdiffuse on every backend -----------------------===//
//
// `roughdiffuse` (Oren-Nayar as Mitsuba 0.6 writes it, full and fast):
// chi-square fits at roughness 1e-3, 0.5 and 1 and normal, oblique and
// grazing incidence; eval / pdf consistency and reciprocity; evaluate
// against the model written out here in angles (Oren and Nayar 1994, eqs.
// 28-31 with 0.6's sigma = alpha / sqrt(2)); the furnace against that
// model integrated on the host (the model does not conserve energy: its
// albedo reaches 1.05 at grazing incidence); alpha -> 0 is Lambert; an
// alpha texture; robustness.
//
//===----------------------------------------------------------------------===//

#include "materials/bsdf_harness.h"
#include "materials/probe_cache.h"
#include "support/render_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>
#include <numbers>
#include <random>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

constexpr double pi = std::numbers::pi;

/// f(wi, wo) cos theta_o of the model with reflectance rho, for directions
/// (theta, phi) above the surface.
double oren_nayar_reference(double theta_i, double phi_i, double theta_o, double phi_o,
                            double rho, double alpha, bool fast) {
  double sigma2 = alpha * alpha / 2.0;
  double a = std::max(theta_i, theta_o), b = std::min(theta_i, theta_o);
  bool near_normal = std::sin(theta_i) <= 1e-4 || std::sin(theta_o) <= 1e-4;
  double cos_dphi = near_normal ? 0.0 : std::cos(phi_o - phi_i);
  double value;
  if (fast) {
    double A = 1.0 - 0.5 * sigma2 / (sigma2 + 0.33), B = 0.45 * sigma2 / (sigma2 + 0.09);
    value = rho * (A + B * std::max(cos_dphi, 0.0) * std::sin(a) * std::tan(b));
  } else {
    double C1 = 1.0 - 0.5 * sigma2 / (sigma2 + 0.33);
    double C2 = 0.45 * sigma2 / (sigma2 + 0.09) *
                (cos_dphi > 0.0 ? std::sin(a) : std::sin(a) - std::pow(2.0 * b / pi, 3.0));
    double C3 = 0.125 * sigma2 / (sigma2 + 0.09) * std::pow(4.0 * a * b / (pi * pi), 2.0);
    double single = C1 + cos_dphi * C2 * std::tan(b) +
                    (1.0 - std::abs(cos_dphi)) * C3 * std::tan(0.5 * (a + b));
    double twice = 0.17 * sigma2 / (sigma2 + 0.13) * (1.0 - cos_dphi * std::pow(2.0 * b / pi, 2.0));
    value = std::max(rho * single + rho * rho * twice, 0.0);
  }
  return value / pi * std::cos(theta_o);
}

/// The directional albedo of the model, by the midpoint rule in (theta, phi).
double albedo_reference(double theta_i, double rho, double alpha, bool fast) {
  const int nt = 400, np = 400;
  double sum = 0.0;
  for (int j = 0; j < nt; ++j) {
    double theta = (j + 0.5) / nt * (pi / 2.0);
    for (int i = 0; i < np; ++i) {
      double phi = (i + 0.5) / np * 2.0 * pi;
      sum += oren_nayar_reference(theta_i, 0.7, theta, phi, rho, alpha, fast) * std::sin(theta);
    }
  }
  return sum * (pi / 2.0 / nt) * (2.0 * pi / np);
}

struct RoughDiffuse {
  double alpha;
  bool fast;
  double3 reflectance;
  [[nodiscard]] BsdfUnderTest bsdf() const {
    char text[400];
    std::snprintf(text, sizeof text, R"(<bsdf type="roughdiffuse"><float name="alpha" value="%g"/>
        <rgb name="reflectance" value="%g, %g, %g"/><boolean name="use_fast_approx" value="%s"/></bsdf>)",
                  alpha, reflectance.x, reflectance.y, reflectance.z, fast ? "true" : "false");
    return {"roughdiffuse alpha " + std::to_string(alpha) + (fast ? " fast" : ""), text};
  }
};

const RoughDiffuse models[] = {
    {1e-3, false, {0.2, 0.5, 0.8}},
    {0.5, false, {1.0, 1.0, 1.0}},
    {1.0, false, {0.9, 0.5, 0.1}},
    {0.5, true, {1.0, 1.0, 1.0}},
};

} // namespace

TEST(OrenNayar, SamplingFitsThePdfOnEveryBackend) {
  // The sampler is the cosine for every alpha, so the extremes (1e-3 and 1)
  // are fitted at normal and grazing incidence, the others at cos 0.5.
  // Elsewhere than on cpu: the extremes at grazing incidence.
  auto cosines_of = [](size_t model, bool full) {
    if (!full)
      return model == 0 || model == 2 ? std::vector<float>{1e-4f} : std::vector<float>{};
    return model == 0 || model == 2 ? std::vector<float>{1.f, 1e-4f} : std::vector<float>{0.5f};
  };
  int tests = 0;
  for (Device *device : devices())
    for (size_t m = 0; m < std::size(models); ++m)
      tests += int(cosines_of(m, full_grid(*device)).size());
  for (Device *device : devices())
    for (size_t m = 0; m < std::size(models); ++m) {
      std::vector<float> cosines = cosines_of(m, full_grid(*device));
      if (cosines.empty())
        continue;
      BsdfProbe &probe = cached_probe(*device, models[m].bsdf());
      EXPECT_EQ(probe.flags(), bsdf_flags::GLOSSY_REFLECTION);
      for (float c : cosines) {
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(c), size_t(1) << 19, tests);
        std::printf("[ measured ] %s on %s\n", r.summary.c_str(),
                    std::string(device->backend_name()).c_str());
        EXPECT_TRUE(r.passed) << r.summary;
        EXPECT_TRUE(smooth_fraction_agrees(r, size_t(1) << 19)) << "lobe probabilities: " << r.summary;
      }
    }
}

TEST(OrenNayar, WeightsArePdfConsistentAndReciprocal) {
  for (Device *device : devices())
    for (const RoughDiffuse &m : models) {
      BsdfProbe &probe = cached_probe(*device, m.bsdf());
      ConsistencyResult c = consistency(probe, 1 << 15);
      EXPECT_TRUE(c.passed) << c.summary << " on " << device->backend_name();
      double e = reciprocity_error(probe, 1 << 12);
      EXPECT_LT(e, 1e-4) << m.bsdf().name << " on " << device->backend_name();
    }
}

TEST(OrenNayar, EvaluateIsTheModel) {
  const double angles[][4] = {// theta_i, phi_i, theta_o, phi_o
                              {0.3, 0.7, 1.1, 2.0}, {1.2, 0.1, 0.4, 0.3}, {0.8, 0.0, 0.8, 3.1},
                              {1.5706963, 0.7, 0.5, 0.9}, {0.0, 0.0, 0.9, 1.0}, {1.4, 2.0, 1.45, 5.0}};
  for (Device *device : devices())
    for (const RoughDiffuse &m : models) {
      BsdfProbe &probe = cached_probe(*device, m.bsdf());
      std::vector<float3> wi, wo;
      auto dir = [](double theta, double phi) {
        return float3{float(std::sin(theta) * std::cos(phi)), float(std::sin(theta) * std::sin(phi)),
                      float(std::cos(theta))};
      };
      for (const auto &a : angles) {
        wi.push_back(dir(a[0], a[1]));
        wo.push_back(dir(a[2], a[3]));
      }
      std::vector<BsdfProbe::Eval> e = probe.evaluate(wi, wo);
      for (size_t i = 0; i < std::size(angles); ++i) {
        const double *a = angles[i];
        for (int k = 0; k < 3; ++k) {
          double expected = oren_nayar_reference(a[0], a[1], a[2], a[3], m.reflectance[k], m.alpha, m.fast);
          EXPECT_NEAR(e[i].f[k], expected, 1e-4 * expected + 1e-6)
              << m.bsdf().name << ", case " << i << ", channel " << k << " on " << device->backend_name();
        }
        EXPECT_NEAR(e[i].pdf, std::cos(a[2]) / pi, 1e-6);
      }
    }
}

TEST(OrenNayar, FurnaceIsTheModelsAlbedo) {
  // The host integrals, once per model, incidence and channel.
  std::map<std::tuple<const RoughDiffuse *, float, int>, double> references;
  auto reference = [&](const RoughDiffuse &m, float c, int k) {
    auto key = std::make_tuple(&m, c, k);
    if (!references.contains(key))
      references[key] = albedo_reference(std::acos(double(c)), m.reflectance[k], m.alpha, m.fast);
    return references[key];
  };
  for (Device *device : devices())
    for (const RoughDiffuse &m : models) {
      BsdfProbe &probe = cached_probe(*device, m.bsdf());
      for (float c : full_grid(*device) ? std::vector<float>{1.f, 0.5f, 1e-4f} : std::vector<float>{1e-4f}) {
        Albedo a = albedo(probe, direction_from_cos_theta(c), 1 << 16, TransportMode::IMPORTANCE);
        for (int k = 0; k < 3; ++k) {
          double expected = reference(m, c, k);
          EXPECT_NEAR(a.mean[k], expected, 5.0 * a.standard_error[k] + 1e-3 * expected)
              << m.bsdf().name << ", cos " << c << ", channel " << k << " on " << device->backend_name();
          // Energy: below 1 but for the model's known excess at grazing incidence.
          EXPECT_LE(a.mean[k], c > 0.1f ? 1.0 + 5.0 * a.standard_error[k] : 1.06);
        }
      }
    }
}

TEST(OrenNayar, SmoothLimitIsLambertAndAlphaMayBeATexture) {
  BsdfProbe &smooth = cached_probe(cpu(), {"roughdiffuse alpha 0", R"(<bsdf type="roughdiffuse"><float name="alpha" value="0"/>
      <rgb name="reflectance" value="0.3, 0.6, 0.9"/></bsdf>)"});
  BsdfProbe &textured = cached_probe(cpu(), {"roughdiffuse alpha texture", R"(<bsdf type="roughdiffuse">
      <texture name="alpha" type="checkerboard"><float name="color0" value="0.7"/><float name="color1" value="0.7"/></texture>
      <texture name="reflectance" type="checkerboard"><rgb name="color0" value="0.3, 0.6, 0.9"/><rgb name="color1" value="0.3, 0.6, 0.9"/></texture>
      </bsdf>)"});
  BsdfProbe &constant = cached_probe(cpu(), {"roughdiffuse alpha 0.7", R"(<bsdf type="roughdiffuse"><float name="alpha" value="0.7"/>
      <rgb name="reflectance" value="0.3, 0.6, 0.9"/></bsdf>)"});
  std::mt19937_64 rng{3};
  UnitUniform<float> u;
  std::vector<float3> wi, wo;
  for (int i = 0; i < 256; ++i) {
    wi.push_back(direction_from_cos_theta(u(rng), 6.2831853f * u(rng)));
    wo.push_back(direction_from_cos_theta(u(rng), 6.2831853f * u(rng)));
  }
  std::vector<BsdfProbe::Eval> lambert = smooth.evaluate(wi, wo);
  std::vector<BsdfProbe::Eval> a = textured.evaluate(wi, wo), b = constant.evaluate(wi, wo);
  const double rho[3] = {0.3, 0.6, 0.9};
  for (size_t i = 0; i < wi.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(lambert[i].f[k], rho[k] * wo[i].z / pi, 1e-6) << "case " << i;
      EXPECT_NEAR(a[i].f[k], b[i].f[k], 1e-6) << "case " << i;
    }
  // Mitsuba 0.6's name for the reflectance is accepted too.
  BsdfProbe &named = cached_probe(cpu(), {"roughdiffuse diffuse_reflectance", R"(<bsdf type="roughdiffuse">
      <float name="alpha" value="0"/><rgb name="diffuse_reflectance" value="0.3, 0.6, 0.9"/></bsdf>)"});
  std::vector<BsdfProbe::Eval> c = named.evaluate(wi, wo);
  EXPECT_NEAR(c[0].f[2], lambert[0].f[2], 1e-7);
}

TEST(OrenNayar, NoNaNInfOrNegativeValues) {
  for (Device *device : devices())
    for (const RoughDiffuse &m : {models[0], models[2], models[3], RoughDiffuse{3.0, false, {1, 1, 1}}}) {
      if (!full_grid(*device) && m.alpha != 1.0)
        continue;
      BsdfProbe &probe = cached_probe(*device, m.bsdf());
      RobustnessResult r = robustness(probe, full_grid(*device) ? 1000000 : 100000);
      EXPECT_TRUE(r.passed()) << r.summary << " on " << device->backend_name();
    }
}
