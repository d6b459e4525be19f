//===- MaskBlendTest.cpp - mask, null and blendbsdf on every backend -----------===//
//
// The BSDFs that combine others: `mask` (opacity and a null lobe), `null`,
// and `blendbsdf`. Chi-square fits of their smooth parts (a mask's pdf
// integrates to its opacity times the nested BSDF's smooth part), also
// from below through twosided (the leaves of Mitsuba's test scenes) and of
// blends of smooth and delta BSDFs; eval / pdf consistency (for blends
// this checks the mixture weighting of a sample against both BSDFs);
// evaluate against the components; the null lobe's direction, weight and
// probability; scalar textures as Mitsuba's eval_1 reads them (a bitmap's
// luminance, a constant's mean); furnaces; robustness; the errors.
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

const char *diffuse_xml = R"(<bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.8"/></bsdf>)";
const char *rough_xml = R"(<bsdf type="roughdiffuse"><float name="alpha" value="1"/><rgb name="reflectance" value="0.9"/></bsdf>)";
const char *plastic_xml = R"(<bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.3, 0.4, 0.5"/></bsdf>)";

const BsdfUnderTest masked_diffuse{"mask 0.3 (diffuse)",
                                   std::string(R"(<bsdf type="mask"><float name="opacity" value="0.3"/>)") +
                                       diffuse_xml + "</bsdf>"};
const BsdfUnderTest masked_plastic{"mask 0.7 (plastic)",
                                   std::string(R"(<bsdf type="mask"><float name="opacity" value="0.7"/>)") +
                                       plastic_xml + "</bsdf>"};
const BsdfUnderTest masked_leaf{"mask 0.6 (twosided diffuse)",
                                R"(<bsdf type="mask"><float name="opacity" value="0.6"/>
                                     <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.8, 0.1"/></bsdf></bsdf></bsdf>)"};
const BsdfUnderTest smooth_blend{"blendbsdf 0.3 (diffuse, roughdiffuse)",
                                 std::string(R"(<bsdf type="blendbsdf"><float name="weight" value="0.3"/>)") +
                                     diffuse_xml + rough_xml + "</bsdf>"};
const BsdfUnderTest layered_blend{"blendbsdf 0.6 (plastic, diffuse)",
                                  std::string(R"(<bsdf type="blendbsdf"><float name="weight" value="0.6"/>)") +
                                      plastic_xml + diffuse_xml + "</bsdf>"};
const BsdfUnderTest glass_blend{"blendbsdf texture (dielectric, roughdiffuse)",
                                std::string(R"(<bsdf type="blendbsdf">
                                    <texture name="weight" type="checkerboard"><float name="color0" value="0.45"/><float name="color1" value="0.45"/></texture>
                                    <bsdf type="dielectric"/>)") + rough_xml + "</bsdf>"};
const BsdfUnderTest null_bsdf{"null", R"(<bsdf type="null"/>)"};

std::string load_error(const std::string &bsdf) {
  try {
    auto scene = scene_from(R"(<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm">
        <integer name="width" value="1"/><integer name="height" value="1"/></film></sensor>
        <shape type="rectangle">)" + bsdf +
                            "</shape></scene>");
  } catch (const SceneError &e) {
    return e.what();
  }
  return "";
}

std::vector<float3> random_upper(size_t n, uint64_t seed) {
  std::mt19937_64 rng{seed};
  UnitUniform<float> u;
  std::vector<float3> v(n);
  for (float3 &d : v)
    d = direction_from_cos_theta(u(rng), 6.2831853f * u(rng));
  return v;
}

} // namespace

