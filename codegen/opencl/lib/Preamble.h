//===- Preamble.h - OpenCL C helpers of generated programs ------*- C++ -*-===//
//
// The functions every generated program may call: half conversions (fp16
// values live in float registers and ushort memory, since OpenCL 1.2 without
// cl_khr_fp16 allows `half` only behind pointers), the image texel access of
// the images-in-buffers ABI, float atomics by compare-and-swap, and the few
// integer built-ins OpenCL 1.2 lacks. With bounds checks kBoundsCheckPreamble
// follows: recording errors in `luisa_errors` (at the indices of
// ErrorRecord, luisa/codegen/opencl/ABI.h).
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_CODEGEN_OPENCL_PREAMBLE_H
#define LUISA_CODEGEN_OPENCL_PREAMBLE_H

namespace luisa::opencl {

inline constexpr const char *kPreamble = R"CLC(
/* fp16: float registers rounded to half after every operation, ushort memory. */
inline float luisa_f16_to_f32(ushort h) { return vload_half(0, (const half *)&h); }
inline ushort luisa_f32_to_f16(float x) {
  ushort h;
  vstore_half_rte(x, 0, (half *)&h);
  return h;
}
inline float luisa_rh(float x) { return luisa_f16_to_f32(luisa_f32_to_f16(x)); }
#define LUISA_HALF_VECTOR(N)                                                   \
  inline float##N luisa_f16_to_f32##N(ushort##N h) {                          \
    return vload_half##N(0, (const half *)&h);                               \
  }                                                                            \
  inline ushort##N luisa_f32_to_f16##N(float##N x) {                          \
    ushort##N h;                                                               \
    vstore_half##N##_rte(x, 0, (half *)&h);                                    \
    return h;                                                                  \
  }                                                                            \
  inline float##N luisa_rh##N(float##N x) {                                    \
    return luisa_f16_to_f32##N(luisa_f32_to_f16##N(x));                        \
  }
LUISA_HALF_VECTOR(2)
LUISA_HALF_VECTOR(3)
LUISA_HALF_VECTOR(4)

/* Integer built-ins OpenCL 1.2 does not have. */
inline uint luisa_ctz32(uint x) { return x == 0u ? 32u : popcount((x & (0u - x)) - 1u); }
inline ulong luisa_ctz64(ulong x) { return x == 0ul ? 64ul : popcount((x & (0ul - x)) - 1ul); }
inline ushort luisa_ctz16(ushort x) { return x == 0 ? (ushort)16 : (ushort)popcount((ushort)((x & (ushort)(0 - x)) - 1)); }
inline uchar luisa_ctz8(uchar x) { return x == 0 ? (uchar)8 : (uchar)popcount((uchar)((x & (uchar)(0 - x)) - 1)); }

/* Floats: NaN-propagating min and max (arith.minimumf / maximumf). */
inline float luisa_minimumf(float a, float b) { return isnan(a) || isnan(b) ? a + b : (a == b ? (signbit(a) ? a : b) : fmin(a, b)); }
inline float luisa_maximumf(float a, float b) { return isnan(a) || isnan(b) ? a + b : (a == b ? (signbit(a) ? b : a) : fmax(a, b)); }

/* Float atomics by compare-and-swap on the bits. */
#define LUISA_FLOAT_ATOMIC(name, expr)                                         \
  inline float luisa_atomic_##name##_f32(volatile __global float *p, float v) { \
    volatile __global uint *u = (volatile __global uint *)p;                   \
    uint old = *u, assumed;                                                    \
    do {                                                                       \
      assumed = old;                                                           \
      float x = as_float(assumed);                                             \
      old = atomic_cmpxchg(u, assumed, as_uint(expr));                         \
    } while (old != assumed);                                                  \
    return as_float(old);                                                      \
  }
LUISA_FLOAT_ATOMIC(add, x + v)
LUISA_FLOAT_ATOMIC(sub, x - v)
LUISA_FLOAT_ATOMIC(min, fmin(x, v))
LUISA_FLOAT_ATOMIC(max, fmax(x, v))

/* Images in buffers: desc = (width, height, depth, PixelStorage). Storage
   codes come in threes (1, 2, 4 channels) of byte, short, int, half and
   float; missing channels read (0, 0, 0, 1); texels outside the image read
   zero and are not written. */
