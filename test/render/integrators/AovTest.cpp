//===- AovTest.cpp - the aov, moment and direct integrators ---------------------===//
//
// Arbitrary output variables of a known plane (depth, position, normals,
// UV, indices) are exact; the moment integrator's second moments are the
// squares' means (so m2 >= mean^2, equality where a pixel is noise free);
// the direct integrator's emitter and BSDF samples estimate the same
// direct lighting as the path tracer at max_depth 2.
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>

using namespace luisa;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

std::string plane_scene(const std::string &integrator) {
  // A square of side 4 facing the camera at distance 3 fills the central
  // half of an orthographic view of [-4, 4]^2 (16x16 pixels).
  return R"(<scene version="3.0.0">
  )" + integrator + R"(
  <sensor type="orthographic">
    <transform name="to_world"><scale value="4"/><lookat origin="0, 0, -3" target="0, 0, 0" up="0, 1, 0"/></transform>
    <float name="near_clip" value="0.5"/>
    <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/>
      <rfilter type="box"/></film>
  </sensor>
  <shape type="rectangle">
    <transform name="to_world"><scale value="2"/><rotate y="1" angle="180"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.4, 0.6"/></bsdf>
  </shape>
  <shape type="sphere"><point name="center" x="0" y="0" z="-10"/><float name="radius" value="1"/>
    <emitter type="area"><rgb name="radiance" value="4"/></emitter></shape>
</scene>)";
}

} // namespace

TEST(AovIntegrator, AovsOfAPlaneAreExact) {
  std::unique_ptr<Scene> scene = scene_from(plane_scene(
      R"(<integrator type="aov"><string name="aovs" value="d:depth, p:position, n:geo_normal, s:sh_normal, t:uv, a:albedo, i:shape_index"/></integrator>)"));
  RenderResult r = render_scene(cpu(), *scene);
  ASSERT_EQ(r.channels.size(), 1u + 3u + 3u + 3u + 2u + 3u + 1u);
  EXPECT_EQ(r.channels[0], "d");
  EXPECT_EQ(r.channels[1], "p.X");
  EXPECT_EQ(r.channels[10], "t.U");
  size_t c = r.channels.size();
  // A pixel well inside the square (pixel (7, 7), at camera-space (0.25, 0.25))
  // and one outside (pixel (0, 0)).
  const float *in = &r.pixels[(7 * 16 + 7) * c], *out = &r.pixels[0];
  EXPECT_NEAR(in[0], 3.f - 0.5f, 1e-4); // from the near plane
  EXPECT_NEAR(in[3], 0.f, 1e-5);        // p.Z
  EXPECT_NEAR(in[6], -1.f, 1e-5);       // n.Z: the plane faces the camera
  EXPECT_NEAR(in[9], -1.f, 1e-5);       // s.Z
  EXPECT_NEAR(in[13], 0.4f, 1e-6);      // a.G
  EXPECT_EQ(in[15], 0.f);               // i: the first instance
  for (size_t k = 0; k < c; ++k)
    EXPECT_EQ(out[k], 0.f) << r.channels[k];
  // Position and UV vary linearly across the pixel: their means are the
  // pixel centre's within the sampling noise.
  EXPECT_NEAR(in[1], 0.25f, 0.05f);
  EXPECT_NEAR(in[2], 0.25f, 0.05f);
}

TEST(MomentIntegrator, SecondMomentsBoundTheSquaredMeans) {
  std::unique_ptr<Scene> scene = scene_from(plane_scene(
      R"(<integrator type="moment"><integrator type="path"><integer name="max_depth" value="3"/></integrator></integrator>)"));
  RenderResult r = render_scene(cpu(), *scene);
  ASSERT_EQ(r.channels.size(), 6u);
  EXPECT_EQ(r.channels[3], "m2_R");
  bool some_noise = false;
  for (size_t i = 0; i < r.pixel_count(); ++i)
    for (int k = 0; k < 3; ++k) {
      double mean = r.pixels[i * 6 + k], m2 = r.pixels[i * 6 + 3 + k];
      ASSERT_GE(m2, mean * mean * (1.0 - 1e-5)) << i;
      some_noise |= m2 > mean * mean * 1.01;
    }
  EXPECT_TRUE(some_noise);
}

TEST(DirectIntegrator, AgreesWithThePathTracerAtDepthTwo) {
  // The bundled box with its integrator replaced by `direct` with several
  // sample allocations, against the path tracer's direct lighting.
  std::ifstream in{bundled_scene("cornell-box.xml")};
  std::string text{std::istreambuf_iterator<char>(in), {}};
  size_t begin = text.find("<integrator"), end = text.find("</integrator>") + 13;
  ASSERT_NE(begin, std::string::npos);
  // Enough samples that BSDF sampling alone finds the small light some
  // eighty times per pixel (the z-test needs near-normal estimates).
  SceneParameter parameters[] = {{"res", "16"}, {"spp", "4096"}, {"max_depth", "2"}};
  std::unique_ptr<Scene> path = scene_from(text, parameters);
  ImageStats expected = stats_of(render_scene(cpu(), *path));
  for (const char *samples : {R"(<integer name="emitter_samples" value="2"/>)",
                              R"(<integer name="bsdf_samples" value="3"/><integer name="emitter_samples" value="0"/>)",
                              R"(<integer name="bsdf_samples" value="0"/>)"}) {
    std::string xml = text.substr(0, begin) + "<integrator type=\"direct\">" + samples +
                      "</integrator>" + text.substr(end);
    // max_depth and rr_depth are not the direct integrator's parameters.
    xml.replace(xml.find("<default name=\"max_depth\""), 0, "<!--");
    xml.replace(xml.find("/>", xml.find("<!--<default name=\"max_depth\"")) + 2, 0, "-->");
    xml.replace(xml.find("<default name=\"rr_depth\""), 0, "<!--");
    xml.replace(xml.find("/>", xml.find("<!--<default name=\"rr_depth\"")) + 2, 0, "-->");
    SceneParameter direct_parameters[] = {{"res", "16"}, {"spp", "4096"}};
    std::unique_ptr<Scene> direct = scene_from(xml, direct_parameters);
    RenderOptions independent;
    independent.seed = 1; // not the path tracer's samples
    ImageStats ours = stats_of(render_scene(cpu(), *direct, independent));
    // BSDF sampling alone cannot be held to the per-pixel test where the
    // light is reached only by rare grazing paths (it may see none in
    // 4096 samples): those pixels, darker than a hundredth of the image's
    // mean, are left to the image mean test.
    std::vector<bool> lit(expected.mean.size(), true);
    if (std::string(samples).find("\"emitter_samples\" value=\"0\"") != std::string::npos) {
      double mean = 0.0;
      for (const float4 &m : expected.mean)
        mean += m.x / expected.mean.size();
      for (size_t i = 0; i < lit.size(); ++i)
        lit[i] = expected.mean[i].x > 0.01 * mean;
    }
    PixelTest pixels = two_sample_pixel_test(ours, expected, &lit);
    MeanTest means = image_mean_test(ours, expected);
    std::printf("[ measured ] direct (%s) vs path at depth 2: %s; %s\n", samples,
                pixels.summary().c_str(), means.summary().c_str());
    EXPECT_TRUE(pixels.passed) << samples;
    EXPECT_TRUE(means.passed) << samples;
  }
}