TEST(MaskAndBlend, SamplingFitsThePdfOnEveryBackend) {
  // Where the nested lobes do not depend on the incident direction (diffuse,
  // roughdiffuse's cosine sampling, a blend's weight) one incidence suffices;
  // plastics at normal, oblique and grazing incidence.
  const std::vector<float> all = {1.f, 0.5f, 1e-4f}, oblique = {0.5f}, grazing = {1e-4f};
  const std::pair<const BsdfUnderTest *, const std::vector<float> *> smooth[] = {
      {&masked_diffuse, &oblique}, {&masked_plastic, &all},  {&masked_leaf, &grazing},
      {&smooth_blend, &oblique},   {&layered_blend, &all},   {&glass_blend, &oblique}};
  // On the other backends than cpu: the leaf from below, the two blends
  // with delta lobes at oblique incidence.
  auto cosines_of = [&](const BsdfUnderTest *bsdf, const std::vector<float> *cosines, bool full) {
    if (full)
      return *cosines;
    return bsdf == &layered_blend || bsdf == &glass_blend ? oblique : std::vector<float>{};
  };
  int tests = 0;
  for (Device *device : devices()) {
    tests += 1; // the leaf from below
    for (const auto &[bsdf, cosines] : smooth)
      tests += int(cosines_of(bsdf, cosines, full_grid(*device)).size());
  }
  for (Device *device : devices())
    for (const auto &[bsdf, cosines] : smooth) {
      std::vector<float> which = cosines_of(bsdf, cosines, full_grid(*device));
      if (which.empty() && bsdf != &masked_leaf)
        continue;
      BsdfProbe &probe = cached_probe(*device, *bsdf);
      for (float c : which) {
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(c), size_t(1) << 19, tests);
        std::printf("[ measured ] %s on %s\n", r.summary.c_str(),
                    std::string(device->backend_name()).c_str());
        EXPECT_TRUE(r.passed) << r.summary;
        EXPECT_TRUE(smooth_fraction_agrees(r, size_t(1) << 19)) << "lobe probabilities: " << r.summary;
      }
      if (bsdf == &masked_leaf) {
        // From below through twosided: the back of the leaf.
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(-0.6f), size_t(1) << 19, tests);
        std::printf("[ measured ] %s on %s (from below)\n", r.summary.c_str(),
                    std::string(device->backend_name()).c_str());
        EXPECT_TRUE(r.passed) << r.summary;
        EXPECT_TRUE(smooth_fraction_agrees(r, size_t(1) << 19)) << "lobe probabilities: " << r.summary;
        EXPECT_NEAR(r.pdf_integral, 0.6, 1e-3) << "the opacity";
      }
    }
}

TEST(MaskAndBlend, WeightsArePdfConsistentAndReciprocal) {
  for (Device *device : devices())
    for (const BsdfUnderTest *bsdf :
         {&masked_diffuse, &masked_plastic, &masked_leaf, &smooth_blend, &layered_blend, &glass_blend}) {
      BsdfProbe &probe = cached_probe(*device, *bsdf);
      ConsistencyResult c = consistency(probe, 1 << 15);
      EXPECT_TRUE(c.passed) << c.summary << " on " << device->backend_name();
      double e = reciprocity_error(probe, 1 << 12);
      EXPECT_LT(e, 1e-4) << bsdf->name << " on " << device->backend_name();
    }
}

TEST(MaskAndBlend, EvaluateIsTheWeightedComponents) {
  Device &device = cpu();
  BsdfProbe &diffuse = cached_probe(device, {"diffuse", diffuse_xml});
  BsdfProbe &rough = cached_probe(device, {"roughdiffuse", rough_xml});
  BsdfProbe &plastic = cached_probe(device, {"plastic", plastic_xml});
  BsdfProbe &mask = cached_probe(device, masked_plastic);
  BsdfProbe &blend = cached_probe(device, smooth_blend);
  BsdfProbe &layered = cached_probe(device, layered_blend);
  std::vector<float3> wi = random_upper(512, 1), wo = random_upper(512, 2);
  auto d = diffuse.evaluate(wi, wo), r = rough.evaluate(wi, wo), p = plastic.evaluate(wi, wo);
  auto m = mask.evaluate(wi, wo), b = blend.evaluate(wi, wo), l = layered.evaluate(wi, wo);
  for (size_t i = 0; i < wi.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(m[i].f[k], 0.7 * p[i].f[k], 1e-6);
      EXPECT_NEAR(b[i].f[k], 0.7 * d[i].f[k] + 0.3 * r[i].f[k], 1e-6);
      EXPECT_NEAR(l[i].f[k], 0.4 * p[i].f[k] + 0.6 * d[i].f[k], 1e-6);
    }
    EXPECT_NEAR(m[i].pdf, 0.7 * p[i].pdf, 1e-6);
    EXPECT_NEAR(b[i].pdf, 0.7 * d[i].pdf + 0.3 * r[i].pdf, 1e-6);
    EXPECT_NEAR(l[i].pdf, 0.4 * p[i].pdf + 0.6 * d[i].pdf, 1e-6);
  }
  EXPECT_EQ(mask.flags(), bsdf_flags::DELTA_REFLECTION | bsdf_flags::DIFFUSE_REFLECTION |
                              bsdf_flags::NULL_TRANSMISSION);
  EXPECT_EQ(blend.flags(), bsdf_flags::DIFFUSE_REFLECTION | bsdf_flags::GLOSSY_REFLECTION);
}

