//===- bindless.cpp - bindless arrays, texture sampling -------------------===//
//
// Buffers of any element type and textures of float, int and uint texels in
// every storage, read through bindless arrays, against the host: texels
// decoded on the host from the bytes uploaded (unorm, half, float; integers
// as floats; missing channels 0, 0, 0, 1),
// sampled with the documented point and linear filters under each address
// mode at coordinates inside and outside [0, 1]; empty and out-of-range
// slots and indices read zero; writes after an update are seen.
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

#include <gmock/gmock.h>

#include <array>
#include <cstring>
#include <random>

using namespace conformance;
using ::testing::HasSubstr;

namespace {

struct Mixed {
  bool flag;
  half h;
  int3 v;
  double d;
  std::array<float, 3> a;
};

} // namespace

LUISA_STRUCT(Mixed, flag, h, v, d, a) {};

namespace {

using Texel = std::array<float, 4>;

constexpr const char *kTexelNames[] = {"float", "int", "uint"};
template <typename T>
constexpr uint32_t texel_index() {
  return std::is_same_v<T, float> ? 0 : std::is_same_v<T, int> ? 1 : 2;
}

/// The texels of a texture as bindless samples read them, decoded on the
/// host from the bytes in `storage`: float texels (texel 0) as float images
/// read them; int (1) and uint (2) texels as each channel's integer (8, 16
/// or 32 bits, signed in int textures) converted to float.
std::vector<Texel> decode(PixelStorage storage, const std::vector<std::byte> &bytes, size_t count,
                          uint32_t texel = 0) {
  uint32_t channels = pixel_storage_channel_count(storage);
  size_t texel_size = pixel_storage_size(storage), channel_size = texel_size / channels;
  std::vector<Texel> texels(count);
  for (size_t i = 0; i < count; ++i) {
    Texel t{0.f, 0.f, 0.f, 1.f};
    for (uint32_t c = 0; c < channels; ++c) {
      const std::byte *p = bytes.data() + i * texel_size + c * channel_size;
      if (texel != 0) {
        uint32_t bits = 0;
        std::memcpy(&bits, p, channel_size);
        if (texel == 1 && channel_size < 4 && (bits >> (8 * channel_size - 1)) != 0)
          bits |= ~0u << (8 * channel_size);  // sign-extended
        t[c] = texel == 1 ? float(int32_t(bits)) : float(bits);
      } else if (storage <= PixelStorage::BYTE4) {
        t[c] = float(uint8_t(*p)) / 255.f;
      } else if (storage <= PixelStorage::SHORT4) {
        uint16_t s;
        std::memcpy(&s, p, 2);
        t[c] = float(s) / 65535.f;
      } else if (storage <= PixelStorage::HALF4) {
        _Float16 s;
        std::memcpy(&s, p, 2);
        t[c] = float(s);
      } else {
        std::memcpy(&t[c], p, 4);
      }
    }
    texels[i] = t;
  }
  return texels;
}

/// Random bytes for `count` texels; half and float channels get finite
/// values in [-2, 2]; with `integers`, 32-bit channels integers in
/// [-200000, 200000] (exact as floats).
std::vector<std::byte> random_texels(std::mt19937 &rng, PixelStorage storage, size_t count,
                                     bool integers = false) {
  std::vector<std::byte> bytes(count * pixel_storage_size(storage));
  std::uniform_int_distribution<int> byte{0, 255};
  std::uniform_real_distribution<float> value{-2.f, 2.f};
  std::uniform_int_distribution<int32_t> integer{-200000, 200000};
  if (integers && storage >= PixelStorage::INT1 && storage <= PixelStorage::INT4) {
    for (size_t i = 0; i < bytes.size(); i += 4) {
      int32_t v = integer(rng);
      std::memcpy(bytes.data() + i, &v, 4);
    }
  } else if (storage >= PixelStorage::HALF1 && storage <= PixelStorage::HALF4) {
    for (size_t i = 0; i < bytes.size(); i += 2) {
      auto h = _Float16(value(rng));
      std::memcpy(bytes.data() + i, &h, 2);
    }
  } else if (storage >= PixelStorage::FLOAT1) {
    for (size_t i = 0; i < bytes.size(); i += 4) {
      float f = value(rng);
      std::memcpy(bytes.data() + i, &f, 4);
    }
  } else {
    for (std::byte &b : bytes)
      b = std::byte(byte(rng));
  }
  return bytes;
}

int address(int i, int n, Sampler::Address mode, bool &inside) {
  switch (mode) {
  case Sampler::Address::REPEAT:
    return ((i % n) + n) % n;
  case Sampler::Address::MIRROR: {
    int t = ((i % (2 * n)) + 2 * n) % (2 * n);
    return t < n ? t : 2 * n - 1 - t;
  }
  case Sampler::Address::ZERO:
    inside = inside && i >= 0 && i < n;
    [[fallthrough]];
  default:
    return std::clamp(i, 0, n - 1);
  }
}

/// The documented sampling on the host (tools/luisa-device-libraries/bindless_library.cpp), in float
/// with the kernel's order of operations.
struct HostTexture {
  std::vector<Texel> texels;
  int w, h, d;
  Sampler sampler;
  bool volume = false;

