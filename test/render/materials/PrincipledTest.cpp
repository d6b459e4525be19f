//===- PrincipledTest.cpp - principled and principledthin on every backend -----===//
//
// Against Mitsuba 3.9.1 (PrincipledMitsubaReference.inc, llvm_ad_rgb): eval
// and pdf of ten configurations, every lobe and parameter among them, at 48
// direction pairs each over the whole sphere, in both transport modes; the
// directional albedo (the furnace) from sampling at four incident angles,
// front and back, against Mitsuba's own sampling (agreement within 5
// combined standard errors, and at most 1 where Mitsuba's is).
//
// On their own: chi-square fits of the sampling against the pdf over a grid
// with the hard cases (roughness 0, i.e. alpha 1e-3, and 1; anisotropy 1,
// alpha 1:10; grazing cos 1e-4 and normal incidence; eta 1.0001, 1.5 and 3;
// from inside past the critical angle; both sides of the transmissive and
// thin models); eval / pdf consistency of every sample and reciprocity of
// the reflection; lobes compiled only where the scene gives them; no NaN,
// Inf or negative value over 10^6 random and degenerate inputs; located
// errors for bad parameters. The sampler mutations that must fail these
// chi-square configurations are in SamplerMutationTest.
//
//===----------------------------------------------------------------------===//

#include "materials/bsdf_harness.h"
#include "materials/probe_cache.h"
#include "support/render_support.h"

#include <luisa/render/base/material.h>
#include <luisa/render/base/scene.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

struct MitsubaAlbedo {
  int config;
  float cos_theta;
  double3 mean, standard_error;
};
#include "PrincipledMitsubaReference.inc"

std::string backend(Device &device) { return std::string{device.backend_name()}; }

void report(const std::string &what, Device &device) {
  std::printf("[ measured ] %s on %s\n", what.c_str(), backend(device).c_str());
}

/// The configurations the other backends run (the cpu runs all).
bool runs_on(Device &device, int config) { return full_grid(device) || config % 3 == 1; }

std::string principled(const std::string &plugin, const std::string &body) {
  return "<bsdf type=\"" + plugin + "\">" + body + "</bsdf>";
}
std::string number(const std::string &name, double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", v);
  return "<float name=\"" + name + "\" value=\"" + text + "\"/>";
}

struct ChiSquareCase {
  std::string name;
  std::string xml;
  std::vector<float> cosines; // whole-sphere chi_square
  /// local_chi_square around the mirror direction (or -wi for
  /// transmission) of half-width `radius`, or at grazing incidence in the
  /// window `grazing` above the mirror direction (MicrofacetTest's layout).
  std::vector<float> local_cosines = {};
  double radius = 0.0;
  bool local_transmission = false;
  Window grazing = {};
};

