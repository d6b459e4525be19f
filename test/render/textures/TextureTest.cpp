//===- TextureTest.cpp - bitmap and checkerboard textures ------------------------===//
//
// Textures seen through the `aov` integrator's albedo (the diffuse BSDF's
// reflectance) of a rectangle filling an orthographic view, each pixel
// inside one texel: the values are exact. The UV orientation, the sRGB
// decoding and `raw` match Mitsuba 3 (checked against it once by rendering
// the same scenes; (u, v) = (0, 0) is the image's top left, and the OBJ
// loader flips v).
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <luisa/render/image_io.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace luisa;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

constexpr uint32_t texture_width = 16, texture_height = 8, view = 32;

/// An 8-bit texel value (what the PNG holds) of texel (x, y).
float3 texel(uint32_t x, uint32_t y) {
  return float3{x * 16.f / 255.f, y * 32.f / 255.f, x < texture_width / 2 ? 0.f : 1.f};
}

float srgb_to_linear(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

std::string scene_with(const std::string &texture, const std::string &shape, int spp) {
  return R"(<scene version="3.0.0">
  <integrator type="aov"><string name="aovs" value="albedo:albedo"/></integrator>
  <sensor type="orthographic">
    <transform name="to_world"><lookat origin="0, 0, -5" target="0, 0, 0" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value=")" + std::to_string(spp) + R"("/></sampler>
    <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/>
      <rfilter type="box"/></film>
  </sensor>
  )" + shape + R"(
    <transform name="to_world"><rotate y="1" angle="180"/></transform>
    <bsdf type="diffuse">)" + texture + R"(</bsdf>
  </shape>
</scene>)";
}

class TextureTest : public ::testing::Test {
protected:
  void SetUp() override {
    _dir = std::filesystem::temp_directory_path() / ("luisa-textures-" + std::to_string(::getpid()));
    std::filesystem::create_directories(_dir);
    // save_png encodes linear values to sRGB: give it the decoded texels so
    // that the file holds exactly texel().
    std::vector<float4> pixels;
    for (uint32_t y = 0; y < texture_height; ++y)
      for (uint32_t x = 0; x < texture_width; ++x) {
        float3 t = texel(x, y);
        pixels.push_back(float4{srgb_to_linear(t.x), srgb_to_linear(t.y), srgb_to_linear(t.z), 1.f});
      }
    save_png(_dir / "texels.png", uint2{texture_width, texture_height}, pixels);
    std::ofstream{_dir / "quad.obj"} << "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                                        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";
  }
  void TearDown() override { std::filesystem::remove_all(_dir); }

  std::vector<float> albedo(const std::string &texture, const std::string &shape, int spp = 4) {
    std::unique_ptr<Scene> scene = Scene::load_string(scene_with(texture, shape, spp), "t.xml", _dir);
    RenderResult result = render_scene(cpu(), *scene);
    EXPECT_EQ(result.channels.front(), "albedo.R");
    return result.pixels;
  }
  std::filesystem::path _dir;
};

const char *rectangle = R"(<shape type="rectangle">)";

} // namespace

TEST_F(TextureTest, BitmapsAreDecodedFromSrgbAndOrientedAsInMitsuba) {
  // The rectangle's (u, v) is (0, 0) at its (-1, -1) corner: the image's
  // bottom row shows the texture's top. The OBJ quad has the same vt, which
  // obj's flip_tex_coords (default true) turns upright.
  for (const char *shape : {rectangle, R"(<shape type="obj"><string name="filename" value="quad.obj"/>)"}) {
    bool flipped = shape != rectangle;
    std::vector<float> pixels = albedo(R"(<texture name="reflectance" type="bitmap">
        <string name="filename" value="texels.png"/><string name="filter_type" value="nearest"/></texture>)",
                                       shape);
    for (uint32_t py = 0; py < view; ++py)
      for (uint32_t px = 0; px < view; ++px) {
        // Film position f: u = fx, v = 1 - fy; texel row v * height from the top.
        uint32_t tx = px * texture_width / view, ty = texture_height - 1 - py * texture_height / view;
        if (flipped)
          ty = py * texture_height / view;
        float3 expected = texel(tx, ty);
        for (int c = 0; c < 3; ++c)
          ASSERT_NEAR(pixels[(py * view + px) * 3 + c], srgb_to_linear(expected[c]), 1e-6)
              << shape << " pixel " << px << ", " << py << " channel " << c;
      }
  }
}

