//===- bitmap.cpp - image textures ---------------------------------------------===//
//
// Mitsuba's `bitmap`:
//
// | parameter | default | |
// |---|---|---|
// | filename | - | any format OpenImageIO reads: EXR, HDR (linear float), PNG, JPEG, BMP, TGA, TIFF, ... |
// | filter_type | bilinear | bilinear or nearest (Mitsuba's), or trilinear: mip mapped |
// | wrap_mode | repeat | repeat, mirror or clamp |
// | raw | false | true: do not decode the sRGB of 8- and 16-bit images |
// | to_uv | identity | a transform of the UV coordinates |
//
// Images are decoded to linear float RGBA on the host (sRGB decoded unless
// raw; one channel is grey; a missing alpha is 1) and sampled from a bindless
// slot; (u, v) = (0, 0) is the top left, as in Mitsuba (whose OBJ loader
// flips v).
//
// `trilinear` (beyond Mitsuba 3, which has no mip maps) samples the full mip
// chain the runtime builds (2x2 box filtered) at the level of pbrt-v4's
// MIPMap: log2 of the footprint's width in texels, twice the largest
// derivative of (u, v) from one pixel to the next, those derivatives solved
// by least squares from the position differentials of DeviceScene (the
// camera's footprint at the point, pbrt's Approximate_dp_dxy) and the
// surface's dp/du, dp/dv. Magnified, it is the bilinear lookup.
//
//===----------------------------------------------------------------------===//

#include "uv_transform.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/texture.h"
#include "luisa/render/image_io.h"

#include <cmath>

namespace luisa::render {

using namespace luisa::compute;

namespace {

float srgb_decode(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

} // namespace

class BitmapTexture final : public Texture {
public:
  BitmapTexture(SceneLoader &, const Properties &props) : Texture{props} {
    std::filesystem::path file = props.get_file("filename");
    static constexpr std::string_view filters[] = {"bilinear", "nearest", "trilinear"};
    static constexpr std::string_view wraps[] = {"repeat", "clamp", "mirror"};
    std::string filter = props.get_choice("filter_type", "bilinear", filters);
    _bilinear = filter != "nearest";
    _mip_mapped = filter == "trilinear";
    std::string wrap = props.get_choice("wrap_mode", "repeat", wraps);
    _wrap = wrap == "repeat" ? 0u : wrap == "clamp" ? 1u : 2u;
    bool raw = props.get_bool("raw", false);
    _uv = UvTransform::from(props);
    ImageData image;
    try {
      image = load_image(file);
    } catch (const std::exception &e) {
      props.error("filename", e.what());
    }
    // To linear float RGBA.
    size_t n = size_t(image.size.x) * image.size.y, c = image.channel_count();
    _texels.size = image.size;
    _texels.channels = {"R", "G", "B", "A"};
    _texels.pixels.resize(n * 4);
    int r = image.channel("R"), g = image.channel("G"), b = image.channel("B");
    int y = image.channel("Y"), a = image.channel("A");
    if (r < 0 && y < 0)
      r = 0, g = c > 1 ? 1 : 0, b = c > 2 ? 2 : 0;
    double3 sum{0.0, 0.0, 0.0};
    for (size_t i = 0; i < n; ++i) {
      const float *p = &image.pixels[i * c];
      float rgb[3];
      for (int k = 0; k < 3; ++k) {
        int channel = r >= 0 ? (k == 0 ? r : k == 1 ? (g >= 0 ? g : r) : (b >= 0 ? b : r)) : y;
        float v = p[channel];
        rgb[k] = image.srgb && !raw ? srgb_decode(v) : v;
        _texels.pixels[i * 4 + k] = rgb[k];
      }
      _texels.pixels[i * 4 + 3] = a >= 0 ? p[a] : 1.f;
      sum = sum + double3{rgb[0], rgb[1], rgb[2]};
    }
    double inv = n ? 1.0 / double(n) : 0.0;
    _average = float3{static_cast<float>(sum.x * inv), static_cast<float>(sum.y * inv),
                      static_cast<float>(sum.z * inv)};
  }
  [[nodiscard]] uint2 resolution() const override { return _texels.size; }
  [[nodiscard]] std::string model() const override { return _mip_mapped ? "bitmap[trilinear]" : "bitmap"; }

  [[nodiscard]] float3 average() const override { return _average; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(encoder.context().image_slot(_texels, _bilinear, _wrap, _mip_mapped));
    _uv.encode(encoder);
    if (_mip_mapped)
      encoder.write(std::log2(float(std::max(_texels.size.x, _texels.size.y))));
  }
  Float4 evaluate(device::ParameterReader &parameters, const device::SurfaceInteraction &it,
                  const device::SampledWavelengths &, const device::DeviceScene &scene) const override {
    UInt slot = parameters.read_uint();
    UvTransform::Reader to_uv = UvTransform::read(parameters);
    Float2 uv = to_uv.point(it.uv);
    if (!_mip_mapped)
      return scene.sample_image(slot, uv);
    Float log2_resolution = parameters.read_float(); // of the larger side
    device::PositionDifferentials dp = scene.position_differentials(it.p, it.ng);
    // (du, dv) with dp_du du + dp_dv dv nearest to dp, by least squares
    // (pbrt-v4's SurfaceInteraction::ComputeDifferentials).
    Float a00 = dot(it.dp_du, it.dp_du), a01 = dot(it.dp_du, it.dp_dv), a11 = dot(it.dp_dv, it.dp_dv);
    Float determinant = a00 * a11 - a01 * a01;
    Float inverse = ite(determinant > 0.f, 1.f / determinant, 0.f);
    auto solve = [&](Expr<float3> d) {
      Float b0 = dot(it.dp_du, d), b1 = dot(it.dp_dv, d);
      return to_uv.vector(make_float2(a11 * b0 - a01 * b1, a00 * b1 - a01 * b0) * inverse);
    };
    Float2 duv_dx = abs(solve(dp.dp_dx)), duv_dy = abs(solve(dp.dp_dy));
    Float width = 2.f * max(max(duv_dx.x, duv_dx.y), max(duv_dy.x, duv_dy.y));
    Float level = log2_resolution + log2(max(width, 1e-8f));
    return scene.sample_image(slot, uv, level);
  }

private:
  ImageData _texels;
  float3 _average;
  UvTransform _uv;
  bool _bilinear;
  bool _mip_mapped;
  uint32_t _wrap;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(TEXTURE, "bitmap", luisa::render::BitmapTexture)
