//===- images.cpp - storage images and volumes ----------------------------===//
//
// Kernels write and read texels through every family of pixel storage; the
// host checks the stored bytes against the documented conversions (unorm
// rounding to nearest, half rounding to nearest even, integer truncation).
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

#include <cstring>

using namespace conformance;

namespace {

uint8_t to_unorm8(float v) {
  v = std::fmin(std::fmax(v, 0.f), 1.f);
  return uint8_t(std::lround(v * 255.f));
}

} // namespace

TEST_F(Conformance, FloatImagesInEveryStorage) {
  Kernel2D write = [](ImageFloat image) {
    UInt2 p = dispatch_id().xy();
    Float2 uv = make_float2(p) / make_float2(dispatch_size().xy());
    image.write(p, make_float4(uv, 1.f - uv.x, 0.25f + uv.y));
  };
  Kernel2D copy = [](ImageFloat from, ImageFloat to) {
    UInt2 p = dispatch_id().xy();
    to.write(p, from.read(p) * 2.f);
  };
  auto write_shader = device().compile(write);
  auto copy_shader = device().compile(copy);
  constexpr uint32_t w = 33, h = 17;
  for (PixelStorage storage :
       {PixelStorage::BYTE4, PixelStorage::SHORT2, PixelStorage::HALF4,
        PixelStorage::FLOAT4, PixelStorage::FLOAT1}) {
    Image<float> image = device().create_image<float>(storage, w, h);
    Image<float> doubled = device().create_image<float>(PixelStorage::FLOAT4, w, h);
    std::vector<std::byte> bytes(image.size_bytes());
    std::vector<float4> twice(w * h);
    stream() << write_shader(image).dispatch(w, h)
             << copy_shader(image, doubled).dispatch(w, h)
             << image.copy_to(bytes.data()) << doubled.copy_to(twice.data())
             << synchronize();
    uint32_t channels = pixel_storage_channel_count(storage);
    size_t texel = pixel_storage_size(storage);
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x) {
        float u = float(x) / float(w), v = float(y) / float(h);
        float want[4] = {u, v, 1.f - u, 0.25f + v};
        float stored[4] = {0.f, 0.f, 0.f, 1.f};
        const std::byte *p = bytes.data() + (y * w + x) * texel;
        for (uint32_t c = 0; c < channels; ++c) {
          if (storage == PixelStorage::BYTE4) {
            ASSERT_EQ(uint8_t(p[c]), to_unorm8(want[c])) << "BYTE4 channel " << c;
            stored[c] = float(uint8_t(p[c])) / 255.f;
          } else if (storage == PixelStorage::SHORT2) {
            uint16_t s;
            std::memcpy(&s, p + 2 * c, 2);
            ASSERT_EQ(s, uint16_t(std::lround(std::fmin(want[c], 1.f) * 65535.f)));
            stored[c] = float(s) / 65535.f;
          } else if (storage == PixelStorage::HALF4) {
            _Float16 s;
            std::memcpy(&s, p + 2 * c, 2);
            ASSERT_EQ(float(s), float(_Float16(want[c])));
            stored[c] = float(s);
          } else {
            float s;
            std::memcpy(&s, p + 4 * c, 4);
            ASSERT_EQ(s, want[c]);
            stored[c] = s;
          }
        }
        // Reads convert back; missing channels read (0, 0, 0, 1).
        for (uint32_t c = 0; c < 4; ++c)
          ASSERT_EQ(twice[y * w + x][c], stored[c] * 2.f)
              << "read back channel " << c << " at " << x << ", " << y;
      }
  }
}

TEST_F(Conformance, IntegerImagesAndVolumes) {
  Kernel2D ints = [](ImageInt image) {
    UInt2 p = dispatch_id().xy();
    Int v = cast<int>(p.x) - cast<int>(p.y) * 50;
    image.write(p, make_int4(v, v * 1000, -v, 7) + image.read(p));
  };
  Kernel3D volume = [](VolumeVar<uint> vol, BufferVar<luisa::uint4> sizes) {
    UInt3 p = dispatch_id();
    vol.write(p, make_uint4(p, p.x + p.y + p.z));
    $if (all(p == 0u)) { sizes.write(0u, make_uint4(vol.size(), 0u)); };
  };
  auto int_shader = device().compile(ints);
  auto volume_shader = device().compile(volume);
  constexpr uint32_t w = 20, h = 9;
  // BYTE4 holds int8: the writes truncate, the reads sign-extend.
  Image<int> narrow = device().create_image<int>(PixelStorage::BYTE4, w, h);
  Image<int> wide = device().create_image<int>(PixelStorage::INT4, w, h);
  std::vector<int8_t> seed(w * h * 4, 3);
  std::vector<int8_t> narrow_bytes(w * h * 4);
  std::vector<luisa::int4> wide_texels(w * h);
  stream() << narrow.copy_from(seed.data()) << int_shader(narrow).dispatch(w, h)
           << int_shader(wide).dispatch(w, h) << narrow.copy_to(narrow_bytes.data())
           << wide.copy_to(wide_texels.data()) << synchronize();
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      int v = int(x) - int(y) * 50;
      int want[4] = {v, v * 1000, -v, 7};
      for (int c = 0; c < 4; ++c) {
        ASSERT_EQ(narrow_bytes[(y * w + x) * 4 + c], int8_t(want[c] + 3))
            << "int8 texel channel " << c;
        ASSERT_EQ(wide_texels[y * w + x][c], want[c]) << "int32 texel channel " << c;
      }
    }

  Volume<uint> vol = device().create_volume<uint>(PixelStorage::SHORT4, 5, 6, 7);
  auto sizes = zeros<luisa::uint4>(1);
  std::vector<uint16_t> texels(5 * 6 * 7 * 4);
  stream() << volume_shader(vol, sizes).dispatch(5, 6, 7)
           << vol.copy_to(texels.data()) << synchronize();
  auto got_size = download(sizes)[0];
  EXPECT_EQ(got_size.x, 5u);
  EXPECT_EQ(got_size.y, 6u);
  EXPECT_EQ(got_size.z, 7u);
  for (uint32_t z = 0; z < 7; ++z)
    for (uint32_t y = 0; y < 6; ++y)
      for (uint32_t x = 0; x < 5; ++x) {
        size_t i = ((z * 6 + y) * 5 + x) * 4;
        ASSERT_EQ(texels[i], x);
        ASSERT_EQ(texels[i + 1], y);
        ASSERT_EQ(texels[i + 2], z);
        ASSERT_EQ(texels[i + 3], x + y + z);
      }
}