TEST(MaskAndBlend, NullLobesPassStraightThrough) {
  for (Device *device : devices()) {
    // The null BSDF: always through, weight 1.
    BsdfProbe &null = cached_probe(*device, null_bsdf);
    EXPECT_EQ(null.flags(), bsdf_flags::NULL_TRANSMISSION);
    std::vector<float3> wi = random_upper(256, 3);
    for (float3 &w : wi)
      w.z = -w.z * 0.5f + 0.25f; // both sides
    auto s = null.sample(wi, std::vector<float>(wi.size(), 0.3f),
                         std::vector<float2>(wi.size(), float2{0.2f, 0.9f}));
    for (size_t i = 0; i < wi.size(); ++i) {
      EXPECT_EQ(s[i].lobe, bsdf_flags::NULL_TRANSMISSION);
      EXPECT_EQ(s[i].wo.x, -wi[i].x);
      EXPECT_EQ(s[i].wo.z, -wi[i].z);
      EXPECT_EQ(s[i].pdf, 1.f);
      EXPECT_EQ(s[i].weight.y, 1.f);
      EXPECT_EQ(s[i].eta, 1.f);
    }
    auto e = null.evaluate(wi, wi);
    EXPECT_EQ(e[0].f.x, 0.f);
    EXPECT_EQ(e[0].pdf, 0.f);
    // A mask: through with probability 1 - opacity. The opacity of a
    // texture is Mitsuba's eval_1: a constant's channel mean (0.5 here), a
    // non-constant texture's luminance (0.4579 here).
    for (bool textured : {false, true}) {
      std::string opacity =
          textured ? R"(<texture name="opacity" type="checkerboard"><rgb name="color0" value="0.2, 0.5, 0.8"/>
                        <rgb name="color1" value="0.2, 0.5, 0.8"/></texture>)"
                   : R"(<rgb name="opacity" value="0.2, 0.5, 0.8"/>)";
      BsdfProbe &mask = cached_probe(*device, {"mask", "<bsdf type=\"mask\">" + opacity + diffuse_xml + "</bsdf>"});
      double o = textured ? 0.212671 * 0.2 + 0.715160 * 0.5 + 0.072169 * 0.8 : 0.5;
      float3 w = direction_from_cos_theta(0.6f);
      size_t n = 1 << 16, through = 0;
      SampleInputs inputs = uniform_sample_inputs(n, 4);
      auto samples = mask.sample(std::vector<float3>(n, w), inputs.u_lobe, inputs.u);
      for (const auto &x : samples)
        if (x.lobe == bsdf_flags::NULL_TRANSMISSION) {
          ++through;
          EXPECT_EQ(x.wo.z, -w.z);
          EXPECT_NEAR(x.pdf, 1.0 - o, 1e-6);
          EXPECT_EQ(x.weight.x, 1.f);
        } else {
          EXPECT_EQ(x.lobe, bsdf_flags::DIFFUSE_REFLECTION);
        }
      double sigma = std::sqrt(n * o * (1 - o));
      EXPECT_NEAR(double(through), n * (1.0 - o), 5.0 * sigma) << (textured ? "texture" : "constant");
    }
  }
}