  Texel fetch(int x, int y, int z) const {
    bool inside = true;
    x = address(x, w, sampler.address, inside);
    y = address(y, h, sampler.address, inside);
    z = address(z, d, sampler.address, inside);
    return inside ? texels[(size_t(z) * h + y) * w + x] : Texel{0.f, 0.f, 0.f, 0.f};
  }
};

/// A texture slot's levels and the documented sampling (tools/luisa-device-libraries/bindless_library.cpp,
/// sample()) on the host, in float with the kernel's order of operations.
struct HostMips {
  std::vector<HostTexture> levels;
  Texel sample(float u, float v, float s, float level = 0.f) const {
    const HostTexture &base = levels[0];
    bool linear = base.sampler.filter == Sampler::Filter::LINEAR, volume = base.volume;
    float top = float(levels.size() - 1);
    float clamped = std::clamp(level, 0.f, top);
    float below = linear ? std::floor(clamped) : std::floor(std::clamp(level + 0.5f, 0.f, top));
    float t = linear ? clamped - below : 0.f;
    int count = t > 0.f ? 2 : 1, corners = linear ? (volume ? 8 : 4) : 1;
    Texel result{0.f, 0.f, 0.f, 0.f};
    for (int k = 0; k < count; ++k) {
      const HostTexture &l = levels[size_t(below) + k];
      float p[3] = {u * float(l.w), v * float(l.h), s * float(l.d)};
      if (linear)
        for (float &x : p)
          x -= 0.5f;
      float f[3];
      int i[3];
      for (int a = 0; a < 3; ++a) {
        float p0 = std::floor(p[a]);
        f[a] = p[a] - p0;
        i[a] = int(p0);
      }
      if (!volume)
        i[2] = 0;
      float level_weight = k == 0 ? 1.f - t : t;
      for (int corner = 0; corner < corners; ++corner) {
        int c[3] = {corner & 1, (corner >> 1) & 1, corner >> 2};
        float w[3];
        for (int a = 0; a < 3; ++a)
          w[a] = c[a] == 1 ? f[a] : 1.f - f[a];
        float weight = linear ? (volume ? w[0] * w[1] * w[2] : w[0] * w[1]) : 1.f;
        Texel texel = l.fetch(i[0] + c[0], i[1] + c[1], i[2] + c[2]);
        for (int ch = 0; ch < 4; ++ch)
          result[ch] += texel[ch] * (weight * level_weight);
      }
    }
    return result;
  }
};

constexpr Sampler::Address kAddresses[] = {Sampler::Address::REPEAT, Sampler::Address::CLAMP,
                                           Sampler::Address::MIRROR, Sampler::Address::ZERO};
constexpr const char *kAddressNames[] = {"repeat", "clamp", "mirror", "zero"};

/// Sample points: a grid over [-1.3, 2.3] (outside [0, 1] on both sides)
/// with texel centres and edges among them.
std::vector<float3> sample_points(uint32_t n, bool volume) {
  std::vector<float3> points;
  for (uint32_t k = 0; k < (volume ? n : 1u); ++k)
    for (uint32_t j = 0; j < n; ++j)
      for (uint32_t i = 0; i < n; ++i) {
        auto at = [&](uint32_t t) { return -1.3f + 3.6f * float(t) / float(n - 1); };
        points.push_back(float3{at(i), at(j), volume ? at(k) : 0.f});
      }
  return points;
}

} // namespace

TEST_F(Conformance, BindlessBuffersOfAnyElementType) {
  std::vector<float> floats{1.5f, -2.f, 3.25f};
  std::vector<int> ints{7, -8, 9, 10};
  std::vector<float3> vectors{{1, 2, 3}, {4, 5, 6}};
  std::vector<Mixed> mixed{{true, half(1.5f), {1, -2, 3}, 0.1, {4.f, 5.f, 6.f}},
                           {false, half(-0.25f), {7, 8, -9}, -1e300, {7.f, 8.f, 9.f}}};
  Buffer<float> float_buffer = upload(floats);
  Buffer<int> int_buffer = upload(ints);
  Buffer<float3> vector_buffer = upload(vectors);
  Buffer<Mixed> mixed_buffer = upload(mixed);
  BindlessArray heap = device().create_bindless_array(8);
  heap.emplace_on_update(0, float_buffer);
  heap.emplace_on_update(1, int_buffer.view(1, 3));  // a view: -8, 9, 10
  heap.emplace_on_update(2, vector_buffer);
  heap.emplace_on_update(3, mixed_buffer);
  heap.emplace_on_update(5, float_buffer);
  heap.remove_on_update(5);

  struct Out {
    float f[4];
    int i[4];
    float3 v[3];
    uint sizes[6];
  };
  Kernel1D read = [](BindlessVar heap, BufferVar<float> f, BufferVar<int> i, BufferVar<float3> v,
                     BufferVar<uint> sizes, BufferVar<Mixed> m) {
    $for (k, 0u, 4u) {
      f.write(k, heap.buffer<float>(0u).read(k));  // k = 3 is past the end
      i.write(k, heap.buffer<int>(1u).read(k));
    };
    $for (k, 0u, 3u) { v.write(k, heap.buffer<float3>(2u).read(k)); };
    m.write(0u, heap.buffer<Mixed>(3u).read(0u));
    m.write(1u, heap.buffer<Mixed>(3u).read(1u));
    m.write(2u, heap.buffer<Mixed>(4u).read(0u));   // an empty slot
    m.write(3u, heap.buffer<Mixed>(100u).read(0u)); // past the last slot
    sizes.write(0u, heap.buffer<float>(0u).size());
    sizes.write(1u, heap.buffer<int>(1u).size());
    sizes.write(2u, heap.buffer<float3>(2u).size());
    sizes.write(3u, heap.buffer<Mixed>(3u).size());
    sizes.write(4u, heap.buffer<float>(5u).size());   // removed
    sizes.write(5u, heap.buffer<uint2>(0u).size());   // 12 bytes: one whole uint2
  };
  auto shader = device().compile(read);
  Buffer<float> f = zeros<float>(4);
  Buffer<int> i = zeros<int>(4);
  Buffer<float3> v = zeros<float3>(3);
  Buffer<uint> sizes = zeros<uint>(6);
  Buffer<Mixed> m = zeros<Mixed>(4);
  stream() << heap.update() << shader(heap, f, i, v, sizes, m).dispatch(1);
  EXPECT_EQ(download(f), (std::vector<float>{1.5f, -2.f, 3.25f, 0.f}));
  EXPECT_EQ(download(i), (std::vector<int>{-8, 9, 10, 0}));
  std::vector<float3> got_v = download(v);
  for (int k = 0; k < 2; ++k)
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ(got_v[k][c], vectors[k][c]);
  EXPECT_EQ(got_v[2].x, 0.f);
  EXPECT_EQ(download(sizes), (std::vector<uint>{3, 3, 2, 2, 0, 1}));
  std::vector<Mixed> got_m = download(m);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(got_m[k].flag, mixed[k].flag);
    EXPECT_EQ(float(got_m[k].h), float(mixed[k].h));
    EXPECT_EQ(got_m[k].v.x, mixed[k].v.x);
    EXPECT_EQ(got_m[k].v.z, mixed[k].v.z);
    EXPECT_EQ(got_m[k].d, mixed[k].d);
    EXPECT_EQ(got_m[k].a, mixed[k].a);
  }
  for (int k = 2; k < 4; ++k) {
    EXPECT_FALSE(got_m[k].flag);
    EXPECT_EQ(got_m[k].d, 0.0);
  }

  // Writes after the update are seen by the next use; so is a new slot.
  floats = {10.f, 20.f, 30.f};
  stream() << float_buffer.copy_from(floats.data()) << shader(heap, f, i, v, sizes, m).dispatch(1);
  EXPECT_EQ(download(f), (std::vector<float>{10.f, 20.f, 30.f, 0.f}));
  heap.emplace_on_update(0, int_buffer);
  stream() << heap.update() << shader(heap, f, i, v, sizes, m).dispatch(1);
  EXPECT_EQ(download(f)[0], std::bit_cast<float>(7));
}

