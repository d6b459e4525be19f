//===- bindless_library.cpp - bindless heap access, written in the DSL ----===//
//
// The callables luisa-lower-bindless links (bindless_heap.h describes the
// heap) and the kernels that pack textures into heaps. Out-of-range slots,
// empty slots, slots of another kind and element indices past a buffer's
// end read zero (sizes read 0); texel reads outside the texture read zero.
//
// Sampling: with a point filter the texel (floor(u w), floor(v h)); with a
// linear one, x = u w - 1/2, y = v h - 1/2, the four texels around
// (floor x, floor y) weighted by the fractions (eight for volumes), each
// coordinate mapped by the slot's address mode: repeat (modulo the size),
// clamp (to the edge texel), mirror (repeat with every other copy mirrored)
// or zero (texels outside read as zero).
//
//===----------------------------------------------------------------------===//

#include "bindless_heap.h"

#include "device_library.h"

#include "luisa/dsl/syntax.h"



namespace luisa::compute::backend {

namespace {

/// The words of slot `slot`'s record, or zeros for a slot past the end.
struct SlotRecord {
  UInt kind, offset, a, b, c, sampler;
  SlotRecord(const BufferVar<uint> &heap, Expr<uint> slot)
      : kind{0u}, offset{0u}, a{0u}, b{0u}, c{0u}, sampler{0u} {
    $if (slot < heap.read(0u)) {
      UInt base = kBindlessHeaderWords + kBindlessSlotWords * slot;
      kind = heap.read(base);
      offset = heap.read(base + 1u);
      a = heap.read(base + 2u);
      b = heap.read(base + 3u);
      c = heap.read(base + 4u);
      sampler = heap.read(base + 5u);
    };
  }
};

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

/// The texel at (x, y, z) after addressing, or zero.
Float4 fetch(const BufferVar<uint> &heap, const SlotRecord &r, Expr<int3> p) {
  Bool inside = true;
  Int x = address(p.x, cast<int>(r.a), r.sampler >> 1u, inside);
  Int y = address(p.y, cast<int>(r.b), r.sampler >> 1u, inside);
  Int z = address(p.z, cast<int>(r.c), r.sampler >> 1u, inside);
  Float4 texel = make_float4(0.f);
  $if (inside) {
    UInt index = (cast<uint>(z) * r.b + cast<uint>(y)) * r.a + cast<uint>(x);
    UInt base = r.offset + 4u * index;
    texel = make_float4(as<float>(heap.read(base)), as<float>(heap.read(base + 1u)),
                        as<float>(heap.read(base + 2u)), as<float>(heap.read(base + 3u)));
  };
  return texel;
}

Float4 sample(const BufferVar<uint> &heap, const SlotRecord &r, Expr<float3> uvw, bool volume) {
  Float3 extent = make_float3(cast<float>(r.a), cast<float>(r.b), cast<float>(r.c));
  Float4 result = make_float4(0.f);
  $if ((r.sampler & 1u) == 0u) {
    Float3 p = floor(uvw * extent);
    result = fetch(heap, r, make_int3(cast<int>(p.x), cast<int>(p.y), volume ? cast<int>(p.z) : Expr<int>(0)));
  } $else {
    Float3 p = uvw * extent - 0.5f;
    Float3 p0 = floor(p);
    Float3 f = p - p0;
    Int3 i = make_int3(cast<int>(p0.x), cast<int>(p0.y), volume ? cast<int>(p0.z) : Expr<int>(0));
    auto bilinear = [&](Expr<int> z) {
      Float4 t00 = fetch(heap, r, make_int3(i.x, i.y, z));
      Float4 t10 = fetch(heap, r, make_int3(i.x + 1, i.y, z));
      Float4 t01 = fetch(heap, r, make_int3(i.x, i.y + 1, z));
      Float4 t11 = fetch(heap, r, make_int3(i.x + 1, i.y + 1, z));
      Float4 bottom = t00 * (1.f - f.x) + t10 * f.x;
      Float4 top = t01 * (1.f - f.x) + t11 * f.x;
      return bottom * (1.f - f.y) + top * f.y;
    };
    if (volume)
      result = bilinear(i.z) * (1.f - f.z) + bilinear(i.z + 1) * f.z;
    else
      result = bilinear(Int{0});
  };
  return result;
}

std::string record_library() {
  // The byte offset of element `index` of the buffer in `slot`, or ~0u.
  Callable buffer_address = [](BufferVar<uint> heap, UInt slot, UInt index, UInt stride) {
    SlotRecord r{heap, slot};
    UInt address = ~0u;
    $if (r.kind == 1u & index < r.a / stride) { address = r.offset + index * stride; };
    return address;
  };
  Callable buffer_size = [](BufferVar<uint> heap, UInt slot, UInt stride) {
    SlotRecord r{heap, slot};
    return ite(r.kind == 1u, r.a / stride, 0u);
  };
  auto texel_read = [](bool volume) {
    return [volume](BufferVar<uint> heap, UInt slot, Int3 p) {
      SlotRecord r{heap, slot};
      Float4 texel = make_float4(0.f);
      $if (r.kind == (volume ? 3u : 2u) & p.x >= 0 & p.y >= 0 & p.z >= 0 &
           cast<uint>(p.x) < r.a & cast<uint>(p.y) < r.b & cast<uint>(p.z) < r.c) {
        UInt base = r.offset + 4u * ((cast<uint>(p.z) * r.b + cast<uint>(p.y)) * r.a + cast<uint>(p.x));
        texel = make_float4(as<float>(heap.read(base)), as<float>(heap.read(base + 1u)),
                            as<float>(heap.read(base + 2u)), as<float>(heap.read(base + 3u)));
      };
      return texel;
    };
  };
  Callable read2d = [&](BufferVar<uint> heap, UInt slot, Int2 p, Int level) {
    return texel_read(false)(heap, slot, make_int3(p, 0));
  };
  Callable read3d = [&](BufferVar<uint> heap, UInt slot, Int3 p, Int level) {
    return texel_read(true)(heap, slot, p);
  };
  Callable sample2d = [](BufferVar<uint> heap, UInt slot, Float2 uv, Float level) {
    SlotRecord r{heap, slot};
    Float4 result = make_float4(0.f);
    $if (r.kind == 2u) { result = sample(heap, r, make_float3(uv, 0.f), false); };
    return result;
  };
  Callable sample3d = [](BufferVar<uint> heap, UInt slot, Float3 uvw, Float level) {
    SlotRecord r{heap, slot};
    Float4 result = make_float4(0.f);
    $if (r.kind == 3u) { result = sample(heap, r, uvw, true); };
    return result;
  };
  Callable size2d = [](BufferVar<uint> heap, UInt slot, Int level) {
    SlotRecord r{heap, slot};
    return ite(r.kind == 2u, make_int2(cast<int>(r.a), cast<int>(r.b)), make_int2(0));
  };
  Callable size3d = [](BufferVar<uint> heap, UInt slot, Int level) {
    SlotRecord r{heap, slot};
    return ite(r.kind == 3u, make_int3(cast<int>(r.a), cast<int>(r.b), cast<int>(r.c)), make_int3(0));
  };
  Kernel1D library = [&](BufferVar<uint> heap, BufferVar<float> sink) {
    UInt a = buffer_address(heap, 0u, 0u, 4u) + buffer_size(heap, 0u, 4u);
    Float4 t = read2d(heap, 0u, make_int2(0), 0) + read3d(heap, 0u, make_int3(0), 0) +
               sample2d(heap, 0u, make_float2(0.f), 0.f) + sample3d(heap, 0u, make_float3(0.f), 0.f);
    Int s = size2d(heap, 0u, 0).x + size3d(heap, 0u, 0).x;
    sink.write(0u, t.x + cast<float>(a) + cast<float>(s));
  };
  return library_bytecode(library.shader_module(), {
      {detail::name_of(*buffer_address.function()), "luisa.bindless.buffer_address"},
      {detail::name_of(*buffer_size.function()), "luisa.bindless.buffer_size"},
      {detail::name_of(*read2d.function()), "luisa.bindless.read2d"},
      {detail::name_of(*read3d.function()), "luisa.bindless.read3d"},
      {detail::name_of(*sample2d.function()), "luisa.bindless.sample2d"},
      {detail::name_of(*sample3d.function()), "luisa.bindless.sample3d"},
      {detail::name_of(*size2d.function()), "luisa.bindless.size2d"},
      {detail::name_of(*size3d.function()), "luisa.bindless.size3d"}});
}

} // namespace

const std::string &bindless_library() {
  static const std::string library = record_library();
  return library;
}

/// The kernels that pack a float image or volume into a heap: one thread per
/// texel, four words each.
ShaderModule bindless_pack_module(uint32_t dimension) {
  if (dimension == 2) {
    Kernel2D pack = [](ImageFloat image, BufferVar<uint> heap, UInt word_offset) {
      UInt2 p = dispatch_id().xy();
      Float4 t = image.read(p);
      UInt base = word_offset + 4u * (p.y * dispatch_size().x + p.x);
      heap.write(base, as<uint>(t.x));
      heap.write(base + 1u, as<uint>(t.y));
      heap.write(base + 2u, as<uint>(t.z));
      heap.write(base + 3u, as<uint>(t.w));
    };
    return pack.shader_module();
  }
  Kernel3D pack = [](VolumeVar<float> volume, BufferVar<uint> heap, UInt word_offset) {
    UInt3 p = dispatch_id();
    UInt3 n = dispatch_size();
    Float4 t = volume.read(p);
    UInt base = word_offset + 4u * ((p.z * n.y + p.y) * n.x + p.x);
    heap.write(base, as<uint>(t.x));
    heap.write(base + 1u, as<uint>(t.y));
    heap.write(base + 2u, as<uint>(t.z));
    heap.write(base + 3u, as<uint>(t.w));
  };
  return pack.shader_module();
}

} // namespace luisa::compute::backend