/// The chi-square grid; SamplerMutationTest runs its mutations on these.
/// Lobes at the poles (cos theta_i = +-1) must be wide enough for the
/// whole-sphere cells (roughness >= 0.4); roughness 0 (alpha 1e-3) and
/// index-matched transmission are tested in windows.
std::vector<ChiSquareCase> chi_square_cases() {
  const std::vector<float> front = {1.f, 0.5f, 1e-4f};
  const std::vector<float> both = {1.f, 0.5f, 1e-4f, -1.f, -0.5f, -1e-4f};
  return {
      {"principled default", principled("principled", ""), front},
      {"principled metallic", principled("principled", number("metallic", 0.6) +
                                                           "<rgb name=\"base_color\" value=\"0.9, 0.6, 0.3\"/>"),
       front},
      {"principled roughness 1 sheen flatness",
       principled("principled", number("roughness", 1) + number("sheen", 1) + number("sheen_tint", 0.5) +
                                    number("flatness", 0.7)),
       front},
      {"principled anisotropic 1 clearcoat",
       principled("principled", number("roughness", 0.4) + number("anisotropic", 1) + number("clearcoat", 1) +
                                    number("clearcoat_gloss", 0.5) + number("spec_tint", 0.6)),
       front},
      {"principled glass eta 1.5", principled("principled", number("roughness", 0.5) + number("spec_trans", 0.9) +
                                                                number("eta", 1.5)),
       both},
      {"principled glass eta 3 rough", principled("principled", number("roughness", 0.7) + number("spec_trans", 1) +
                                                                    number("eta", 3)),
       both},
      {"principled everything", principled("principled", number("roughness", 0.5) + number("anisotropic", 0.5) +
                                                             number("metallic", 0.3) + number("spec_trans", 0.5) +
                                                             number("spec_tint", 0.3) + number("sheen", 0.4) +
                                                             number("clearcoat", 0.7) + number("flatness", 0.2)),
       both},
      {"principled roughness 0 metallic", principled("principled", number("roughness", 0) + number("metallic", 0.6)),
       {}, {1.f, 0.5f}, 6e-3},
      {"principled roughness 0.1", principled("principled", number("roughness", 0.1) + number("metallic", 0.6)),
       {}, {1e-4f}, 0.0, false, {-2e-3, 2e-3, -1e-4, 0.06}},
      // Index-matched: transmission is a lobe of width ~1e-4 around -wi.
      {"principled glass eta 1.0001", principled("principled", number("roughness", 0.5) + number("spec_trans", 1) +
                                                                   number("eta", 1.0001)),
       {}, {0.8f, -0.5f}, 6e-4, true},
      {"principledthin default", principled("principledthin", ""), both},
      {"principledthin glass", principled("principledthin", number("roughness", 0.5) + number("spec_trans", 0.8) +
                                                                number("eta", 1.5)),
       both},
      {"principledthin anisotropic 1 roughness 1",
       principled("principledthin", number("roughness", 1) + number("anisotropic", 1) + number("spec_trans", 0.7) +
                                        number("sheen", 0.5) + number("flatness", 0.5) + number("diff_trans", 0.5)),
       both},
      {"principledthin roughness 0 eta 3 reflection",
       principled("principledthin", number("roughness", 0) + number("spec_trans", 0.5) + number("eta", 3) +
                                        number("diff_trans", 1.5)),
       {}, {1.f, 0.5f, -0.5f}, 6e-3},
      {"principledthin roughness 0 eta 3 transmission",
       principled("principledthin", number("roughness", 0) + number("spec_trans", 0.5) + number("eta", 3) +
                                        number("diff_trans", 1.5)),
       {}, {1.f, 0.5f, -0.5f}, 6e-3, true},
  };
}

} // namespace

// --- against Mitsuba ---------------------------------------------------------------

TEST(Principled, EvaluateAndPdfMatchMitsuba) {
  for (Device *device : devices())
    for (int config = 0; config < int(std::size(mitsuba_configs)); ++config) {
      if (!runs_on(*device, config))
        continue;
      std::string xml = mitsuba_configs[config];
      BsdfProbe &probe = cached_probe(*device, {"mitsuba config " + std::to_string(config), xml});
      std::vector<const MitsubaValue *> values;
      for (const MitsubaValue &v : mitsuba_values)
        if (v.config == config)
          values.push_back(&v);
      // Mitsuba's pdf from the back of an opaque principled is not 0 for a
      // BSDF that is (principled.cpp): ours is 0 there.
      bool opaque = xml.find("principledthin") == std::string::npos && xml.find("spec_trans") == std::string::npos;
      auto mitsuba_pdf = [opaque](const MitsubaValue &v, float pdf) { return opaque && v.wi.z < 0.f ? 0.f : pdf; };
      for (TransportMode mode : {TransportMode::RADIANCE, TransportMode::IMPORTANCE}) {
        bool radiance = mode == TransportMode::RADIANCE;
        auto [worst_f, worst_pdf] = compare_with_mitsuba(probe, values, mode, mitsuba_pdf);
        char text[300];
        std::snprintf(text, sizeof text, "Mitsuba config %d (%s transport): worst f error %.2e, pdf %.2e", config,
                      radiance ? "radiance" : "importance", worst_f, worst_pdf);
        report(text, *device);
        EXPECT_LT(worst_f, 2e-3) << text << "\n" << xml;
        EXPECT_LT(worst_pdf, 2e-3) << text << "\n" << xml;
      }
    }
}

