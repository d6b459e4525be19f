//===- BasicMaterialTest.cpp - diffuse, conductor and twosided on every backend ===//
//
// The BSDF harness (bsdf_harness.h) on the first materials: chi-square fits
// of the sampling at normal, oblique and grazing incidence, eval / pdf
// consistency, reciprocity, the white furnace against the closed forms
// (Lambert: the reflectance; a conductor with F = 1: one), both sides of
// twosided, and robustness over a million random and degenerate inputs.
//
//===----------------------------------------------------------------------===//

#include "materials/bsdf_harness.h"
#include "support/render_support.h"

#include <gtest/gtest.h>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

const BsdfUnderTest diffuse{"diffuse", R"(<bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.8"/></bsdf>)"};
const BsdfUnderTest white{"white diffuse", R"(<bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf>)"};
const BsdfUnderTest mirror{"conductor none", R"(<bsdf type="conductor"/>)"};
const BsdfUnderTest gold_like{"conductor eta/k",
                              R"(<bsdf type="conductor"><rgb name="eta" value="0.2, 0.4, 1.4"/>
                                   <rgb name="k" value="3.6, 2.4, 1.8"/></bsdf>)"};
const BsdfUnderTest two_sided{"twosided diffuse",
                              R"(<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf></bsdf>)"};
const BsdfUnderTest two_faced{"twosided diffuse/conductor",
                              R"(<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.3"/></bsdf>
                                   <bsdf type="conductor"/></bsdf>)"};

} // namespace

TEST(BasicMaterials, SamplingFitsThePdfOnEveryBackend) {
  const float cosines[] = {1.f, 0.5f, 1e-4f};
  const BsdfUnderTest *smooth[] = {&diffuse, &two_sided, &two_faced};
  int tests = int(std::size(cosines) * std::size(smooth) + 2) * int(devices().size());
  for (Device *device : devices())
    for (const BsdfUnderTest *bsdf : smooth) {
      BsdfProbe &probe = test::probe(*device, *bsdf);
      for (float c : cosines) {
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(c), size_t(1) << 19, tests);
        std::printf("[ measured ] %s on %s\n", r.summary.c_str(), std::string(device->backend_name()).c_str());
        EXPECT_TRUE(r.passed) << r.summary;
      }
      if (bsdf != &diffuse) {
        // From below: twosided mirrors the back (the second BSDF, if any).
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(-0.6f), size_t(1) << 19, tests);
        std::printf("[ measured ] %s on %s (from below)\n", r.summary.c_str(),
                    std::string(device->backend_name()).c_str());
        if (bsdf == &two_faced)
          EXPECT_EQ(r.histogram_samples, 0u) << "the back is a mirror: only delta samples";
        else
          EXPECT_TRUE(r.passed) << r.summary;
      }
    }
}

TEST(BasicMaterials, WeightsArePdfConsistentAndReciprocal) {
  for (Device *device : devices())
    for (const BsdfUnderTest *bsdf : {&diffuse, &mirror, &gold_like, &two_sided, &two_faced}) {
      BsdfProbe &probe = test::probe(*device, *bsdf);
      ConsistencyResult c = consistency(probe, 1 << 15);
      EXPECT_TRUE(c.passed) << c.summary << " on " << device->backend_name();
      double e = reciprocity_error(probe, 1 << 12);
      EXPECT_LT(e, 1e-5) << bsdf->name << " on " << device->backend_name();
    }
}

TEST(BasicMaterials, WhiteFurnace) {
  for (Device *device : devices()) {
    BsdfProbe &lambert = test::probe(*device, diffuse);
    for (float c : {1.f, 0.3f, 1e-4f}) {
      Albedo a = albedo(lambert, direction_from_cos_theta(c), 1 << 16);
      const double expected[3] = {0.2, 0.5, 0.8};
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(a.mean[k], expected[k], 1e-5) << "diffuse, cos " << c << ", channel " << k;
    }
    BsdfProbe &white_lambert = test::probe(*device, white);
    Albedo w = albedo(white_lambert, direction_from_cos_theta(0.7f), 1 << 16);
    EXPECT_NEAR(w.mean[0], 1.0, 1e-6);
    // From below a one-sided diffuse surface reflects nothing.
    EXPECT_EQ(albedo(white_lambert, direction_from_cos_theta(-0.7f), 1 << 10).mean[0], 0.0);
    BsdfProbe &perfect = test::probe(*device, mirror);
    for (float c : {1.f, 0.3f, 1e-4f})
      EXPECT_NEAR(albedo(perfect, direction_from_cos_theta(c), 1 << 10).mean[1], 1.0, 1e-6)
          << "conductor none, cos " << c;
    BsdfProbe &twice = test::probe(*device, two_sided);
    EXPECT_NEAR(albedo(twice, direction_from_cos_theta(-0.4f), 1 << 12).mean[0], 0.7, 1e-5);
  }
}

TEST(BasicMaterials, NoNaNInfOrNegativeValues) {
  for (Device *device : devices())
    for (const BsdfUnderTest *bsdf : {&diffuse, &mirror, &gold_like, &two_sided, &two_faced}) {
      BsdfProbe &probe = test::probe(*device, *bsdf);
      RobustnessResult r = robustness(probe, 1000000);
      EXPECT_TRUE(r.passed()) << r.summary << " on " << device->backend_name();
    }
}
