//===- PlasticTest.cpp - the smooth plastic on every backend -------------------===//
//
// `plastic`: chi-square fits of its diffuse lobe (the delta reflection is
// left out of the histogram, so the pdf there integrates to the diffuse
// lobe's probability) for relative IORs 1.0001, 1.5 and 3 and the nonlinear
// variant, at normal, oblique and grazing incidence; eval / pdf consistency
// and reciprocity; evaluate and pdf against Mitsuba 3.9.1's values; the
// white furnace against the closed form F_i s + (1 - F_i) d (which holds
// because 1 - Fdr_ext = eta^2 (1 - Fdr_int), exactly with the integrated
// Fdr); the specular lobe's direction, pdf and weight; robustness.
//
//===----------------------------------------------------------------------===//

#include "materials/bsdf_harness.h"
#include "materials/probe_cache.h"
#include "support/render_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

/// Hecht's Fresnel reflectance from outside (n1 = 1) into eta.
double fresnel_reference(double cos_i, double eta) {
  double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_i * cos_i)) / eta;
  double cos_t = std::sqrt(std::max(0.0, 1.0 - sin_t * sin_t));
  double rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  double rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  return 0.5 * (rs * rs + rp * rp);
}

/// The fraction of diffuse light the coating reflects back inside:
/// 2 * integral_0^1 F_inside(mu) mu dmu, by the midpoint rule.
double fdr_inside_reference(double eta) {
  const int n = 200000;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    double mu = (i + 0.5) / n;
    double sin_t = std::sqrt(1.0 - mu * mu) * eta; // from inside: n1 = eta, n2 = 1
    double F = 1.0;
    if (sin_t < 1.0) {
      double cos_t = std::sqrt(1.0 - sin_t * sin_t);
      double rs = (eta * mu - cos_t) / (eta * mu + cos_t);
      double rp = (mu - eta * cos_t) / (mu + eta * cos_t);
      F = 0.5 * (rs * rs + rp * rp);
    }
    sum += 2.0 * F * mu;
  }
  return sum / n;
}

struct Plastic {
  double eta;
  double3 diffuse;
  double3 specular;
  bool nonlinear;
  [[nodiscard]] BsdfUnderTest bsdf() const {
    char text[500];
    std::snprintf(text, sizeof text,
                  R"(<bsdf type="plastic"><float name="int_ior" value="%.9g"/><float name="ext_ior" value="1"/>
                       <rgb name="diffuse_reflectance" value="%g, %g, %g"/>
                       <rgb name="specular_reflectance" value="%g, %g, %g"/>
                       <boolean name="nonlinear" value="%s"/></bsdf>)",
                  eta, diffuse.x, diffuse.y, diffuse.z, specular.x, specular.y, specular.z,
                  nonlinear ? "true" : "false");
    return {"plastic eta " + std::to_string(eta) + (nonlinear ? " nonlinear" : ""), text};
  }
};

const Plastic plastics[] = {
    {1.0001, {0.5, 0.5, 0.5}, {1, 1, 1}, false},
    {1.5, {0.2, 0.5, 0.8}, {1, 1, 1}, false},
    {3.0, {0.8, 0.5, 0.2}, {0.7, 0.8, 0.9}, false},
    {1.5, {0.9, 0.6, 0.3}, {1, 1, 1}, true},
};

} // namespace

TEST(Plastic, SamplingFitsThePdfOnEveryBackend) {
  // Every plastic at normal, oblique and grazing incidence on cpu, oblique
  // on the other backends.
  const std::vector<float> all = {1.f, 0.5f, 1e-4f}, oblique = {0.5f};
  int tests = int(std::size(plastics) * (all.size() + (devices().size() - 1) * oblique.size()));
  for (Device *device : devices())
    for (const Plastic &p : plastics) {
      BsdfProbe &probe = cached_probe(*device, p.bsdf());
      EXPECT_EQ(probe.flags(), bsdf_flags::DELTA_REFLECTION | bsdf_flags::DIFFUSE_REFLECTION);
      for (float c : full_grid(*device) ? all : oblique) {
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(c), size_t(1) << 19, tests);
        std::printf("[ measured ] %s on %s\n", r.summary.c_str(),
                    std::string(device->backend_name()).c_str());
        EXPECT_TRUE(r.passed) << r.summary;
        EXPECT_TRUE(smooth_fraction_agrees(r, size_t(1) << 19)) << "lobe probabilities: " << r.summary;
      }
    }
}

TEST(Plastic, WeightsArePdfConsistentAndReciprocal) {
  for (Device *device : devices())
    for (const Plastic &p : plastics) {
      BsdfProbe &probe = cached_probe(*device, p.bsdf());
      ConsistencyResult c = consistency(probe, 1 << 15);
      EXPECT_TRUE(c.passed) << c.summary << " on " << device->backend_name();
      EXPECT_GT(c.delta_samples, 0u) << c.summary;
      double e = reciprocity_error(probe, 1 << 12);
      EXPECT_LT(e, 1e-4) << p.bsdf().name << " on " << device->backend_name();
    }
}

