//===- bitmap.cpp - image textures ---------------------------------------------===//
//
// Mitsuba's `bitmap`:
//
// | parameter | default | |
// |---|---|---|
// | filename | - | any format OpenImageIO reads: EXR, HDR (linear float), PNG, JPEG, BMP, TGA, TIFF, ... |
// | filter_type | bilinear | bilinear or nearest |
// | wrap_mode | repeat | repeat, mirror or clamp |
// | raw | false | true: do not decode the sRGB of 8- and 16-bit images |
// | to_uv | identity | a transform of the UV coordinates |
//
// Images are decoded to linear float RGBA on the host (sRGB decoded unless
// raw; one channel is grey; a missing alpha is 1) and sampled from a bindless
// slot; (u, v) = (0, 0) is the top left, as in Mitsuba (whose OBJ loader
// flips v). Mip maps arrive with the textures issue.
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
    static constexpr std::string_view filters[] = {"bilinear", "nearest"};
    static constexpr std::string_view wraps[] = {"repeat", "clamp", "mirror"};
    _bilinear = props.get_choice("filter_type", "bilinear", filters) == "bilinear";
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

  [[nodiscard]] float3 average() const override { return _average; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(encoder.context().image_slot(_texels, _bilinear, _wrap));
    _uv.encode(encoder);
  }
  Float4 evaluate(device::ParameterReader &parameters, const device::SurfaceInteraction &it,
                  const device::SampledWavelengths &, const device::DeviceScene &scene) const override {
    UInt slot = parameters.read_uint();
    Float2 uv = UvTransform::apply(parameters, it.uv);
    return scene.sample_image(slot, uv);
  }

private:
  ImageData _texels;
  float3 _average;
  UvTransform _uv;
  bool _bilinear;
  uint32_t _wrap;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(TEXTURE, "bitmap", luisa::render::BitmapTexture)