// Where slots hold buffer addresses (cpu, vulkan), kernels read the buffers
// in place: a write earlier in the same list must be ordered before the
// read (the dispatch reads the slot's buffer for the scheduler, which
// CommandScheduler.IndirectReadsOrderDispatchesLikeArgumentReads checks;
// here the backends run the pair). Views at offsets that are not a
// multiple of 4 are copied instead; views at other offsets read narrow
// elements inside words. Every backend reads the same.
TEST_F(Conformance, BindlessBuffersSeeWritesEarlierInTheListAtAnyViewOffset) {
  constexpr uint32_t n = 1u << 16;
  Buffer<uint> values = zeros<uint>(n);
  std::vector<uint8_t> byte_values(64);
  for (size_t k = 0; k < byte_values.size(); ++k)
    byte_values[k] = uint8_t(k % 3 == 0);
  Buffer<bool> flags = device().create_buffer<bool>(byte_values.size());
  std::vector<half> halves(16);
  for (size_t k = 0; k < halves.size(); ++k)
    halves[k] = half(float(k) - 7.5f);
  Buffer<half> half_buffer = upload(halves);
  BindlessArray heap = device().create_bindless_array(4);
  heap.emplace_on_update(0, values);
  heap.emplace_on_update(1, flags.view(1, 20));      // byte offset 1: copied
  heap.emplace_on_update(2, flags.view(4, 20));      // byte offset 4: in place
  heap.emplace_on_update(3, half_buffer.view(3, 8)); // byte offset 6: copied

  Kernel1D fill = [](BufferVar<uint> out, UInt round) {
    UInt i = dispatch_id().x;
    out.write(i, i * 7u + round);
  };
  Kernel1D sum = [](BindlessVar heap, BufferVar<uint> total, BufferVar<uint> narrow,
                    BufferVar<float> wide) {
    UInt i = dispatch_id().x;
    total.atomic(0u).fetch_add(heap.buffer<uint>(0u).read(i));
    $if (i < 20u) {
      narrow.write(i, cast<uint>(heap.buffer<bool>(1u).read(i)) +
                          2u * cast<uint>(heap.buffer<bool>(2u).read(i)));
    };
    $if (i < 8u) { wide.write(i, cast<float>(heap.buffer<half>(3u).read(i))); };
  };
  auto fill_shader = device().compile(fill);
  auto sum_shader = device().compile(sum);
  Buffer<uint> total = zeros<uint>(1);
  Buffer<uint> narrow = zeros<uint>(20);
  Buffer<float> wide = zeros<float>(8);
  stream() << flags.copy_from(byte_values.data()) << heap.update();
  uint64_t expected_sum = 0;
  for (uint32_t round = 1; round <= 3; ++round) {
    std::vector<uint> zero{0u};
    stream() << total.copy_from(zero.data()) << synchronize();
    // One list: the fill, then the read through the slot (nothing else
    // orders them).
    stream() << fill_shader(values, round).dispatch(n)
             << sum_shader(heap, total, narrow, wide).dispatch(n);
    expected_sum = 0;
    for (uint32_t i = 0; i < n; ++i)
      expected_sum += i * 7u + round;
    EXPECT_EQ(download(total)[0], uint32_t(expected_sum)) << "round " << round;
  }
  std::vector<uint> got_narrow = download(narrow);
  for (uint32_t i = 0; i < 20; ++i)
    EXPECT_EQ(got_narrow[i], uint(byte_values[1 + i]) + 2u * uint(byte_values[4 + i])) << i;
  std::vector<float> got_wide = download(wide);
  for (uint32_t i = 0; i < 8; ++i)
    EXPECT_EQ(got_wide[i], float(halves[3 + i])) << i;
}