TEST(Plastic, EvaluateMatchesMitsuba) {
  // Mitsuba 3.9.1 (scalar_rgb), wi at phi 0.7, wo at (cos, phi) below:
  // BSDF.eval and BSDF.pdf. Mitsuba's Fdr is a fitted polynomial (0.1 % off
  // the integral at eta 1.49), hence the tolerance.
  struct Case {
    const char *xml;
    float cos_i, cos_o, phi_o;
    double3 f;
    double pdf;
  };
  const char *shiny = R"(<bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.1, 0.27, 0.36"/>
                            <float name="int_ior" value="1.9"/></bsdf>)";
  const char *plain = R"(<bsdf type="plastic"/>)";
  const char *nonlinear = R"(<bsdf type="plastic"><boolean name="nonlinear" value="true"/>
      <rgb name="diffuse_reflectance" value="0.8, 0.5, 0.2"/><string name="int_ior" value="bk7"/></bsdf>)";
  const Case cases[] = {
      {shiny, 0.9f, 0.5f, 1.0f, {0.0143461, 0.0387345, 0.051646}, 0.11032762378454208},
      {shiny, 0.3f, 0.8f, 2.5f, {0.0198614, 0.0536257, 0.0715009}, 0.104210264980793},
      {shiny, 1e-2f, 0.99f, 0.1f, {0.00183556, 0.00495602, 0.00660802}, 0.004399152006953955},
      {plain, 0.9f, 0.5f, 1.0f, {0.0767638, 0.0767638, 0.0767638}, 0.1470734179019928},
      {plain, 0.3f, 0.8f, 2.5f, {0.106558, 0.106558, 0.106558}, 0.16773679852485657},
      {plain, 1e-2f, 0.99f, 0.1f, {0.00940432, 0.00940432, 0.00940432}, 0.009147332049906254},
      {nonlinear, 0.9f, 0.5f, 1.0f, {0.0943224, 0.0438172, 0.0139465}, 0.1465204656124115},
      {nonlinear, 0.3f, 0.8f, 2.5f, {0.130812, 0.0607684, 0.0193418}, 0.1667649745941162},
      {nonlinear, 1e-2f, 0.99f, 0.1f, {0.0115382, 0.00536005, 0.00170604}, 0.009108144789934158},
  };
  for (Device *device : devices())
    for (const char *xml : {shiny, plain, nonlinear}) {
      BsdfProbe &probe = cached_probe(*device, {"plastic", xml});
      for (const Case &c : cases) {
        if (c.xml != xml)
          continue;
        std::vector<BsdfProbe::Eval> e = probe.evaluate({direction_from_cos_theta(c.cos_i, 0.7f)},
                                             {direction_from_cos_theta(c.cos_o, c.phi_o)});
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(e[0].f[k], c.f[k], 2e-3 * c.f[k])
              << xml << " at cos " << c.cos_i << " -> " << c.cos_o << ", channel " << k;
        EXPECT_NEAR(e[0].pdf, c.pdf, 1e-5 * c.pdf + 1e-7) << xml << " at cos " << c.cos_i;
      }
    }
}

TEST(Plastic, WhiteFurnaceAndTheSpecularLobe) {
  for (Device *device : devices())
    for (const Plastic &p : plastics) {
      BsdfProbe &probe = cached_probe(*device, p.bsdf());
      double fdr = fdr_inside_reference(p.eta);
      for (float c : full_grid(*device) ? std::vector<float>{1.f, 0.5f, 0.1f, 1e-4f}
                                        : std::vector<float>{0.5f, 1e-4f}) {
        float3 wi = direction_from_cos_theta(c);
        double F = fresnel_reference(c, p.eta);
        Albedo a = albedo(probe, wi, 1 << 16, TransportMode::IMPORTANCE);
        for (int k = 0; k < 3; ++k) {
          double d = p.diffuse[k];
          // Light entering the coating leaves it again but for what the base
          // absorbs: (1 - Fdr_ext) = eta^2 (1 - Fdr_int) makes the linear
          // model's albedo F s + (1 - F) d.
          double diffuse_part =
              p.nonlinear ? d * (1.0 - fdr) / (1.0 - d * fdr) : d;
          double expected = F * p.specular[k] + (1.0 - F) * diffuse_part;
          EXPECT_NEAR(a.mean[k], expected, 5.0 * a.standard_error[k] + 2e-4 * expected)
              << p.bsdf().name << ", cos " << c << ", channel " << k << " on "
              << device->backend_name();
          EXPECT_LE(a.mean[k], 1.0 + 5.0 * a.standard_error[k]);
        }
        // Specular samples: the mirror direction with weight F s / p_specular.
        std::vector<BsdfProbe::Sample> s = probe.sample({wi}, {0.f}, {float2{0.5f, 0.5f}});
        ASSERT_EQ(s[0].lobe, bsdf_flags::DELTA_REFLECTION) << p.bsdf().name << ", cos " << c;
        EXPECT_NEAR(s[0].wo.x, -wi.x, 1e-6);
        EXPECT_NEAR(s[0].wo.z, wi.z, 1e-6);
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(s[0].weight[k] * s[0].pdf, F * p.specular[k], 2e-5 * std::max(1.0, F))
              << p.bsdf().name << ", cos " << c;
      }
      // From below a one-sided plastic is black.
      Albedo below = albedo(probe, direction_from_cos_theta(-0.5f), 1 << 10, TransportMode::RADIANCE);
      EXPECT_EQ(below.mean[0], 0.0);
    }
}

TEST(Plastic, NoNaNInfOrNegativeValues) {
  for (Device *device : devices())
    for (const Plastic &p : plastics) {
      if (!full_grid(*device) && &p != &plastics[2])
        continue;
      BsdfProbe &probe = cached_probe(*device, p.bsdf());
      RobustnessResult r = robustness(probe, full_grid(*device) ? 1000000 : 100000);
      EXPECT_TRUE(r.passed()) << r.summary << " on " << device->backend_name();
    }
  // No diffuse part at all (Mitsuba's test scenes use one): the lobe
  // probabilities are 1 and 0.
  BsdfProbe &black = cached_probe(cpu(), {"black plastic", R"(<bsdf type="plastic"><rgb name="diffuse_reflectance" value="0"/>
                                             <float name="int_ior" value="1"/></bsdf>)"});
  RobustnessResult r = robustness(black, 200000);
  EXPECT_TRUE(r.passed()) << r.summary;
}