TEST_F(TextureTest, RawBitmapsKeepTheirValues) {
  std::vector<float> pixels = albedo(R"(<texture name="reflectance" type="bitmap">
      <string name="filename" value="texels.png"/><string name="filter_type" value="nearest"/>
      <boolean name="raw" value="true"/></texture>)",
                                     rectangle);
  float3 expected = texel(0, texture_height - 1);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(pixels[c], expected[c], 1e-6);
}

TEST_F(TextureTest, UvTransformsRepeatTheBitmap) {
  // to_uv scales by 2: the left half of the view shows the whole texture.
  std::vector<float> pixels = albedo(R"(<texture name="reflectance" type="bitmap">
      <string name="filename" value="texels.png"/><string name="filter_type" value="nearest"/>
      <transform name="to_uv"><scale x="2" y="2"/></transform></texture>)",
                                     rectangle);
  // Repeating: the view's halves are alike in both directions, and the top
  // left quarter is the whole texture at half the scale.
  for (uint32_t py = 0; py < view / 2; ++py)
    for (uint32_t px = 0; px < view / 2; ++px)
      for (int c = 0; c < 3; ++c) {
        float v = pixels[(py * view + px) * 3 + c];
        ASSERT_EQ(v, pixels[(py * view + px + view / 2) * 3 + c]);
        ASSERT_EQ(v, pixels[((py + view / 2) * view + px) * 3 + c]);
        uint32_t tx = px * texture_width / (view / 2), ty = texture_height - 1 - py * texture_height / (view / 2);
        ASSERT_NEAR(v, srgb_to_linear(texel(tx, ty)[c]), 1e-6);
      }
}

TEST_F(TextureTest, BilinearLookupsMatchAHostModelInEveryWrapMode) {
  // to_uv maps the view's [0, 1] to [-0.75, 1.75]: every pixel of the view
  // samples the texture bilinearly, wrapped by the mode, compared with
  // bilinear interpolation of the decoded texels computed here.
  for (const char *wrap : {"repeat", "clamp", "mirror"}) {
    std::vector<float> pixels = albedo(std::string(R"(<texture name="reflectance" type="bitmap">
        <string name="filename" value="texels.png"/><string name="wrap_mode" value=")") + wrap +
                                           R"("/>
        <transform name="to_uv"><scale value="2.5"/><translate value="-0.75, -0.75, 0"/></transform></texture>)",
                                       rectangle, 1024);
    auto wrapped = [&](int i, int n) {
      if (std::string(wrap) == "repeat")
        return ((i % n) + n) % n;
      if (std::string(wrap) == "clamp")
        return std::clamp(i, 0, n - 1);
      int period = 2 * n, m = ((i % period) + period) % period;
      return m < n ? m : period - 1 - m;
    };
    auto texel_value = [&](int x, int y, int c) {
      return double(srgb_to_linear(texel(wrapped(x, texture_width), wrapped(y, texture_height))[c]));
    };
    double worst = 0.0, worst_z = 0.0;
    for (uint32_t py = 0; py < view; ++py)
      for (uint32_t px = 0; px < view; ++px) {
        // The pixel's mean of the bilinear lookups (an 8x8 quadrature of
        // its footprint) against the render's mean of 1024 samples, whose
        // standard error the quadrature's spread gives.
        for (int c = 0; c < 3; ++c) {
          double expected = 0.0, squares = 0.0;
          for (int sy = 0; sy < 8; ++sy)
            for (int sx = 0; sx < 8; ++sx) {
              double fx = (px + (sx + 0.5) / 8) / view, fy = (py + (sy + 0.5) / 8) / view;
              double u = 2.5 * fx - 0.75, v = 2.5 * (1.0 - fy) - 0.75;
              double x = u * texture_width - 0.5, y = v * texture_height - 0.5;
              int x0 = int(std::floor(x)), y0 = int(std::floor(y));
              double tx = x - x0, ty = y - y0;
              double value = (1 - tx) * (1 - ty) * texel_value(x0, y0, c) +
                             tx * (1 - ty) * texel_value(x0 + 1, y0, c) +
                             (1 - tx) * ty * texel_value(x0, y0 + 1, c) + tx * ty * texel_value(x0 + 1, y0 + 1, c);
              expected += value / 64.0;
              squares += value * value / 64.0;
            }
          double standard_error = std::sqrt(std::max(squares - expected * expected, 0.0) / 1024.0);
          double difference = std::abs(pixels[(py * view + px) * 3 + c] - expected);
          worst = std::max(worst, difference);
          worst_z = std::max(worst_z, difference / (standard_error + 2e-4));
        }
      }
    std::printf("[ measured ] bilinear, wrap %s: largest difference from the host model %.4f, "
                "%.2f standard errors\n",
                wrap, worst, worst_z);
    // 3 x 32 x 32 comparisons: 5.5 standard errors is a false alarm in
    // 1e-5 runs (the unbiased worst is 3.5). Power, measured by biasing the
    // model: a 0.5 % scale fails at 25, a shift of 0.05 texel at 8.6 (0.02
    // texel passes at 5.0); a wrong wrap or filter is off by tenths.
    EXPECT_LT(worst_z, 5.5) << wrap;
  }
}