// A slot whose buffer or image was destroyed (the array must not outlive
// what it holds) is an error at the next use, not a read of freed memory;
// the stream goes on.
TEST_F(Conformance, BindlessSlotsOfDestroyedResourcesAreErrors) {
  BindlessArray heap = device().create_bindless_array(2);
  {
    Buffer<float> doomed = upload(std::vector<float>{1.f, 2.f});
    heap.emplace_on_update(1, doomed);
    stream() << heap.update() << synchronize();
  }
  Kernel1D read = [](BindlessVar heap, BufferVar<float> out) {
    out.write(0u, heap.buffer<float>(1u).read(0u));
  };
  auto shader = device().compile(read);
  Buffer<float> out = zeros<float>(1);
  try {
    stream() << shader(heap, out).dispatch(1) << synchronize();
    ADD_FAILURE() << "a slot of a destroyed buffer was read";
  } catch (const RuntimeError &e) {
    EXPECT_THAT(e.what(), HasSubstr("argument #0 is a bindless array whose slot 1 holds a "
                                    "buffer that was destroyed"));
  }
  heap.remove_on_update(1);
  stream() << heap.update() << shader(heap, out).dispatch(1) << synchronize();
  EXPECT_EQ(download(out)[0], 0.f);

  // The same for an image.
  {
    Image<float> doomed = device().create_image<float>(PixelStorage::FLOAT4, 2, 2);
    heap.emplace_on_update(0, doomed);
    stream() << heap.update() << synchronize();
  }
  Kernel1D sample = [](BindlessVar heap, BufferVar<float> out) {
    out.write(0u, heap.tex2d(0u).sample(make_float2(0.5f)).x);
  };
  auto sampler = device().compile(sample);
  try {
    stream() << sampler(heap, out).dispatch(1) << synchronize();
    ADD_FAILURE() << "a slot of a destroyed image was read";
  } catch (const RuntimeError &e) {
    EXPECT_THAT(e.what(), HasSubstr("argument #0 is a bindless array whose slot 0 holds a "
                                    "texture that was destroyed"));
  }
  // A mip level the application gave, destroyed.
  Image<float> base = device().create_image<float>(PixelStorage::FLOAT4, 2, 2);
  {
    Image<float> level = device().create_image<float>(PixelStorage::FLOAT4, 1, 1);
    std::vector<ImageView<float>> levels{base.view(), level.view()};
    heap.emplace_on_update(0, levels, Sampler{});
    stream() << heap.update() << synchronize();
  }
  try {
    stream() << sampler(heap, out).dispatch(1) << synchronize();
    ADD_FAILURE() << "a destroyed mip level was read";
  } catch (const RuntimeError &e) {
    EXPECT_THAT(e.what(), HasSubstr("slot 0 holds a texture that was destroyed"));
  }
  heap.emplace_on_update(0, base);
  stream() << heap.update() << sampler(heap, out).dispatch(1) << synchronize();
  EXPECT_EQ(download(out)[0], 0.f);
}

TEST_F(Conformance, TextureSamplingInEveryStorageFilterAndAddressMode) {
  std::mt19937 rng{21};
  constexpr uint32_t w = 5, h = 3;
  std::vector<float3> points = sample_points(23, false);
  Kernel1D sample = [](BindlessVar heap, BufferVar<float3> points, BufferVar<float4> out) {
    UInt i = dispatch_id().x;
    Float3 p = points.read(i);
    $for (slot, 0u, 8u) {
      out.write(i * 8u + slot, heap.tex2d(slot).sample(p.xy()));
    };
  };
  auto shader = device().compile(sample);
  Buffer<float3> point_buffer = upload(points);
  Buffer<float4> out = zeros<float4>(points.size() * 8);
  auto check = [&]<typename T>(PixelStorage storage) {
    Image<T> image = device().create_image<T>(storage, w, h);
    std::vector<std::byte> bytes = random_texels(rng, storage, w * h, !std::is_same_v<T, float>);
    BindlessArray heap = device().create_bindless_array(8);
    std::vector<HostMips> host;
    std::vector<Texel> texels = decode(storage, bytes, w * h, texel_index<T>());
    for (uint32_t filter = 0; filter < 2; ++filter)
      for (uint32_t a = 0; a < 4; ++a) {
        Sampler sampler{filter ? Sampler::Filter::LINEAR : Sampler::Filter::POINT, kAddresses[a]};
        heap.emplace_on_update(filter * 4 + a, image, sampler);
        host.push_back({{{texels, int(w), int(h), 1, sampler}}});
      }
    stream() << image.copy_from(bytes.data()) << heap.update()
             << shader(heap, point_buffer, out).dispatch(uint32_t(points.size()));
    std::vector<float4> got = download(out);
    size_t failures = 0;
    for (size_t i = 0; i < points.size(); ++i)
      for (uint32_t slot = 0; slot < 8; ++slot) {
        Texel want = host[slot].sample(points[i].x, points[i].y, 0.f);
        for (int c = 0; c < 4; ++c)
          if (std::abs(got[i * 8 + slot][c] - want[c]) > 1e-6f * std::max(1.f, std::abs(want[c])) &&
              ++failures <= 5)
            ADD_FAILURE() << kTexelNames[texel_index<T>()] << " texels, storage " << int(storage)
                          << ", " << (slot < 4 ? "point" : "linear") << " "
                          << kAddressNames[slot % 4] << " at (" << points[i].x << ", "
                          << points[i].y << ") channel " << c << ": " << got[i * 8 + slot][c]
                          << ", want " << want[c];
      }
    EXPECT_EQ(failures, 0u) << kTexelNames[texel_index<T>()] << " texels, storage "
                            << int(storage);
  };
  // Float images in every storage they may have; int and uint images in
  // theirs (8-, 16- and 32-bit integers), sampled as floats.
  for (PixelStorage storage :
       {PixelStorage::BYTE1, PixelStorage::BYTE2, PixelStorage::BYTE4, PixelStorage::SHORT1,
        PixelStorage::SHORT2, PixelStorage::SHORT4, PixelStorage::HALF1, PixelStorage::HALF2,
        PixelStorage::HALF4, PixelStorage::FLOAT1, PixelStorage::FLOAT2, PixelStorage::FLOAT4})
    check.operator()<float>(storage);
  for (PixelStorage storage :
       {PixelStorage::BYTE1, PixelStorage::BYTE2, PixelStorage::BYTE4, PixelStorage::SHORT1,
        PixelStorage::SHORT2, PixelStorage::SHORT4, PixelStorage::INT1, PixelStorage::INT2,
        PixelStorage::INT4}) {
    check.operator()<int>(storage);
    check.operator()<uint>(storage);
  }
}

