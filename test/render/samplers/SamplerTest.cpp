//===- SamplerTest.cpp - the sample generators ----------------------------------===//
//
// Samples drawn in a kernel, one pixel sample per thread: every sampler is
// uniform over the pixels' samples (chi-square over a histogram of each
// dimension), and each keeps its promise within a pixel: stratified puts one
// sample in each stratum, multijitter also in each 1-D stratum of both
// axes, ldsampler's points form a (0, 2)-net in base 2 (one point in every
// elementary interval of the sample count's area), in every dimension.
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

constexpr uint32_t pixels = 256, spp = 64, dimensions = 6; // 3 of 1-D, 3 of 2-D, interleaved

/// Samples [pixel][sample][dimension] as float2 (1-D ones in x).
std::vector<float2> draw(const std::string &type) {
  std::string xml = R"(<scene version="3.0.0">
  <sensor type="perspective"><sampler type=")" + type +
                    R"("><integer name="sample_count" value=")" + std::to_string(spp) +
                    R"("/></sampler></sensor>
  <shape type="rectangle"><emitter type="area"/></shape>
</scene>)";
  std::unique_ptr<Scene> scene = scene_from(xml);
  const render::Sampler *sampler = scene->camera()->sampler();
  EXPECT_EQ(sampler->sample_count(), spp);
  Buffer<float2> out = cpu().create_buffer<float2>(pixels * spp * dimensions);
  Kernel2D k = [&](BufferVar<float2> samples) {
    UInt pixel = dispatch_id().x, s = dispatch_id().y;
    std::unique_ptr<device::SamplerState> state = sampler->start(make_uint2(pixel % 16u, pixel / 16u), s);
    UInt base = (pixel * spp + s) * dimensions;
    for (uint32_t d = 0; d < dimensions; ++d) {
      if (d % 2 == 0)
        samples.write(base + d, make_float2(state->next_1d(), 0.f));
      else
        samples.write(base + d, state->next_2d());
    }
  };
  auto shader = cpu().compile(k);
  std::vector<float2> host(pixels * spp * dimensions);
  Stream stream = cpu().create_stream();
  stream << shader(out.view()).dispatch(pixels, spp) << out.copy_to(host.data()) << synchronize();
  return host;
}

/// Chi-square of counts against a uniform expectation, as a z-score
/// (Wilson-Hilferty) so that one bound fits every bin count.
double chi_square_z(const std::vector<int> &counts, double expected) {
  double chi2 = 0.0;
  for (int c : counts)
    chi2 += (c - expected) * (c - expected) / expected;
  double k = double(counts.size() - 1);
  return (std::cbrt(chi2 / k) - (1.0 - 2.0 / (9.0 * k))) / std::sqrt(2.0 / (9.0 * k));
}

void expect_uniform(const std::vector<float2> &samples, const std::string &type) {
  for (uint32_t d = 0; d < dimensions; ++d) {
    bool two_d = d % 2 == 1;
    const int bins = 16;
    std::vector<int> counts(two_d ? bins * bins : bins, 0);
    for (uint32_t p = 0; p < pixels; ++p)
      for (uint32_t s = 0; s < spp; ++s) {
        float2 v = samples[(p * spp + s) * dimensions + d];
        ASSERT_GE(v.x, 0.f);
        ASSERT_LT(v.x, 1.f);
        ASSERT_GE(v.y, 0.f);
        ASSERT_LT(v.y, 1.f);
        int bx = int(v.x * bins), by = int(v.y * bins);
        counts[two_d ? by * bins + bx : bx]++;
      }
    double z = chi_square_z(counts, double(pixels * spp) / counts.size());
    // Stratified samplers are far more uniform than chance (z << 0).
    EXPECT_LT(z, 4.0) << type << " dimension " << d;
  }
}

/// One sample per cell of a cx x cy grid, in each pixel and 2-D dimension.
void expect_one_per_cell(const std::vector<float2> &samples, uint32_t cx, uint32_t cy,
                         const std::string &what) {
  for (uint32_t p = 0; p < pixels; ++p)
    for (uint32_t d = 1; d < dimensions; d += 2) {
      std::vector<int> counts(cx * cy, 0);
      for (uint32_t s = 0; s < spp; ++s) {
        float2 v = samples[(p * spp + s) * dimensions + d];
        counts[uint32_t(v.y * cy) * cx + uint32_t(v.x * cx)]++;
      }
      for (int c : counts)
        ASSERT_EQ(c, 1) << what << " " << cx << "x" << cy << ", pixel " << p << ", dimension " << d;
    }
}

void expect_stratified_1d(const std::vector<float2> &samples, const std::string &what) {
  for (uint32_t p = 0; p < pixels; ++p)
    for (uint32_t d = 0; d < dimensions; d += 2) {
      std::vector<int> counts(spp, 0);
      for (uint32_t s = 0; s < spp; ++s)
        counts[uint32_t(samples[(p * spp + s) * dimensions + d].x * spp)]++;
      for (int c : counts)
        ASSERT_EQ(c, 1) << what << ": 1-D dimension " << d << " of pixel " << p;
    }
}

} // namespace

TEST(Sampler, IndependentIsUniform) { expect_uniform(draw("independent"), "independent"); }

TEST(Sampler, StratifiedHasOneSamplePerStratum) {
  std::vector<float2> s = draw("stratified");
  expect_uniform(s, "stratified");
  expect_one_per_cell(s, 8, 8, "stratified");
  expect_stratified_1d(s, "stratified");
}

TEST(Sampler, MultijitterIsStratifiedInTwoAndOneDimensions) {
  std::vector<float2> s = draw("multijitter");
  expect_uniform(s, "multijitter");
  expect_one_per_cell(s, 8, 8, "multijitter");
  expect_one_per_cell(s, 64, 1, "multijitter");
  expect_one_per_cell(s, 1, 64, "multijitter");
  expect_stratified_1d(s, "multijitter");
}

TEST(Sampler, LowDiscrepancyPointsAreA02Net) {
  std::vector<float2> s = draw("ldsampler");
  expect_uniform(s, "ldsampler");
  for (uint32_t cx = 1; cx <= spp; cx *= 2)
    expect_one_per_cell(s, cx, spp / cx, "ldsampler");
  expect_stratified_1d(s, "ldsampler");
}

TEST(Sampler, CountsAreRoundedAsTheSamplerNeeds) {
  auto count = [](const std::string &type, int n) {
    std::string xml = R"(<scene version="3.0.0"><sensor type="perspective"><sampler type=")" +
                      type + R"("><integer name="sample_count" value=")" + std::to_string(n) +
                      R"("/></sampler></sensor></scene>)";
    return scene_from(xml)->camera()->sampler()->sample_count();
  };
  EXPECT_EQ(count("independent", 10), 10u);
  EXPECT_EQ(count("stratified", 10), 16u);
  EXPECT_EQ(count("multijitter", 10), 12u);
  EXPECT_EQ(count("ldsampler", 10), 16u);
}