TEST_F(TextureTest, TrilinearLookupsChooseTheLevelOfThePixelFootprint) {
  // The orthographic view spans the rectangle's uv [0, 1] over 32 pixels, so
  // with to_uv scaled by k one pixel spans k / 32 of uv: pbrt's level is
  // log2(16) + log2(2 k / 32 * max(1/8, 1/sqrt(spp))) for the 16-texel-wide
  // image, log2(k) at 1 spp. Level 4 of the 16x8 image is its 1x1 mean.
  auto trilinear = [&](double k, int spp) {
    char scale[32];
    std::snprintf(scale, sizeof scale, "%.9g", k);
    return albedo(std::string(R"(<texture name="reflectance" type="bitmap">
        <string name="filename" value="texels.png"/><string name="filter_type" value="trilinear"/>
        <transform name="to_uv"><scale value=")") + scale + R"("/></transform></texture>)",
                  rectangle, spp);
  };
  double3 mean{0.0, 0.0, 0.0};
  for (uint32_t y = 0; y < texture_height; ++y)
    for (uint32_t x = 0; x < texture_width; ++x)
      for (int c = 0; c < 3; ++c)
        mean[c] += srgb_to_linear(texel(x, y)[c]) / double(texture_width * texture_height);
  auto worst_from_mean = [&](const std::vector<float> &pixels) {
    double worst = 0.0;
    for (size_t i = 0; i < pixels.size(); ++i)
      worst = std::max(worst, std::abs(pixels[i] - mean[i % 3]));
    return worst;
  };
  // Level 4 and beyond (clamped): every pixel is the mean, at 1 spp and, with
  // the footprint scaled by 1/8, at 64 spp for a k 8 times larger.
  for (auto [k, spp] : {std::pair{16.0, 1}, std::pair{40.0, 1}, std::pair{128.0, 64}}) {
    double worst = worst_from_mean(trilinear(k, spp));
    std::printf("[ measured ] trilinear, to_uv scale %g at %d spp: largest difference from the mean %.2e\n", k,
                spp, worst);
    EXPECT_LT(worst, 1e-5) << "scale " << k << ", " << spp << " spp";
  }
  // One level finer the pixels differ from the mean; the same footprint at
  // 64 spp is 3 levels finer.
  for (auto [k, spp] : {std::pair{8.0, 1}, std::pair{16.0, 64}})
    EXPECT_GT(worst_from_mean(trilinear(k, spp)), 0.05) << "scale " << k << ", " << spp << " spp";
  // Magnified (level <= 0) it is the bilinear lookup, sample for sample.
  std::vector<float> bilinear = albedo(R"(<texture name="reflectance" type="bitmap">
      <string name="filename" value="texels.png"/><transform name="to_uv"><scale value="0.5"/></transform></texture>)",
                                       rectangle, 1);
  std::vector<float> magnified = trilinear(0.5, 1);
  ASSERT_EQ(bilinear.size(), magnified.size());
  for (size_t i = 0; i < bilinear.size(); ++i)
    ASSERT_NEAR(magnified[i], bilinear[i], 1e-6) << "value " << i;
}