inline uint luisa_texel_channels(uint storage) { uint k = storage % 3u; return k == 0u ? 1u : (k == 1u ? 2u : 4u); }
inline uint luisa_texel_channel_size(uint storage) { uint k = storage / 3u; return k == 0u ? 1u : (k == 1u || k == 3u ? 2u : 4u); }
inline bool luisa_texel_inside(uint4 d, uint3 c) { return c.x < d.x && c.y < d.y && c.z < d.z; }
inline size_t luisa_texel_offset(uint4 d, uint3 c) {
  return (((size_t)c.z * d.y + c.y) * d.x + c.x) * luisa_texel_channels(d.w) * luisa_texel_channel_size(d.w);
}
inline float4 luisa_image_read_float(__global const uchar *p, uint4 d, uint3 c) {
  if (!luisa_texel_inside(d, c)) return (float4)(0.0f);
  __global const uchar *t = p + luisa_texel_offset(d, c);
  /* FLOAT4 and INT4: four 32-bit lanes, copied as bits. */
  if (d.w == 8u || d.w == 14u) return as_float4(vload4(0, (__global const uint *)t));
  float v[4] = {0.0f, 0.0f, 0.0f, 1.0f};
  uint n = luisa_texel_channels(d.w), kind = d.w / 3u;
  for (uint i = 0u; i < n; ++i) {
    if (kind == 0u) v[i] = (float)t[i] / 255.0f;
    else if (kind == 1u) v[i] = (float)((__global const ushort *)t)[i] / 65535.0f;
    else if (kind == 3u) v[i] = vload_half(i, (__global const half *)t);
    else v[i] = as_float(((__global const uint *)t)[i]);
  }
  return (float4)(v[0], v[1], v[2], v[3]);
}
inline uint4 luisa_image_read_int(__global const uchar *p, uint4 d, uint3 c, bool is_signed) {
  if (!luisa_texel_inside(d, c)) return (uint4)(0u);
  __global const uchar *t = p + luisa_texel_offset(d, c);
  if (d.w == 8u || d.w == 14u) return vload4(0, (__global const uint *)t);
  uint v[4] = {0u, 0u, 0u, 1u};
  uint n = luisa_texel_channels(d.w), kind = d.w / 3u;
  for (uint i = 0u; i < n; ++i) {
    if (kind == 0u) v[i] = is_signed ? (uint)(int)(char)t[i] : (uint)t[i];
    else if (kind == 1u) v[i] = is_signed ? (uint)(int)((__global const short *)t)[i] : (uint)((__global const ushort *)t)[i];
    else if (kind == 3u) v[i] = (uint)(int)vload_half(i, (__global const half *)t);
    else v[i] = ((__global const uint *)t)[i];
  }
  return (uint4)(v[0], v[1], v[2], v[3]);
}
inline void luisa_image_write_float(__global uchar *p, uint4 d, uint3 c, float4 x) {
  if (!luisa_texel_inside(d, c)) return;
  __global uchar *t = p + luisa_texel_offset(d, c);
  if (d.w == 8u || d.w == 14u) { vstore4(as_uint4(x), 0, (__global uint *)t); return; }
  float v[4] = {x.s0, x.s1, x.s2, x.s3};
  uint n = luisa_texel_channels(d.w), kind = d.w / 3u;
  for (uint i = 0u; i < n; ++i) {
    float f = isnan(v[i]) ? 0.0f : clamp(v[i], 0.0f, 1.0f);
    if (kind == 0u) t[i] = (uchar)round(f * 255.0f);
    else if (kind == 1u) ((__global ushort *)t)[i] = (ushort)round(f * 65535.0f);
    else if (kind == 3u) vstore_half_rte(v[i], i, (__global half *)t);
    else ((__global uint *)t)[i] = as_uint(v[i]);
  }
}
inline void luisa_image_write_int(__global uchar *p, uint4 d, uint3 c, uint4 x) {
  if (!luisa_texel_inside(d, c)) return;
  __global uchar *t = p + luisa_texel_offset(d, c);
  if (d.w == 8u || d.w == 14u) { vstore4(x, 0, (__global uint *)t); return; }
  uint v[4] = {x.s0, x.s1, x.s2, x.s3};
  uint n = luisa_texel_channels(d.w), kind = d.w / 3u;
  for (uint i = 0u; i < n; ++i) {
    if (kind == 0u) t[i] = (uchar)v[i];
    else if (kind == 1u) ((__global ushort *)t)[i] = (ushort)v[i];
    else if (kind == 3u) vstore_half_rte((float)(int)v[i], i, (__global half *)t);
    else ((__global uint *)t)[i] = v[i];
  }
}
)CLC";

/// With bounds checks, after kPreamble: recording accesses out of range in
/// the kernel's `luisa_errors` buffer (ErrorRecord of OpenCLCodegen.h).
inline constexpr const char *kBoundsCheckPreamble = R"CLC(
/* Bounds checks. luisa_errors: [0] count (low bits), [1] claimed, then the
   first error: [2] argument, [3] index or x, [4] size or width, [5] site,
   [6] kind (0 buffer, 1 texel), [7] y, [8] z, [9] height, [10] depth;
   [11] count (high bits). */
inline void luisa_record_error(__global uint *e, uint kind, uint argument, uint site, uint3 at, uint3 extent) {
  if (atomic_inc(&e[0]) == 0xffffffffu) atomic_inc(&e[11]);
  if (atomic_cmpxchg(&e[1], 0u, 1u) != 0u) return;
  e[2] = argument; e[3] = at.x; e[4] = extent.x; e[5] = site;
  e[6] = kind; e[7] = at.y; e[8] = at.z; e[9] = extent.y; e[10] = extent.z;
}
/* Whether index < size; records the error if not. */
inline bool luisa_check_index(__global uint *e, uint argument, uint index, uint size, uint site) {
  if (index < size) return true;
  luisa_record_error(e, 0u, argument, site, (uint3)(index, 0u, 0u), (uint3)(size, 1u, 1u));
  return false;
}
/* Whether texel c is inside the image of descriptor d; records the error if not. */
inline bool luisa_check_texel(__global uint *e, uint argument, uint4 d, uint3 c, uint site) {
  if (luisa_texel_inside(d, c)) return true;
  luisa_record_error(e, 1u, argument, site, c, d.xyz);
  return false;
}
)CLC";

} // namespace luisa::opencl

#endif // LUISA_CODEGEN_OPENCL_PREAMBLE_H
