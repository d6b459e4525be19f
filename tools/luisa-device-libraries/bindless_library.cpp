//===- bindless_library.cpp - bindless heap access, written in the DSL ----===//
//
// The callables luisa-lower-bindless links (bindless_heap.h describes the
// heap) and the kernels that pack textures into heaps. Out-of-range slots,
// empty slots, slots of another kind and element indices past a buffer's
// end read zero (sizes read 0); texel reads outside the texture read zero.
//
// Sampling (what the host reference of test/conformance/bindless.cpp
// replicates): see sample() below; coordinates map into a level by the
// slot's address mode: repeat (modulo the size), clamp (to the edge texel),
// mirror (repeat with every other copy mirrored) or zero (texels outside
// read as zero).
//
//===----------------------------------------------------------------------===//

#include "libraries.h"

#include "bindless_heap.h"
#include "device_library.h"

#include "luisa/dsl/syntax.h"



namespace luisa::compute::backend {

namespace {

/// The first four words of slot `slot`'s record, all a buffer slot has
/// (kind, offset or address low word, size in bytes, address high word),
/// or zeros for a slot past the end.
struct BufferRecord {
  UInt kind, offset, a, b;
  BufferRecord(const BufferVar<uint> &heap, Expr<uint> slot)
      : kind{0u}, offset{0u}, a{0u}, b{0u} {
    $if (slot < heap.read(0u)) {
      UInt base = kBindlessHeaderWords + kBindlessSlotWords * slot;
      kind = heap.read(base);
      offset = heap.read(base + 1u);
      a = heap.read(base + 2u);
      b = heap.read(base + 3u);
    };
  }
};

/// The whole record: a texture's (width a, height b, depth c, sampler,
/// levels), or zeros for a slot past the end.
struct SlotRecord : BufferRecord {
  UInt c, sampler, levels;
  SlotRecord(const BufferVar<uint> &heap, Expr<uint> slot)
      : BufferRecord{heap, slot}, c{0u}, sampler{0u}, levels{0u} {
    $if (slot < heap.read(0u)) {
      UInt base = kBindlessHeaderWords + kBindlessSlotWords * slot;
      c = heap.read(base + 4u);
      sampler = heap.read(base + 5u);
      levels = heap.read(base + 6u);
    };
  }
};

/// One mip level of a texture slot: its texels' word offset and size.
struct Level {
  UInt offset, a, b, c;
  /// Level `level` (< r.levels) of `r`.
  Level(const SlotRecord &r, Expr<uint> level) : offset{r.offset}, a{r.a}, b{r.b}, c{r.c} {
    $for (k, range(0u, level).unroll(1)) {
      offset += 4u * a * b * c;
      a = max(a >> 1u, 1u);
      b = max(b >> 1u, 1u);
      c = max(c >> 1u, 1u);
    };
  }
};

Float4 texel_at(const BufferVar<uint> &heap, const Level &l, Expr<uint3> p) {
  UInt base = l.offset + 4u * ((p.z * l.b + p.y) * l.a + p.x);
  return make_float4(as<float>(heap.read(base)), as<float>(heap.read(base + 1u)),
                     as<float>(heap.read(base + 2u)), as<float>(heap.read(base + 3u)));
}

/// Maps texel coordinate `i` into [0, n) by address mode `mode`; `inside`
/// turns false where the zero mode reads nothing.
Int address(Expr<int> i, Expr<int> n, Expr<uint> mode, Bool &inside) {
  Int result = clamp(i, 0, n - 1);
  $switch (mode) {
    $case (0u) { result = ((i % n) + n) % n; };
    $case (2u) {
      Int t = ((i % (2 * n)) + 2 * n) % (2 * n);
      result = ite(t < n, t, 2 * n - 1 - t);
    };
    $case (3u) { inside = inside & i >= 0 & i < n; };
    $default {};
  };
  return result;
}

/// The texel at (x, y, z) of a level after addressing, or zero.
Float4 fetch(const BufferVar<uint> &heap, const Level &l, Expr<uint> mode, Expr<int3> p) {
  Bool inside = true;
  Int x = address(p.x, cast<int>(l.a), mode, inside);
  Int y = address(p.y, cast<int>(l.b), mode, inside);
  Int z = address(p.z, cast<int>(l.c), mode, inside);
  Float4 texel = make_float4(0.f);
  $if (inside) { texel = texel_at(heap, l, make_uint3(cast<uint>(x), cast<uint>(y), cast<uint>(z))); };
  return texel;
}

/// Samples at mip level `level` (clamped to the levels): with a point
/// filter the nearest level's texel (floor(u w), ...); with a linear one the
/// two levels around `level`, weighted by its fraction, and in each the
/// texels around (u w - 1/2, ...), weighted by the products of the
/// coordinates' fractions. Weighted texels are summed in a fixed order
/// (lower level first; corners x fastest), so that the host can replicate
/// the result exactly. One fetch in two loops that are never unrolled keeps
/// the code small: drivers compile it once per call site (lavapipe took 40 s
/// for a kernel of three inlined copies, and as long for an unroll-by-4
/// pipeline).
Float4 sample(const BufferVar<uint> &heap, const SlotRecord &r, Expr<float3> uvw,
              Expr<float> level, bool volume) {
  Bool linear = (r.sampler & 1u) != 0u;
  UInt mode = r.sampler >> 1u;
  Float top = cast<float>(r.levels - 1u);
  Float clamped = clamp(level, 0.f, top);
  Float below = ite(linear, floor(clamped), floor(clamp(level + 0.5f, 0.f, top)));
  Float t = ite(linear, clamped - below, 0.f);
  UInt levels = ite(t > 0.f, Expr<uint>(2u), 1u);
  UInt corners = ite(linear, Expr<uint>(volume ? 8u : 4u), 1u);
  Float4 result = make_float4(0.f);
  $for (k, range(0u, levels).unroll(1)) {
    Level l{r, cast<uint>(below) + k};
    Float3 extent = make_float3(cast<float>(l.a), cast<float>(l.b), cast<float>(l.c));
    Float3 p = ite(linear, uvw * extent - 0.5f, uvw * extent);
    Float3 p0 = floor(p);
    Float3 f = p - p0;
    Int3 i = make_int3(cast<int>(p0.x), cast<int>(p0.y), volume ? cast<int>(p0.z) : Expr<int>(0));
    Float level_weight = ite(k == 0u, 1.f - t, t);
    $for (corner, range(0u, corners).unroll(1)) {
      UInt3 c = make_uint3(corner & 1u, (corner >> 1u) & 1u, corner >> 2u);
      Float3 w = ite(c == 1u, f, 1.f - f);
      Float weight = ite(linear, volume ? w.x * w.y * w.z : w.x * w.y, 1.f);
      Float4 texel = fetch(heap, l, mode, i + make_int3(c));
      result += texel * (weight * level_weight);
    };
  };
  return result;
}

} // namespace

std::string record_bindless_library() {
  // Where the buffer in `slot` starts (meaningful when buffer_size is not
  // 0): the byte offset of its copy in the heap; or its device address,
  // from the record (kind 4) or the heap's own address (header words 2 and
  // 3) plus the copy's offset. Kernels look a slot up once, not per element.
  Callable buffer_address = [](BufferVar<uint> heap, UInt slot) {
    BufferRecord r{heap, slot};
    return ite(r.kind == 1u, r.offset, 0u);
  };
  Callable buffer_pointer = [](BufferVar<uint> heap, UInt slot) {
    BufferRecord r{heap, slot};
    ULong pointer = ulong{0};
    $if (r.kind == 4u) { pointer = cast<ulong>(r.b) << ulong{32} | cast<ulong>(r.offset); }
    $elif (r.kind == 1u) {
      pointer = (cast<ulong>(heap.read(3u)) << ulong{32} | cast<ulong>(heap.read(2u))) +
                cast<ulong>(r.offset);
    };
    return pointer;
  };
  // The number of whole elements of `stride` bytes in the slot's buffer (0
  // for a slot without one).
  Callable buffer_size = [](BufferVar<uint> heap, UInt slot, UInt stride) {
    BufferRecord r{heap, slot};
    return ite(r.kind == 1u | r.kind == 4u, r.a / stride, 0u);
  };
  auto texel_read = [](bool volume) {
    return [volume](BufferVar<uint> heap, UInt slot, Int3 p, Int level) {
      SlotRecord r{heap, slot};
      Float4 texel = make_float4(0.f);
      $if (r.kind == (volume ? 3u : 2u) & level >= 0 & cast<uint>(level) < r.levels) {
        Level l{r, cast<uint>(level)};
        $if (p.x >= 0 & p.y >= 0 & p.z >= 0 & cast<uint>(p.x) < l.a & cast<uint>(p.y) < l.b &
             cast<uint>(p.z) < l.c) {
          texel = texel_at(heap, l, make_uint3(cast<uint>(p.x), cast<uint>(p.y), cast<uint>(p.z)));
        };
      };
      return texel;
    };
  };
  Callable read2d = [&](BufferVar<uint> heap, UInt slot, Int2 p, Int level) {
    return texel_read(false)(heap, slot, make_int3(p, 0), level);
  };
  Callable read3d = [&](BufferVar<uint> heap, UInt slot, Int3 p, Int level) {
    return texel_read(true)(heap, slot, p, level);
  };
  Callable sample2d = [](BufferVar<uint> heap, UInt slot, Float2 uv, Float level) {
    SlotRecord r{heap, slot};
    Float4 result = make_float4(0.f);
    $if (r.kind == 2u) { result = sample(heap, r, make_float3(uv, 0.f), level, false); };
    return result;
  };
  Callable sample3d = [](BufferVar<uint> heap, UInt slot, Float3 uvw, Float level) {
    SlotRecord r{heap, slot};
    Float4 result = make_float4(0.f);
    $if (r.kind == 3u) { result = sample(heap, r, uvw, level, true); };
    return result;
  };
  // The size of a level, (0, 0[, 0]) for another kind or a level past the last.
  auto level_size = [](BufferVar<uint> heap, UInt slot, Int level, uint32_t kind) {
    SlotRecord r{heap, slot};
    Int3 size = make_int3(0);
    $if (r.kind == kind & level >= 0 & cast<uint>(level) < r.levels) {
      Level l{r, cast<uint>(level)};
      size = make_int3(cast<int>(l.a), cast<int>(l.b), cast<int>(l.c));
    };
    return size;
  };
  Callable size2d = [&](BufferVar<uint> heap, UInt slot, Int level) {
    return level_size(heap, slot, level, 2u).xy();
  };
  Callable size3d = [&](BufferVar<uint> heap, UInt slot, Int level) {
    return level_size(heap, slot, level, 3u);
  };
  Kernel1D library = [&](BufferVar<uint> heap, BufferVar<float> sink) {
    UInt a = buffer_address(heap, 0u) + buffer_size(heap, 0u, 4u) +
             cast<uint>(buffer_pointer(heap, 0u));
    Float4 t = read2d(heap, 0u, make_int2(0), 0) + read3d(heap, 0u, make_int3(0), 0) +
               sample2d(heap, 0u, make_float2(0.f), 0.f) + sample3d(heap, 0u, make_float3(0.f), 0.f);
    Int s = size2d(heap, 0u, 0).x + size3d(heap, 0u, 0).x;
    sink.write(0u, t.x + cast<float>(a) + cast<float>(s));
  };
  return library_bytecode(library.shader_module(), {
      {detail::name_of(*buffer_address.function()), "luisa.bindless.buffer_address"},
      {detail::name_of(*buffer_pointer.function()), "luisa.bindless.buffer_pointer"},
      {detail::name_of(*buffer_size.function()), "luisa.bindless.buffer_size"},
      {detail::name_of(*read2d.function()), "luisa.bindless.read2d"},
      {detail::name_of(*read3d.function()), "luisa.bindless.read3d"},
      {detail::name_of(*sample2d.function()), "luisa.bindless.sample2d"},
      {detail::name_of(*sample3d.function()), "luisa.bindless.sample3d"},
      {detail::name_of(*size2d.function()), "luisa.bindless.size2d"},
      {detail::name_of(*size3d.function()), "luisa.bindless.size3d"}});
}

/// The kernels that pack an image or volume into a heap: one thread per
/// texel, four words each (integer texels converted to float); sRGB colour
/// channels through the heap's table.
ShaderModule bindless_pack_module(uint32_t dimension, uint32_t texel) {
  auto store = [](BufferVar<uint> &heap, Expr<uint> base, Float4 t, Expr<uint> srgb,
                  Expr<uint> table) {
    $if (srgb != 0u) {
      for (int c = 0; c < 3; ++c) {
        UInt byte = cast<uint>(round(t[c] * 255.f));
        t[c] = as<float>(heap.read(table + byte));
      }
    };
    for (uint32_t c = 0; c < 4; ++c)
      heap.write(base + c, as<uint>(t[c]));
  };
  auto pack = [&]<typename T>() {
    if (dimension == 2) {
      Kernel2D kernel = [&](ImageVar<T> image, BufferVar<uint> heap, UInt word_offset, UInt srgb,
                            UInt table) {
        UInt2 p = dispatch_id().xy();
        store(heap, word_offset + 4u * (p.y * dispatch_size().x + p.x),
              cast<float4>(image.read(p)), srgb, table);
      };
      return kernel.shader_module();
    }
    Kernel3D kernel = [&](VolumeVar<T> volume, BufferVar<uint> heap, UInt word_offset, UInt srgb,
                          UInt table) {
      UInt3 p = dispatch_id();
      UInt3 n = dispatch_size();
      store(heap, word_offset + 4u * ((p.z * n.y + p.y) * n.x + p.x),
            cast<float4>(volume.read(p)), srgb, table);
    };
    return kernel.shader_module();
  };
  if (texel == 1)
    return pack.operator()<int>();
  if (texel == 2)
    return pack.operator()<uint>();
  return pack.operator()<float>();
}

/// The kernel that makes a mip level from the one before: each texel the
/// mean of the 2x2 (volumes 2x2x2) texels it covers, clamped at odd edges,
/// summed in order: ((t00 + t10) + t01) + t11, then the next z.
ShaderModule bindless_downsample_module() {
  Kernel3D downsample = [](BufferVar<uint> heap, UInt from, UInt to, UInt w, UInt h, UInt d,
                           UInt volume) {
    UInt3 p = dispatch_id();
    UInt3 n = dispatch_size();
    auto texel = [&](Expr<uint> x, Expr<uint> y, Expr<uint> z) {
      UInt base = from + 4u * ((min(z, d - 1u) * h + min(y, h - 1u)) * w + min(x, w - 1u));
      return make_float4(as<float>(heap.read(base)), as<float>(heap.read(base + 1u)),
                         as<float>(heap.read(base + 2u)), as<float>(heap.read(base + 3u)));
    };
    UInt x = 2u * p.x, y = 2u * p.y, z = 2u * p.z;
    Float4 sum = ((texel(x, y, z) + texel(x + 1u, y, z)) + texel(x, y + 1u, z)) +
                 texel(x + 1u, y + 1u, z);
    Float4 mean = sum * 0.25f;
    $if (volume != 0u) {
      Float4 far = ((texel(x, y, z + 1u) + texel(x + 1u, y, z + 1u)) + texel(x, y + 1u, z + 1u)) +
                   texel(x + 1u, y + 1u, z + 1u);
      mean = (sum + far) * 0.125f;
    };
    UInt base = to + 4u * ((p.z * n.y + p.y) * n.x + p.x);
    for (uint32_t c = 0; c < 4; ++c)
      heap.write(base + c, as<uint>(mean[c]));
  };
  return downsample.shader_module();
}

} // namespace luisa::compute::backend