TEST_F(Conformance, VolumeSamplingIsTrilinear) {
  std::mt19937 rng{22};
  constexpr uint32_t w = 4, h = 3, d = 2;
  std::vector<float3> points = sample_points(9, true);
  Kernel1D sample = [](BindlessVar heap, BufferVar<float3> points, BufferVar<float4> out) {
    UInt i = dispatch_id().x;
    $for (slot, 0u, 8u) {
      out.write(i * 8u + slot, heap.tex3d(slot).sample(points.read(i)));
    };
  };
  auto shader = device().compile(sample);
  auto check = [&]<typename T>(PixelStorage storage) {
    Volume<T> volume = device().create_volume<T>(storage, w, h, d);
    std::vector<std::byte> bytes = random_texels(rng, storage, w * h * d, !std::is_same_v<T, float>);
    std::vector<Texel> texels = decode(storage, bytes, w * h * d, texel_index<T>());
    BindlessArray heap = device().create_bindless_array(8);
    std::vector<HostMips> host;
    for (uint32_t filter = 0; filter < 2; ++filter)
      for (uint32_t a = 0; a < 4; ++a) {
        Sampler sampler{filter ? Sampler::Filter::LINEAR : Sampler::Filter::POINT, kAddresses[a]};
        heap.emplace_on_update(filter * 4 + a, volume, sampler);
        host.push_back({{{texels, int(w), int(h), int(d), sampler, true}}});
      }
    Buffer<float3> point_buffer = upload(points);
    Buffer<float4> out = zeros<float4>(points.size() * 8);
    stream() << volume.copy_from(bytes.data()) << heap.update()
             << shader(heap, point_buffer, out).dispatch(uint32_t(points.size()));
    std::vector<float4> got = download(out);
    size_t failures = 0;
    for (size_t i = 0; i < points.size(); ++i)
      for (uint32_t slot = 0; slot < 8; ++slot) {
        Texel want = host[slot].sample(points[i].x, points[i].y, points[i].z);
        for (int c = 0; c < 4; ++c)
          if (std::abs(got[i * 8 + slot][c] - want[c]) > 1e-6f * std::max(1.f, std::abs(want[c])) &&
              ++failures <= 5)
            ADD_FAILURE() << kTexelNames[texel_index<T>()] << " volume storage " << int(storage)
                          << " slot " << slot << " at (" << points[i].x << ", " << points[i].y
                          << ", " << points[i].z << ") channel " << c << ": "
                          << got[i * 8 + slot][c] << ", want " << want[c];
      }
    EXPECT_EQ(failures, 0u);
  };
  for (PixelStorage storage : {PixelStorage::BYTE4, PixelStorage::HALF2, PixelStorage::FLOAT4})
    check.operator()<float>(storage);
  check.operator()<int>(PixelStorage::INT2);
  check.operator()<uint>(PixelStorage::SHORT4);
}