/// The albedo of a diffuse rectangle, scaled by `scale` and placed by
/// `placement`, textured by `texture`, seen by a 30-degree perspective
/// camera at `origin` looking at `target` (32x32 pixels, box filter).
std::string perspective_scene(const std::string &texture, const std::string &origin, const std::string &target,
                              const std::string &placement, int spp) {
  return R"(<scene version="3.0.0">
  <integrator type="aov"><string name="aovs" value="albedo:albedo"/></integrator>
  <sensor type="perspective"><float name="fov" value="30"/>
    <transform name="to_world"><lookat origin=")" + origin + R"(" target=")" + target + R"(" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value=")" + std::to_string(spp) + R"("/></sampler>
    <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/>
      <rfilter type="box"/></film>
  </sensor>
  <shape type="rectangle"><transform name="to_world">)" + placement + R"(</transform>
    <bsdf type="diffuse">)" + texture + R"(</bsdf></shape>
</scene>)";
}

std::string trilinear_texture(const char *filter, double k) {
  char scale[32];
  std::snprintf(scale, sizeof scale, "%.9g", k);
  return std::string(R"(<texture name="reflectance" type="bitmap"><string name="filename" value="texels.png"/>
      <string name="filter_type" value=")") + filter + R"("/><transform name="to_uv"><scale value=")" + scale +
         R"("/></transform></texture>)";
}

TEST_F(TextureTest, TrilinearFootprintsFollowThePerspectiveCamera) {
  // The rectangle scaled to [-2, 2]^2 at distance 5 facing the camera:
  // one pixel at the image centre spans 5 * 2 tan(15 deg) / 32 = 0.0837 of
  // its 4 units, so with to_uv scaled by k the centre's level at 1 spp is
  // log2(16) + log2(2 k 0.0837 / 4) = 4.42 at k = 32 (every other pixel,
  // seeing the plane obliquely, higher): the image's 1x1 mean everywhere.
  // At k = 8 (2.42 at the centre) the pixels differ from it.
  double3 mean{0.0, 0.0, 0.0};
  for (uint32_t y = 0; y < texture_height; ++y)
    for (uint32_t x = 0; x < texture_width; ++x)
      for (int c = 0; c < 3; ++c)
        mean[c] += srgb_to_linear(texel(x, y)[c]) / double(texture_width * texture_height);
  auto worst_from_mean = [&](double k) {
    std::unique_ptr<Scene> scene = Scene::load_string(
        perspective_scene(trilinear_texture("trilinear", k), "0, 0, -5", "0, 0, 0",
                          R"(<scale value="2"/><rotate y="1" angle="180"/>)", 1),
        "t.xml", _dir);
    RenderResult result = render_scene(cpu(), *scene);
    double worst = 0.0;
    for (size_t p = 0; p < size_t(view) * view; ++p)
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(result.pixels[p * result.channels.size() + c] - mean[c]));
    return worst;
  };
  double coarse = worst_from_mean(32.0), fine = worst_from_mean(8.0);
  std::printf("[ measured ] trilinear under the perspective camera: largest difference from the mean %.2e at "
              "k = 32, %.3f at k = 8\n",
              coarse, fine);
  EXPECT_LT(coarse, 1e-5);
  EXPECT_GT(fine, 0.05);
}