TEST(MaskAndBlend, WhiteFurnace) {
  for (Device *device : devices()) {
    // A white diffuse half-masked: everything comes back or passes through.
    BsdfProbe &white_mask = cached_probe(*device, {"mask (white)", R"(<bsdf type="mask"><float name="opacity" value="0.35"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf></bsdf>)"});
    BsdfProbe &null = cached_probe(*device, null_bsdf);
    BsdfProbe &mirror_blend = cached_probe(*device, {"blend (white diffuse, mirror)", R"(<bsdf type="blendbsdf">
        <float name="weight" value="0.4"/><bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf>
        <bsdf type="conductor"/></bsdf>)"});
    BsdfProbe &grey_blend = cached_probe(*device, {"blend (diffuse 0.2, diffuse 0.8)", R"(<bsdf type="blendbsdf">
        <float name="weight" value="0.25"/><bsdf type="diffuse"><rgb name="reflectance" value="0.2"/></bsdf>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf></bsdf>)"});
    for (float c : full_grid(*device) ? std::vector<float>{1.f, 0.5f, 1e-4f} : std::vector<float>{1e-4f}) {
      float3 wi = direction_from_cos_theta(c);
      for (BsdfProbe *p : {&white_mask, &null, &mirror_blend}) {
        Albedo a = albedo(*p, wi, 1 << 16, TransportMode::IMPORTANCE);
        EXPECT_NEAR(a.mean[1], 1.0, 1e-5) << p->bsdf().name << ", cos " << c << " on "
                                          << device->backend_name();
      }
      Albedo g = albedo(grey_blend, wi, 1 << 16, TransportMode::IMPORTANCE);
      EXPECT_NEAR(g.mean[0], 0.75 * 0.2 + 0.25 * 0.8, 1e-5) << "cos " << c;
      Albedo m = albedo(white_mask, direction_from_cos_theta(-c), 1 << 12, TransportMode::IMPORTANCE);
      EXPECT_NEAR(m.mean[0], 0.65, 5.0 * m.standard_error[0] + 1e-6) << "from below only the null lobe";
    }
  }
}

TEST(MaskAndBlend, NoNaNInfOrNegativeValues) {
  const BsdfUnderTest extremes[] = {
      {"mask 0", std::string(R"(<bsdf type="mask"><float name="opacity" value="0"/>)") + plastic_xml + "</bsdf>"},
      {"mask 1", std::string(R"(<bsdf type="mask"><float name="opacity" value="1"/>)") + plastic_xml + "</bsdf>"},
      {"blend 0", std::string(R"(<bsdf type="blendbsdf"><float name="weight" value="0"/>)") + plastic_xml +
                      rough_xml + "</bsdf>"},
      {"blend 1", std::string(R"(<bsdf type="blendbsdf"><float name="weight" value="1"/>)") + plastic_xml +
                      rough_xml + "</bsdf>"},
  };
  for (Device *device : devices()) {
    std::vector<const BsdfUnderTest *> all{&masked_leaf, &glass_blend, &null_bsdf};
    if (full_grid(*device)) {
      all.push_back(&masked_diffuse);
      all.push_back(&layered_blend);
      for (const BsdfUnderTest &b : extremes)
        all.push_back(&b);
    }
    for (const BsdfUnderTest *bsdf : all) {
      BsdfProbe &probe = cached_probe(*device, *bsdf);
      RobustnessResult r = robustness(probe, full_grid(*device) ? 1000000 : 100000);
      EXPECT_TRUE(r.passed()) << r.summary << " on " << device->backend_name();
    }
  }
}

TEST(MaskAndBlend, NestingErrors) {
  EXPECT_NE(load_error(R"(<bsdf type="mask"/>)").find("exactly one nested BSDF"), std::string::npos);
  EXPECT_NE(load_error(std::string(R"(<bsdf type="mask">)") + diffuse_xml + diffuse_xml + "</bsdf>")
                .find("exactly one nested BSDF"),
            std::string::npos);
  EXPECT_NE(load_error(std::string(R"(<bsdf type="blendbsdf"><float name="weight" value="0.5"/>)") +
                       diffuse_xml + "</bsdf>")
                .find("two nested BSDFs"),
            std::string::npos);
  EXPECT_NE(load_error(std::string(R"(<bsdf type="blendbsdf">)") + diffuse_xml + diffuse_xml + "</bsdf>")
                .find("weight"),
            std::string::npos);
  EXPECT_EQ(load_error(R"(<bsdf type="null"/>)"), "");
  EXPECT_NE(load_error(R"(<bsdf type="null"><float name="opacity" value="1"/></bsdf>)"), "")
      << "null takes no parameters";
}