TEST_F(Conformance, BindlessTexelReadsSizesAndUpdates) {
  constexpr uint32_t w = 4, h = 2;
  Image<float> image = device().create_image<float>(PixelStorage::FLOAT4, w, h);
  std::vector<float4> texels(w * h);
  for (uint32_t i = 0; i < w * h; ++i)
    texels[i] = float4{float(i), float(i) * 0.5f, -float(i), 1.f};
  Buffer<float> unused = zeros<float>(1);
  BindlessArray heap = device().create_bindless_array(4);
  heap.emplace_on_update(0, image);
  heap.emplace_on_update(1, unused);
  Kernel1D read = [](BindlessVar heap, BufferVar<float4> out, BufferVar<uint2> sizes) {
    Int i = cast<int>(dispatch_id().x);
    Int2 p = make_int2(i % 5 - 1, i / 5 - 1);  // (-1..3, -1..2): some outside
    out.write(dispatch_id().x, heap.tex2d(0u).read(p));
    $if (i == 0) {
      sizes.write(0u, heap.tex2d(0u).size());
      sizes.write(1u, heap.tex2d(1u).size());  // a buffer slot
      sizes.write(2u, heap.tex2d(3u).size());  // empty
    };
  };
  auto shader = device().compile(read);
  Buffer<float4> out = zeros<float4>(20);
  Buffer<uint2> sizes = zeros<uint2>(3);
  stream() << image.copy_from(texels.data()) << heap.update() << shader(heap, out, sizes).dispatch(20);
  std::vector<float4> got = download(out);
  for (int i = 0; i < 20; ++i) {
    int x = i % 5 - 1, y = i / 5 - 1;
    bool inside = x >= 0 && x < int(w) && y >= 0 && y < int(h);
    for (int c = 0; c < 4; ++c)
      EXPECT_EQ(got[i][c], inside ? texels[y * w + x][c] : 0.f) << x << ", " << y;
  }
  std::vector<uint2> got_sizes = download(sizes);
  EXPECT_EQ(got_sizes[0].x, w);
  EXPECT_EQ(got_sizes[0].y, h);
  EXPECT_EQ(got_sizes[1].x, 0u);
  EXPECT_EQ(got_sizes[2].y, 0u);

  // A kernel writes the image; the next use of the array sees it.
  Kernel2D fill = [](ImageFloat image) { image.write(dispatch_id().xy(), make_float4(42.f)); };
  auto fill_shader = device().compile(fill);
  stream() << fill_shader(image).dispatch(w, h) << shader(heap, out, sizes).dispatch(20);
  EXPECT_EQ(download(out)[6].x, 42.f);  // (0, 0)

  // Bad input.
  EXPECT_THROW(heap.emplace_on_update(4, image), RuntimeError);
  try {
    heap.emplace_on_update(7, unused);
    ADD_FAILURE() << "slot 7 of 4 accepted";
  } catch (const RuntimeError &e) {
    EXPECT_THAT(e.what(), HasSubstr("slot 7 is out of range (the array has 4 slots)"));
  }
}

namespace {

/// The next mip level, as the heap's downsampling makes it.
HostTexture downsample(const HostTexture &t) {
  HostTexture next = t;
  next.w = std::max(1, t.w >> 1);
  next.h = std::max(1, t.h >> 1);
  next.d = std::max(1, t.d >> 1);
  next.texels.assign(size_t(next.w) * next.h * next.d, Texel{});
  auto at = [&](int x, int y, int z) {
    return t.texels[(size_t(std::min(z, t.d - 1)) * t.h + std::min(y, t.h - 1)) * t.w +
                    std::min(x, t.w - 1)];
  };
  for (int z = 0; z < next.d; ++z)
    for (int y = 0; y < next.h; ++y)
      for (int x = 0; x < next.w; ++x) {
        Texel &out = next.texels[(size_t(z) * next.h + y) * next.w + x];
        for (int c = 0; c < 4; ++c) {
          auto plane = [&](int z) {
            return ((at(2 * x, 2 * y, z)[c] + at(2 * x + 1, 2 * y, z)[c]) +
                    at(2 * x, 2 * y + 1, z)[c]) +
                   at(2 * x + 1, 2 * y + 1, z)[c];
          };
          out[c] = t.volume ? (plane(2 * z) + plane(2 * z + 1)) * 0.125f : plane(2 * z) * 0.25f;
        }
      }
  return next;
}

float srgb_to_linear(uint8_t byte) {
  double c = double(byte) / 255.0;
  return float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
}

} // namespace