TEST_F(TextureTest, TrilinearKeepsTheImageMeanAndRemovesTheAliasingNoise) {
  // A floor of the texture repeated 400 times, seen from 1 unit above
  // towards the horizon: far away each pixel covers many texels, which
  // bilinear lookups alias into noise and trilinear ones average. The
  // prefiltered mean per pixel is the texture's local mean: the image
  // means agree (a box-filtered chain keeps the mean; what differs is the
  // blur across the footprint) while the per-sample variance drops.
  const std::string floor = R"(<scale value="50"/><rotate x="1" angle="90"/>)";
  auto render = [&](const char *filter) {
    std::unique_ptr<Scene> scene = Scene::load_string(
        perspective_scene(trilinear_texture(filter, 400.0), "0, 1, -5", "0, 0, 10", floor, 64), "t.xml", _dir);
    return stats_of(render_scene(cpu(), *scene));
  };
  ImageStats bilinear = render("bilinear"), trilinear = render("trilinear");
  double3 mean_b{0.0, 0.0, 0.0}, mean_t{0.0, 0.0, 0.0};
  double variance_b = 0.0, variance_t = 0.0;
  for (size_t p = 0; p < bilinear.mean.size(); ++p) {
    for (int c = 0; c < 3; ++c) {
      mean_b[c] += bilinear.mean[p][c];
      mean_t[c] += trilinear.mean[p][c];
      variance_b += bilinear.variance[p][c];
      variance_t += trilinear.variance[p][c];
    }
  }
  double worst_ratio = 0.0;
  for (int c = 0; c < 3; ++c)
    worst_ratio = std::max(worst_ratio, std::abs(mean_t[c] / mean_b[c] - 1.0));
  std::printf("[ measured ] receding floor, 64 spp: image means of trilinear / bilinear within %.2f %%, "
              "per-sample variance %.3f of bilinear's\n",
              100.0 * worst_ratio, variance_t / variance_b);
  // The mean's 1 % is the test's power against a uniform bias; the variance
  // bound fails where the level stays at 0 (ratio 1).
  EXPECT_LT(worst_ratio, 0.01);
  EXPECT_LT(variance_t, 0.25 * variance_b);
}

TEST_F(TextureTest, CheckerboardsAlternateTheirColours) {
  std::vector<float> pixels = albedo(R"(<texture name="reflectance" type="checkerboard">
      <rgb name="color0" value="0.8"/><rgb name="color1" value="0.1"/>
      <transform name="to_uv"><scale x="2" y="2"/></transform></texture>)",
                                     rectangle);
  // uv = 2 (fx, 1 - fy): four squares per axis over the view.
  for (uint32_t py = 2; py < view; py += 4)
    for (uint32_t px = 2; px < view; px += 4) {
      double u = 2.0 * (px + 0.5) / view, v = 2.0 * (1.0 - (py + 0.5) / view);
      bool a = u - std::floor(u) > 0.5, b = v - std::floor(v) > 0.5;
      EXPECT_NEAR(pixels[(py * view + px) * 3], a == b ? 0.8f : 0.1f, 1e-6) << px << ", " << py;
    }
}

namespace {

/// A PLY quad over the view with a vertex colour linear in (x, y), a scalar
/// vertex attribute, and per-face 8-bit colours and a scalar.
const char *attribute_quad = R"(ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
property float r
property float g
property float b
property float temp_x
property float pair_x
property float pair_y
property float plain
element face 2
property list uchar int vertex_index
property uchar red
property uchar green
property uchar blue
property float weight_x
end_header
-1 -1 0 0.1 0.1 0.3 0.0 1 2 5
1 -1 0 0.9 0.1 0.3 0.5 1 2 5
1 1 0 0.9 0.9 0.3 1.0 1 2 5
-1 1 0 0.1 0.9 0.3 0.5 1 2 5
3 0 1 2 255 0 64 0.25
3 0 2 3 0 128 255 0.75
)";

float3 vertex_colour(double x, double y) {
  return float3{float(0.5 + 0.4 * x), float(0.5 + 0.4 * y), 0.3f};
}

} // namespace

TEST_F(TextureTest, PlyAttributesAreGroupedAsInMitsuba) {
  std::ofstream{_dir / "attributes.ply"} << attribute_quad;
  MeshData mesh = load_ply(_dir / "attributes.ply");
  ASSERT_EQ(mesh.colors.size(), 4u);
  // temp_x alone: "vertex_temp" of 1; pair_x pair_y (2 fields) and plain
  // (no postfix) are skipped; the face's red green blue are "face_color".
  std::vector<std::string> names;
  for (const MeshAttribute &a : mesh.attributes)
    names.push_back(a.name + "/" + std::to_string(a.dimension));
  EXPECT_EQ(names, (std::vector<std::string>{"vertex_temp/1", "face_color/3", "face_weight/1"}));
  const MeshAttribute *face = mesh.attribute("face_color");
  ASSERT_NE(face, nullptr);
  ASSERT_EQ(face->values.size(), 6u);
  EXPECT_FLOAT_EQ(face->values[0], 1.f);
  EXPECT_NEAR(face->values[2], srgb_to_linear(64.f / 255.f), 1e-6);
  EXPECT_NEAR(face->values[4], srgb_to_linear(128.f / 255.f), 1e-6);
  EXPECT_EQ(mesh.attribute("face_weight")->values, (std::vector<float>{0.25f, 0.75f}));
  EXPECT_EQ(mesh.attribute("vertex_temp")->values, (std::vector<float>{0.f, 0.5f, 1.f, 0.5f}));
}

