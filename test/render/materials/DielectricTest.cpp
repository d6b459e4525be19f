//===- DielectricTest.cpp - smooth dielectric interfaces on every backend ------===//
//
// `dielectric` and `thindielectric` have delta lobes only, so instead of a
// chi-square fit each sampled direction, pdf, weight and eta is checked
// against the closed forms written out here independently (Hecht's Fresnel
// equations in the IORs n1 -> n2, Snell's law in vector form), from both
// sides, at normal, oblique and grazing (cos 1e-4) incidence, under total
// internal reflection, for relative IORs 1.0001, 1.5 and 3; the fraction of
// reflected samples against the Fresnel reflectance (a binomial test); the
// white furnace (importance transport: reflection + transmission = 1
// exactly; radiance transport: F + (1 - F) (n1 / n2)^2, Mitsuba's solid-angle
// factor); robustness over a million random and degenerate inputs; and the
// named IORs of Mitsuba's table.
//
//===----------------------------------------------------------------------===//

#include "materials/bsdf_harness.h"
#include "materials/probe_cache.h"
#include "support/render_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

/// Hecht's Fresnel reflectance of unpolarized light passing from IOR n1 into
/// n2 at incidence cos_i in [0, 1].
double fresnel_reference(double cos_i, double n1, double n2) {
  double sin_t = n1 / n2 * std::sqrt(std::max(0.0, 1.0 - cos_i * cos_i));
  if (sin_t >= 1.0)
    return 1.0; // total internal reflection
  double cos_t = std::sqrt(1.0 - sin_t * sin_t);
  double rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
  double rp = (n2 * cos_i - n1 * cos_t) / (n2 * cos_i + n1 * cos_t);
  return 0.5 * (rs * rs + rp * rp);
}

/// Snell's law in vector form: the direction refracted from `wi` (pointing
/// away from the surface on its side) through the plane z = 0.
double3 refract_reference(double3 wi, double n1, double n2) {
  double3 n{0.0, 0.0, wi.z >= 0.0 ? 1.0 : -1.0};
  double cos_i = std::abs(wi.z), eta = n1 / n2;
  double cos_t = std::sqrt(std::max(0.0, 1.0 - eta * eta * (1.0 - cos_i * cos_i)));
  double k = eta * cos_i - cos_t;
  return double3{-eta * wi.x + k * n.x, -eta * wi.y + k * n.y, -eta * wi.z + k * n.z};
}

double3 to_double3(float3 v) { return double3{v.x, v.y, v.z}; }

double distance(double3 a, float3 b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

struct Interface {
  double int_ior, ext_ior;
  /// The relative IOR as the plugin computes it (in float).
  [[nodiscard]] double eta() const {
    return double(static_cast<float>(int_ior) / static_cast<float>(ext_ior));
  }
};

std::string ior_xml(const Interface &i) {
  char text[200];
  std::snprintf(text, sizeof text, R"(<float name="int_ior" value="%.9g"/><float name="ext_ior" value="%.9g"/>)",
                i.int_ior, i.ext_ior);
  return text;
}

const float3 reflectance{0.9f, 0.8f, 0.7f}, transmittance{0.5f, 0.6f, 0.7f};
const char *colours = R"(<rgb name="specular_reflectance" value="0.9, 0.8, 0.7"/>
                         <rgb name="specular_transmittance" value="0.5, 0.6, 0.7"/>)";

BsdfUnderTest dielectric(const Interface &i, bool coloured = true) {
  return {"dielectric eta " + std::to_string(i.eta()),
          "<bsdf type=\"dielectric\">" + ior_xml(i) + (coloured ? colours : "") + "</bsdf>"};
}
BsdfUnderTest thin_dielectric(const Interface &i, bool coloured = true) {
  return {"thindielectric eta " + std::to_string(i.eta()),
          "<bsdf type=\"thindielectric\">" + ior_xml(i) + (coloured ? colours : "") + "</bsdf>"};
}

/// Every sample for `wi` against the closed forms; returns the first
/// mismatch (empty: none) and counts reflections.
struct DeltaReport {
  size_t samples = 0, reflected = 0, mismatches = 0;
  double expected_reflectance = 0.0;
  std::string first;
};