TEST_F(Conformance, MipLevelsAndSrgbDecoding) {
  std::mt19937 rng{23};
  constexpr uint32_t w = 13, h = 6;
  Image<float> image = device().create_image<float>(PixelStorage::BYTE4, w, h);
  std::vector<std::byte> bytes = random_texels(rng, PixelStorage::BYTE4, w * h);
  std::vector<Texel> linear = decode(PixelStorage::BYTE4, bytes, w * h), srgb = linear;
  for (size_t i = 0; i < srgb.size(); ++i)
    for (int c = 0; c < 3; ++c)
      srgb[i][c] = srgb_to_linear(uint8_t(bytes[4 * i + c]));
  // And a uint image (INT2), whose levels are made from its texels as floats.
  Image<uint> integer_image = device().create_image<uint>(PixelStorage::INT2, w, h);
  std::vector<std::byte> integer_bytes = random_texels(rng, PixelStorage::INT2, w * h, true);
  std::vector<Texel> integers = decode(PixelStorage::INT2, integer_bytes, w * h, texel_index<uint>());
  struct Case {
    Sampler sampler;
    TextureOptions options;
    bool integer = false;
  };
  std::vector<Case> cases{{Sampler::point(Sampler::Address::REPEAT), {0, false}},
                          {Sampler::linear(Sampler::Address::CLAMP), {0, false}},
                          {Sampler::linear(Sampler::Address::MIRROR), {3, true}},
                          {Sampler::point(Sampler::Address::ZERO), {1, true}},
                          {Sampler::linear(Sampler::Address::REPEAT), {0, false}, true}};
  BindlessArray heap = device().create_bindless_array(cases.size());
  std::vector<HostMips> host;
  for (size_t k = 0; k < cases.size(); ++k) {
    if (cases[k].integer)
      heap.emplace_on_update(k, integer_image, cases[k].sampler, cases[k].options);
    else
      heap.emplace_on_update(k, image, cases[k].sampler, cases[k].options);
    HostMips mips;
    mips.levels.push_back({cases[k].integer ? integers : cases[k].options.srgb ? srgb : linear,
                           int(w), int(h), 1, cases[k].sampler});
    uint32_t levels = cases[k].options.mip_levels == 0 ? 4u : cases[k].options.mip_levels;
    while (mips.levels.size() < levels)
      mips.levels.push_back(downsample(mips.levels.back()));
    host.push_back(std::move(mips));
  }
  EXPECT_EQ(host[0].levels.back().w, 1);  // 13x6, 6x3, 3x1, 1x1

  std::vector<float3> points = sample_points(11, false);
  const std::vector<float> levels{-1.f, 0.f, 0.3f, 1.f, 1.5f, 2.7f, 10.f};
  // One call site (loops over levels and slots), so that lavapipe compiles
  // the sampling library once, not once per case.
  auto n_levels = uint32_t(levels.size()), n_cases = uint32_t(cases.size());
  Kernel1D sample = [&](BindlessVar heap, BufferVar<float3> points, BufferVar<float> level_buffer,
                        BufferVar<float4> out) {
    UInt i = dispatch_id().x;
    Float2 uv = points.read(i).xy();
    $for (l, 0u, n_levels) {
      $for (slot, 0u, n_cases) {
        out.write((i * n_levels + l) * n_cases + slot,
                  heap.tex2d(slot).sample(uv, level_buffer.read(l)));
      };
    };
  };
  Kernel1D read = [](BindlessVar heap, BufferVar<float4> texels, BufferVar<uint2> sizes) {
    UInt i = dispatch_id().x;  // level i / 100, texel i % 100
    UInt level = i / 100u, t = i % 100u;
    texels.write(i, heap.tex2d(1u).read(make_uint2(t % 13u, t / 13u), level));
    $if (t == 0u) { sizes.write(level, heap.tex2d(1u).size(level)); };
  };
  auto sample_shader = device().compile(sample);
  auto read_shader = device().compile(read);
  Buffer<float3> point_buffer = upload(points);
  Buffer<float> level_buffer = upload(levels);
  Buffer<float4> out = zeros<float4>(points.size() * levels.size() * cases.size());
  Buffer<float4> texels = zeros<float4>(500);
  Buffer<uint2> sizes = zeros<uint2>(5);
  stream() << image.copy_from(bytes.data()) << integer_image.copy_from(integer_bytes.data())
           << heap.update()
           << sample_shader(heap, point_buffer, level_buffer, out).dispatch(uint32_t(points.size()))
           << read_shader(heap, texels, sizes).dispatch(500);
  std::vector<float4> got = download(out);
  size_t failures = 0;
  for (size_t i = 0; i < points.size(); ++i)
    for (size_t l = 0; l < levels.size(); ++l)
      for (size_t k = 0; k < cases.size(); ++k) {
        Texel want = host[k].sample(points[i].x, points[i].y, 0.f, levels[l]);
        const float4 &g = got[(i * levels.size() + l) * cases.size() + k];
        for (int c = 0; c < 4; ++c)
          if (std::abs(g[c] - want[c]) > 1e-6f * std::max(1.f, std::abs(want[c])) &&
              ++failures <= 5)
            ADD_FAILURE() << "case " << k << " level " << levels[l] << " at (" << points[i].x
                          << ", " << points[i].y << ") channel " << c << ": " << g[c]
                          << ", want " << want[c];
      }
  EXPECT_EQ(failures, 0u);

  // Texels and sizes of each level; level 4 does not exist.
  std::vector<float4> got_texels = download(texels);
  std::vector<uint2> got_sizes = download(sizes);
  for (uint32_t level = 0; level < 5; ++level) {
    const HostTexture *t = level < 4 ? &host[1].levels[level] : nullptr;
    EXPECT_EQ(got_sizes[level].x, t ? uint32_t(t->w) : 0u) << "level " << level;
    EXPECT_EQ(got_sizes[level].y, t ? uint32_t(t->h) : 0u) << "level " << level;
    for (uint32_t i = 0; i < 100; ++i) {
      int x = int(i % 13), y = int(i / 13);
      bool inside = t && x < t->w && y < t->h;
      for (int c = 0; c < 4; ++c)
        EXPECT_EQ(got_texels[level * 100 + i][c], inside ? t->texels[size_t(y) * t->w + x][c] : 0.f)
            << "level " << level << " texel " << x << ", " << y;
    }
  }

  // A volume's chain: 6x5x3, 3x2x1, 1x1x1, each texel the mean of 2x2x2.
  Volume<float> volume = device().create_volume<float>(PixelStorage::FLOAT4, 6, 5, 3);
  std::vector<std::byte> volume_bytes = random_texels(rng, PixelStorage::FLOAT4, 6 * 5 * 3);
  Sampler trilinear = Sampler::linear(Sampler::Address::REPEAT);
  BindlessArray volume_heap = device().create_bindless_array(1);
  volume_heap.emplace_on_update(0, volume, trilinear, {0, false});
  HostMips volume_mips;
  volume_mips.levels.push_back(
      {decode(PixelStorage::FLOAT4, volume_bytes, 6 * 5 * 3), 6, 5, 3, trilinear, true});
  while (volume_mips.levels.size() < 3)
    volume_mips.levels.push_back(downsample(volume_mips.levels.back()));
  std::vector<float3> volume_points = sample_points(5, true);
  Kernel1D sample_volume = [](BindlessVar heap, BufferVar<float3> points, BufferVar<float4> out) {
    UInt i = dispatch_id().x;
    $for (l, 0u, 4u) {
      out.write(i * 4u + l, heap.tex3d(0u).sample(points.read(i), cast<float>(l) * 0.6f));
    };
  };
  auto volume_shader = device().compile(sample_volume);
  Buffer<float3> volume_point_buffer = upload(volume_points);
  Buffer<float4> volume_out = zeros<float4>(volume_points.size() * 4);
  stream() << volume.copy_from(volume_bytes.data()) << volume_heap.update()
           << volume_shader(volume_heap, volume_point_buffer, volume_out)
                  .dispatch(uint32_t(volume_points.size()));
  std::vector<float4> got_volume = download(volume_out);
  failures = 0;
  for (size_t i = 0; i < volume_points.size(); ++i)
    for (uint32_t l = 0; l < 4; ++l) {
      Texel want = volume_mips.sample(volume_points[i].x, volume_points[i].y, volume_points[i].z,
                                      float(l) * 0.6f);
      for (int c = 0; c < 4; ++c)
        if (std::abs(got_volume[i * 4 + l][c] - want[c]) > 1e-6f && ++failures <= 5)
          ADD_FAILURE() << "volume level " << float(l) * 0.6f << " point " << i << " channel "
                        << c << ": " << got_volume[i * 4 + l][c] << ", want " << want[c];
    }
  EXPECT_EQ(failures, 0u);

  // Levels the application provides: 5x3 BYTE4, 2x1 HALF4, 1x1 FLOAT4.
  Image<float> level0 = device().create_image<float>(PixelStorage::BYTE4, 5, 3);
  Image<float> level1 = device().create_image<float>(PixelStorage::HALF4, 2, 1);
  Image<float> level2 = device().create_image<float>(PixelStorage::FLOAT4, 1, 1);
  std::vector<std::byte> bytes0 = random_texels(rng, PixelStorage::BYTE4, 15),
                         bytes1 = random_texels(rng, PixelStorage::HALF4, 2),
                         bytes2 = random_texels(rng, PixelStorage::FLOAT4, 1);
  Sampler bilinear = Sampler::linear(Sampler::Address::MIRROR);
  std::vector<ImageView<float>> views{level0.view(), level1.view(), level2.view()};
  BindlessArray given = device().create_bindless_array(1);
  given.emplace_on_update(0, views, bilinear);
  HostMips given_mips{{{decode(PixelStorage::BYTE4, bytes0, 15), 5, 3, 1, bilinear},
                       {decode(PixelStorage::HALF4, bytes1, 2), 2, 1, 1, bilinear},
                       {decode(PixelStorage::FLOAT4, bytes2, 1), 1, 1, 1, bilinear}}};
  Buffer<float4> given_out = zeros<float4>(points.size() * levels.size());
  Kernel1D sample_given = [&](BindlessVar heap, BufferVar<float3> points, BufferVar<float> level_buffer,
                              BufferVar<float4> out) {
    UInt i = dispatch_id().x;
    $for (l, 0u, n_levels) {
      out.write(i * n_levels + l, heap.tex2d(0u).sample(points.read(i).xy(), level_buffer.read(l)));
    };
  };
  auto given_shader = device().compile(sample_given);
  stream() << level0.copy_from(bytes0.data()) << level1.copy_from(bytes1.data())
           << level2.copy_from(bytes2.data()) << given.update()
           << given_shader(given, point_buffer, level_buffer, given_out).dispatch(uint32_t(points.size()));
  std::vector<float4> got_given = download(given_out);
  failures = 0;
  for (size_t i = 0; i < points.size(); ++i)
    for (size_t l = 0; l < levels.size(); ++l) {
      Texel want = given_mips.sample(points[i].x, points[i].y, 0.f, levels[l]);
      for (int c = 0; c < 4; ++c)
        if (std::abs(got_given[i * levels.size() + l][c] - want[c]) > 1e-6f && ++failures <= 5)
          ADD_FAILURE() << "given levels, level " << levels[l] << " point " << i << " channel " << c
                        << ": " << got_given[i * levels.size() + l][c] << ", want " << want[c];
    }
  EXPECT_EQ(failures, 0u);
  // A level whose texels change is copied again at the next use.
  std::vector<float4> white{float4{1.f, 1.f, 1.f, 1.f}};
  stream() << level2.copy_from(white.data())
           << given_shader(given, point_buffer, level_buffer, given_out).dispatch(uint32_t(points.size()));
  EXPECT_NEAR(download(given_out)[6].x, 1.f, 1e-6f);  // level 10 clamps to level 2
  std::vector<ImageView<float>> wrong{level0.view(), level2.view()};
  EXPECT_THROW(given.emplace_on_update(0, wrong, bilinear), RuntimeError);

  // Bad options.
  Image<float> half_image = device().create_image<float>(PixelStorage::HALF4, 4, 4);
  EXPECT_THROW(heap.emplace_on_update(0, half_image, Sampler{}, {1, true}), RuntimeError);
  EXPECT_THROW(heap.emplace_on_update(0, half_image, Sampler{}, {4, false}), RuntimeError);
  // sRGB decoding is for float texels only (8-bit integers are not colours).
  Image<uint> byte_integers = device().create_image<uint>(PixelStorage::BYTE4, 4, 4);
  try {
    heap.emplace_on_update(0, byte_integers, Sampler{}, {1, true});
    ADD_FAILURE() << "sRGB decoding of integer texels accepted";
  } catch (const RuntimeError &e) {
    EXPECT_THAT(e.what(), HasSubstr("sRGB decoding needs a float image or volume"));
  }
}