TEST(Principled, WhiteFurnaceMatchesMitsubasSampling) {
  for (Device *device : devices())
    for (const MitsubaAlbedo &m : mitsuba_albedos) {
      if (!runs_on(*device, m.config))
        continue;
      BsdfProbe &probe = cached_probe(*device, {"mitsuba config " + std::to_string(m.config), mitsuba_configs[m.config]});
      size_t n = full_grid(*device) ? size_t(1) << 20 : size_t(1) << 18;
      Albedo a = albedo(probe, direction_from_cos_theta(m.cos_theta), n, TransportMode::RADIANCE);
      for (int c = 0; c < 3; ++c) {
        double sigma = std::hypot(a.standard_error[c], m.standard_error[c]);
        char text[300];
        std::snprintf(text, sizeof text, "config %d, cos %g, channel %d: albedo %.5f (Mitsuba %.5f), z %.2f",
                      m.config, m.cos_theta, c, a.mean[c], m.mean[c],
                      sigma > 0.0 ? (a.mean[c] - m.mean[c]) / sigma : 0.0);
        if (c == 0)
          report(text, *device);
        EXPECT_NEAR(a.mean[c], m.mean[c], 5.0 * sigma + 1e-6) << text << "\n" << mitsuba_configs[m.config];
        if (m.mean[c] <= 1.0)
          EXPECT_LE(a.mean[c], 1.0 + 5.0 * a.standard_error[c]) << text;
      }
    }
}

// --- on their own ---------------------------------------------------------------------

TEST(Principled, SamplingFitsThePdf) {
  std::vector<ChiSquareCase> cases = chi_square_cases();
  int tests = 0;
  for (const ChiSquareCase &c : cases)
    tests += int(c.cosines.size() + c.local_cosines.size());
  tests *= int(devices().size());
  const size_t samples = size_t(1) << 19;
  for (Device *device : devices())
    for (size_t k = 0; k < cases.size(); ++k) {
      const ChiSquareCase &c = cases[k];
      if (!full_grid(*device) && k % 4 != 3)
        continue;
      BsdfProbe &probe = cached_probe(*device, {c.name, c.xml});
      for (float cos_theta : c.cosines) {
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(cos_theta), samples, tests);
        report(r.summary, *device);
        EXPECT_TRUE(r.passed) << r.summary;
        EXPECT_TRUE(smooth_fraction_agrees(r, samples)) << "lobe probabilities: " << r.summary;
        // A sampler that returned no samples would pass vacuously.
        EXPECT_GT(r.histogram_samples, samples / 4) << r.summary;
      }
      for (float cos_theta : c.local_cosines) {
        float3 wi = direction_from_cos_theta(cos_theta);
        double3 center = c.local_transmission ? double3{-wi.x, -wi.y, -wi.z} : double3{-wi.x, -wi.y, wi.z};
        Window window = std::abs(cos_theta) < 0.01f ? c.grazing : Window{-c.radius, c.radius, -c.radius, c.radius};
        ChiSquareResult r = local_chi_square(probe, wi, center, window, samples, tests);
        report(r.summary, *device);
        EXPECT_TRUE(r.passed) << r.summary;
      }
    }
}

TEST(Principled, WeightsArePdfConsistentAndReflectionIsReciprocal) {
  for (Device *device : devices()) {
    std::vector<ChiSquareCase> cases = chi_square_cases();
    for (size_t k = 0; k < cases.size(); ++k) {
      if (!full_grid(*device) && k % 4 != 3)
        continue;
      BsdfProbe &probe = cached_probe(*device, {cases[k].name, cases[k].xml});
      ConsistencyResult c = consistency(probe, 1 << 15);
      EXPECT_TRUE(c.passed) << c.summary << " on " << backend(*device);
      double e = reciprocity_error(probe, 1 << 12);
      report(c.summary + ", reciprocity error " + std::to_string(e), *device);
      // An index-matched interface reflects F ~ 1e-9, itself a cancellation
      // in float32 (cos_i - eta cos_t), different from either side.
      bool matched = cases[k].name.find("1.0001") != std::string::npos;
      EXPECT_LT(e, matched ? 2e-3 : 1e-4) << cases[k].name << " on " << backend(*device);
    }
  }
}