DeltaReport check_delta_samples(BsdfProbe &probe, float3 wi, const Interface &ior, bool thin,
                                float3 r_factor, float3 t_factor, TransportMode mode,
                                size_t n = size_t(1) << 14) {
  SampleInputs inputs = uniform_sample_inputs(n, uint64_t(1000 * wi.z) + 5);
  std::vector<BsdfProbe::Sample> samples = probe.sample(std::vector<float3>(n, wi), inputs.u_lobe, inputs.u, mode);
  double eta = ior.eta();
  bool inside = wi.z < 0.f;
  // The IORs on the incident and the far side (the normal points outside).
  double n1 = inside && !thin ? eta : 1.0, n2 = inside && !thin ? 1.0 : eta;
  double cos_i = std::abs(double(wi.z));
  double F = fresnel_reference(cos_i, n1, n2);
  if (thin)
    F = 2.0 * F / (1.0 + F); // the pane's internal reflections
  DeltaReport report;
  report.expected_reflectance = F;
  double3 w = to_double3(wi);
  double3 reflected{-w.x, -w.y, w.z};
  double3 transmitted = thin ? double3{-w.x, -w.y, -w.z} : refract_reference(w, n1, n2);
  double factor = !thin && mode == TransportMode::RADIANCE ? (n1 / n2) * (n1 / n2) : 1.0;
  auto fail = [&](const std::string &what, const BsdfProbe::Sample &s) {
    ++report.mismatches;
    if (report.first.empty()) {
      char text[300];
      std::snprintf(text, sizeof text,
                    "%s: %s (wo %.6g %.6g %.6g, pdf %.6g, weight %.6g %.6g %.6g, eta %.6g, lobe "
                    "%u; F %.6g)",
                    probe.bsdf().name.c_str(), what.c_str(), s.wo.x, s.wo.y, s.wo.z, s.pdf,
                    s.weight.x, s.weight.y, s.weight.z, s.eta, s.lobe, F);
      report.first = text;
    }
  };
  for (const BsdfProbe::Sample &s : samples) {
    ++report.samples;
    if (s.lobe == bsdf_flags::DELTA_REFLECTION) {
      ++report.reflected;
      if (distance(reflected, s.wo) > 2e-5)
        fail("reflected direction", s);
      if (std::abs(s.pdf - F) > 2e-5)
        fail("reflection pdf != F", s);
      if (distance(to_double3(r_factor), s.weight) > 2e-5)
        fail("reflection weight", s);
      if (s.eta != 1.f)
        fail("reflection eta", s);
    } else if (s.lobe == (thin ? bsdf_flags::NULL_TRANSMISSION : bsdf_flags::DELTA_TRANSMISSION)) {
      if (distance(transmitted, s.wo) > 2e-5 * std::max(1.0, n1 / n2))
        fail("transmitted direction", s);
      if (std::abs(s.pdf - (1.0 - F)) > 2e-5)
        fail("transmission pdf != 1 - F", s);
      double3 expected{t_factor.x * factor, t_factor.y * factor, t_factor.z * factor};
      if (distance(expected, s.weight) > 2e-5 * std::max(1.0, factor))
        fail("transmission weight", s);
      double expected_eta = thin ? 1.0 : n2 / n1;
      if (std::abs(s.eta - expected_eta) > 1e-5 * expected_eta)
        fail("transmission eta", s);
    } else {
      fail("unexpected lobe", s);
    }
  }
  return report;
}

const Interface interfaces[] = {{1.0001, 1.0}, {1.5, 1.0}, {3.0, 1.0}};
// Normal, oblique and grazing incidence from outside and inside; inside at
// cos 1e-4 is total internal reflection for every eta above, at 0.3 and 0.5
// for 1.5 and 3.
const float cosines[] = {1.f, 0.5f, 1e-4f, -1.f, -0.5f, -0.3f, -1e-4f};

void expect_binomial(const DeltaReport &r, const std::string &context) {
  double n = double(r.samples), p = r.expected_reflectance;
  double sigma = std::sqrt(n * p * (1.0 - p));
  EXPECT_LE(std::abs(double(r.reflected) - n * p), 5.0 * sigma + 2.0)
      << context << ": " << r.reflected << " of " << r.samples << " reflected, expected F = " << p;
}

} // namespace