TEST_F(TextureTest, MeshAttributesInterpolateVerticesAndHoldPerFace) {
  std::ofstream{_dir / "attributes.ply"} << attribute_quad;
  const std::string quad = R"(<shape type="ply"><string name="filename" value="attributes.ply"/>)";
  auto attribute = [&](const std::string &name, double scale, int spp) {
    return albedo(R"(<texture name="reflectance" type="mesh_attribute"><string name="name" value=")" + name +
                      R"("/><float name="scale" value=")" + std::to_string(scale) + R"("/></texture>)",
                  quad, spp);
  };
  // The film's pixel centres in the quad's coordinates.
  auto centre = [](uint32_t p) { return 2.0 * (p + 0.5) / view - 1.0; };
  // Vertex colours: linear in (x, y) on both triangles, so a pixel's mean
  // is the value at its centre up to the spread of 64 samples over it
  // (0.4 * 2/32 / sqrt(12 * 64) = 9e-4).
  std::vector<float> colour = attribute("vertex_color", 1.0, 64);
  double worst = 0.0;
  for (uint32_t py = 0; py < view; ++py)
    for (uint32_t px = 0; px < view; ++px) {
      float3 expected = vertex_colour(centre(px), -centre(py));
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, double(std::abs(colour[(py * view + px) * 3 + c] - expected[c])));
    }
  EXPECT_LT(worst, 5e-3);
  // Face colours, scaled, exact away from the diagonal y = x.
  std::vector<float> faces = attribute("face_color", 0.5, 4);
  const float3 below{1.f, 0.f, srgb_to_linear(64.f / 255.f)}, above{0.f, srgb_to_linear(128.f / 255.f), 1.f};
  for (uint32_t py = 0; py < view; ++py)
    for (uint32_t px = 0; px < view; ++px) {
      double x = centre(px), y = -centre(py);
      if (std::abs(x - y) < 0.2)
        continue;
      float3 expected = (y < x ? below : above) * 0.5f;
      for (int c = 0; c < 3; ++c)
        ASSERT_NEAR(faces[(py * view + px) * 3 + c], expected[c], 1e-6) << px << ", " << py << ", channel " << c;
    }
  // A scalar vertex attribute is grey: temp is (x + y) / 4 + 0.5 here.
  std::vector<float> temp = attribute("vertex_temp", 1.0, 64);
  uint32_t px = 24, py = 8;
  double expected = (centre(px) - centre(py)) / 4.0 + 0.5;
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(temp[(py * view + px) * 3 + c], expected, 5e-3);
}

TEST_F(TextureTest, MeshAttributeErrorsAreLocated) {
  std::ofstream{_dir / "attributes.ply"} << attribute_quad;
  const std::string quad = R"(<shape type="ply"><string name="filename" value="attributes.ply"/>)";
  for (const char *name : {"color", "vertex_missing"}) {
    std::string texture = std::string{R"(<texture name="reflectance" type="mesh_attribute"><string name="name" value=")"} +
                          name + R"("/></texture>)";
    try {
      std::unique_ptr<Scene> scene = Scene::load_string(scene_with(texture, quad, 1), "t.xml", _dir);
      RenderResult result = render_scene(cpu(), *scene);
      ADD_FAILURE() << "no error for " << name;
    } catch (const SceneError &e) {
      std::string what = e.what();
      EXPECT_NE(what.find("t.xml:"), std::string::npos) << what;
      EXPECT_NE(what.find(name), std::string::npos) << what;
    }
  }
}