TEST(Principled, TotalInternalReflectionFromInside) {
  // From inside a smooth-ish glass past the critical angle (cos 0.943 for
  // eta 3) nothing is transmitted: every sample reflects and stays inside.
  BsdfProbe &probe = cached_probe(cpu(), {"principled glass eta 3 smooth",
                                          principled("principled", number("roughness", 0.05) +
                                                                       number("spec_trans", 1) + number("eta", 3))});
  std::vector<float3> wi(4096, direction_from_cos_theta(-0.3f));
  std::vector<float> u_lobe(wi.size());
  std::vector<float2> u(wi.size());
  for (size_t i = 0; i < wi.size(); ++i) {
    u_lobe[i] = (i + 0.5f) / float(wi.size());
    u[i] = float2{std::fmod(i * 0.618034f, 1.f), std::fmod(i * 0.754878f, 1.f)};
  }
  std::vector<BsdfProbe::Sample> s = probe.sample(wi, u_lobe, u);
  size_t transmitted = 0, reflected = 0;
  for (const BsdfProbe::Sample &x : s) {
    if (x.pdf <= 0.f)
      continue;
    (x.wo.z > 0.f ? transmitted : reflected)++;
  }
  EXPECT_EQ(transmitted, 0u);
  EXPECT_GT(reflected, wi.size() / 2);
}

TEST(Principled, LobesCompileOnlyWhereGiven) {
  auto material = [](const std::string &xml) {
    std::unique_ptr<Scene> scene =
        scene_from("<scene version=\"3.0.0\"><sensor type=\"perspective\"/><shape type=\"sphere\">" + xml +
                   "</shape></scene>");
    const Material *m = scene->instances().at(0).material;
    return std::make_pair(m->model(), m->flags());
  };
  auto [plain, plain_flags] = material(principled("principled", number("sheen", 0)));
  EXPECT_EQ(plain, "principled[]");
  EXPECT_EQ(plain_flags, bsdf_flags::DIFFUSE_REFLECTION | bsdf_flags::GLOSSY_REFLECTION);
  auto [glass, glass_flags] = material(principled("principled", number("spec_trans", 0.5) + number("clearcoat", 1)));
  EXPECT_EQ(glass, "principled[spec_trans,clearcoat]");
  EXPECT_TRUE(glass_flags & bsdf_flags::GLOSSY_TRANSMISSION);
  auto [thin, thin_flags] = material(principled("principledthin", ""));
  EXPECT_EQ(thin, "principledthin[]");
  EXPECT_EQ(thin_flags, bsdf_flags::DIFFUSE_REFLECTION);
  auto [sheet, sheet_flags] = material(principled("principledthin", number("diff_trans", 1) + number("spec_trans", 0.3)));
  EXPECT_EQ(sheet, "principledthin[spec_trans,diff_trans]");
  EXPECT_EQ(sheet_flags, bsdf_flags::DIFFUSE_REFLECTION | bsdf_flags::DIFFUSE_TRANSMISSION |
                             bsdf_flags::GLOSSY_REFLECTION | bsdf_flags::GLOSSY_TRANSMISSION);
}

TEST(Principled, NoNaNInfOrNegativeValues) {
  std::vector<ChiSquareCase> cases = chi_square_cases();
  for (Device *device : devices())
    for (size_t k = 0; k < cases.size(); ++k) {
      if (!full_grid(*device) && k % 4 != 3)
        continue;
      BsdfProbe &probe = cached_probe(*device, {cases[k].name, cases[k].xml});
      RobustnessResult r = robustness(probe, full_grid(*device) ? 1000000 : 100000);
      EXPECT_TRUE(r.passed()) << cases[k].name << ": " << r.summary << " on " << backend(*device);
    }
}

TEST(Principled, BadParametersAreLocatedErrors) {
  struct Bad {
    const char *xml;
    const char *message;
  };
  const Bad bad[] = {
      {R"(<bsdf type="principled"><float name="eta" value="1.5"/><float name="specular" value="0.5"/></bsdf>)",
       "either eta or specular"},
      {R"(<bsdf type="principled"><float name="eta" value="-1"/></bsdf>)", "index of refraction"},
      {R"(<bsdf type="principled"><float name="clearcoat_sampling_rate" value="-1"/></bsdf>)", "sampling rate"},
      {R"(<bsdf type="principledthin"><float name="diffuse_transmittance_sampling_rate" value="-2"/></bsdf>)",
       "sampling rate"},
  };
  for (const Bad &b : bad) {
    try {
      std::unique_ptr<Scene> scene = scene_from(std::string{"<scene version=\"3.0.0\">\n<shape type=\"sphere\">"} +
                                                b.xml + "</shape></scene>");
      ADD_FAILURE() << "no error for " << b.xml;
    } catch (const SceneError &e) {
      std::string what = e.what();
      EXPECT_NE(what.find(b.message), std::string::npos) << what;
      EXPECT_NE(what.find(":2:"), std::string::npos) << "not located on line 2: " << what;
    }
  }
}