TEST(Dielectric, DeltaLobesMatchFresnelOnEveryBackend) {
  for (Device *device : devices())
    for (const Interface &ior : interfaces)
      for (bool thin : {false, true}) {
        BsdfProbe &probe = cached_probe(*device, thin ? thin_dielectric(ior) : dielectric(ior));
        EXPECT_EQ(probe.flags(), thin ? (bsdf_flags::DELTA_REFLECTION | bsdf_flags::NULL_TRANSMISSION)
                                      : (bsdf_flags::DELTA_REFLECTION | bsdf_flags::DELTA_TRANSMISSION));
        for (TransportMode mode : {TransportMode::RADIANCE, TransportMode::IMPORTANCE})
          for (float c : cosines) {
            float3 wi = direction_from_cos_theta(c, 0.7f);
            DeltaReport r = check_delta_samples(probe, wi, ior, thin, reflectance, transmittance, mode);
            std::string context = probe.bsdf().name + " on " + std::string(device->backend_name()) +
                                  ", cos " + std::to_string(c) +
                                  (mode == TransportMode::RADIANCE ? ", radiance" : ", importance");
            EXPECT_EQ(r.mismatches, 0u) << context << ": " << r.first;
            expect_binomial(r, context);
          }
      }
}

TEST(Dielectric, WhiteFurnace) {
  // Importance transport: reflection and transmission weigh their factors
  // and the lobes are chosen by F, so the albedo is F r + (1 - F) t, which is
  // exactly 1 for white factors. Radiance transport scales transmission by
  // (n1 / n2)^2 (Mitsuba's convention): F r + (1 - F) t (n1 / n2)^2. The
  // coloured probes are those of the test above.
  for (Device *device : devices())
    for (const Interface &ior : interfaces)
      for (bool thin : {false, true}) {
        BsdfProbe &probe = cached_probe(*device, thin ? thin_dielectric(ior) : dielectric(ior));
        for (float c : {1.f, 0.5f, 1e-4f, -0.5f, -1e-4f}) {
          float3 wi = direction_from_cos_theta(c);
          double eta = ior.eta(), n1 = c < 0.f && !thin ? eta : 1.0, n2 = c < 0.f && !thin ? 1.0 : eta;
          double F = fresnel_reference(std::abs(c), n1, n2);
          if (thin)
            F = 2.0 * F / (1.0 + F);
          for (TransportMode mode : {TransportMode::IMPORTANCE, TransportMode::RADIANCE}) {
            double factor = !thin && mode == TransportMode::RADIANCE ? (n1 / n2) * (n1 / n2) : 1.0;
            Albedo a = albedo(probe, wi, 1 << 15, mode);
            for (int k = 0; k < 3; ++k) {
              double expected = F * reflectance[k] + (1.0 - F) * transmittance[k] * factor;
              EXPECT_NEAR(a.mean[k], expected, 5.0 * a.standard_error[k] + 1e-6)
                  << probe.bsdf().name << ", cos " << c << ", channel " << k
                  << (mode == TransportMode::RADIANCE ? ", radiance" : ", importance") << " on "
                  << device->backend_name();
            }
          }
        }
      }
  // White: every sample weighs exactly 1 in importance transport.
  for (const Interface &ior : interfaces)
    for (bool thin : {false, true}) {
      BsdfProbe &white = cached_probe(cpu(), thin ? thin_dielectric(ior, false) : dielectric(ior, false));
      for (float c : {1.f, 0.5f, 1e-4f, -0.5f, -1e-4f}) {
        Albedo a = albedo(white, direction_from_cos_theta(c), 1 << 15, TransportMode::IMPORTANCE);
        EXPECT_NEAR(a.mean[0], 1.0, 1e-6) << white.bsdf().name << ", cos " << c;
        EXPECT_LT(a.standard_error[0], 1e-7) << white.bsdf().name << ", cos " << c;
      }
    }
}

TEST(Dielectric, HasNoSmoothLobe) {
  BsdfProbe &probe = cached_probe(cpu(), dielectric({1.5, 1.0}));
  ChiSquareResult chi2 = chi_square(probe, direction_from_cos_theta(0.5f), size_t(1) << 14);
  EXPECT_EQ(chi2.histogram_samples, 0u) << chi2.summary;
  EXPECT_EQ(chi2.pdf_integral, 0.0);
  ConsistencyResult c = consistency(probe, 1 << 14);
  EXPECT_EQ(c.samples, 0u) << c.summary;
  EXPECT_GT(c.delta_samples, 0u) << c.summary;
}

TEST(Dielectric, NoNaNInfOrNegativeValues) {
  for (Device *device : devices())
    for (const Interface &ior : interfaces)
      for (bool thin : {false, true}) {
        if (!full_grid(*device) && ior.int_ior != 1.0001)
          continue; // elsewhere the nearly matched interface, the hardest
        BsdfProbe &probe = cached_probe(*device, thin ? thin_dielectric(ior) : dielectric(ior));
        RobustnessResult r = robustness(probe, full_grid(*device) ? 1000000 : 100000);
        EXPECT_TRUE(r.passed()) << r.summary << " on " << device->backend_name();
      }
}

TEST(Dielectric, NamedIorsAreMitsubas) {
  // int_ior and ext_ior by name (case-insensitive as in Mitsuba): diamond in
  // water reflects ((2.419 - 1.333) / (2.419 + 1.333))^2 at normal incidence.
  BsdfProbe &probe = cached_probe(cpu(), {"diamond in water", R"(<bsdf type="dielectric">
      <string name="int_ior" value="Diamond"/><string name="ext_ior" value="water"/></bsdf>)"});
  Interface ior{2.419, 1.3330};
  DeltaReport r = check_delta_samples(probe, direction_from_cos_theta(1.f), ior, false,
                                      float3{1.f, 1.f, 1.f}, float3{1.f, 1.f, 1.f},
                                      TransportMode::RADIANCE, 1 << 10);
  EXPECT_EQ(r.mismatches, 0u) << r.first;
  EXPECT_NEAR(r.expected_reflectance, std::pow((2.419 - 1.333) / (2.419 + 1.333), 2.0), 1e-7);
  // The defaults: bk7 (1.5046) in air (1.000277).
  BsdfProbe &defaults = cached_probe(cpu(), {"default dielectric", R"(<bsdf type="dielectric"/>)"});
  r = check_delta_samples(defaults, direction_from_cos_theta(0.5f), {1.5046, 1.000277}, false,
                          float3{1.f, 1.f, 1.f}, float3{1.f, 1.f, 1.f}, TransportMode::RADIANCE, 1 << 10);
  EXPECT_EQ(r.mismatches, 0u) << r.first;
  BsdfProbe &pane = cached_probe(cpu(), {"default thindielectric", R"(<bsdf type="thindielectric"/>)"});
  r = check_delta_samples(pane, direction_from_cos_theta(-0.5f), {1.5046, 1.000277}, true,
                          float3{1.f, 1.f, 1.f}, float3{1.f, 1.f, 1.f}, TransportMode::RADIANCE, 1 << 10);
  EXPECT_EQ(r.mismatches, 0u) << r.first;
}

TEST(Dielectric, BadIorsAreErrors) {
  auto load_error = [](const std::string &bsdf) -> std::string {
    try {
      auto scene = scene_from(R"(<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm">
        <integer name="width" value="1"/><integer name="height" value="1"/></film></sensor>
        <shape type="rectangle">)" + bsdf +
                              "</shape></scene>");
    } catch (const SceneError &e) {
      return e.what();
    }
    return "";
  };
  std::string unknown = load_error(R"(<bsdf type="dielectric"><string name="int_ior" value="unobtainium"/></bsdf>)");
  EXPECT_NE(unknown.find("unobtainium"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("bk7"), std::string::npos) << "the message lists the names: " << unknown;
  EXPECT_NE(unknown.find("carbon tetrachloride"), std::string::npos) << unknown;
  std::string negative = load_error(R"(<bsdf type="thindielectric"><float name="ext_ior" value="-1"/></bsdf>)");
  EXPECT_NE(negative.find("positive"), std::string::npos) << negative;
  std::string wrong_type = load_error(R"(<bsdf type="plastic"><rgb name="int_ior" value="1.5"/></bsdf>)");
  EXPECT_NE(wrong_type.find("int_ior"), std::string::npos) << wrong_type;
}
