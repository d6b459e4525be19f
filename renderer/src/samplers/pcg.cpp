//===- pcg.cpp - hashing and permutations the samplers share ---------------===//

#include "pcg.h"

namespace luisa::render::device {

using namespace luisa::compute;

UInt hash_combine(Expr<uint> a, Expr<uint> b) { return pcg_hash(a ^ pcg_hash(b)); }

UInt permute(Expr<uint> index, uint32_t n, Expr<uint> seed) {
  // Kensler's cycle-walking permutation over the next power of two.
  uint32_t w = n - 1u;
  w |= w >> 1u;
  w |= w >> 2u;
  w |= w >> 4u;
  w |= w >> 8u;
  w |= w >> 16u;
  UInt i = index;
  UInt p = seed;
  $loop {
    i = i ^ p;
    i = i * 0xe170893du;
    i = i ^ (p >> 16u);
    i = i ^ ((i & w) >> 4u);
    i = i ^ (p >> 8u);
    i = i * 0x0929eb3fu;
    i = i ^ (p >> 23u);
    i = i ^ ((i & w) >> 1u);
    i = i * (1u | (p >> 27u));
    i = i * 0x6935fa69u;
    i = i ^ ((i & w) >> 11u);
    i = i * 0x74dcb303u;
    i = i ^ ((i & w) >> 2u);
    i = i * 0x9e501cc3u;
    i = i ^ ((i & w) >> 2u);
    i = i * 0xc860a3dfu;
    i = i & w;
    i = i ^ (i >> 5u);
    $if (i < n) { $break; };
  };
  return (i + seed) % n;
}

Float randfloat(Expr<uint> index, Expr<uint> seed) {
  UInt i = index;
  i = i ^ seed;
  i = i ^ (i >> 17u);
  i = i ^ (i >> 10u);
  i = i * 0xb36534e5u;
  i = i ^ (i >> 12u);
  i = i ^ (i >> 21u);
  i = i * 0x93fc4795u;
  i = i ^ 0xdf6e307fu;
  i = i ^ (i >> 17u);
  i = i * (1u | (seed >> 18u));
  return uint_to_unit_float(i);
}

UInt reverse_bits(Expr<uint> value) {
  UInt x = value;
  x = ((x >> 1u) & 0x55555555u) | ((x & 0x55555555u) << 1u);
  x = ((x >> 2u) & 0x33333333u) | ((x & 0x33333333u) << 2u);
  x = ((x >> 4u) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4u);
  x = ((x >> 8u) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8u);
  return (x >> 16u) | (x << 16u);
}

Float PcgState::next_1d() {
  _state = _state * 747796405u + 2891336453u;
  UInt word = ((_state >> ((_state >> 28u) + 4u)) ^ _state) * 277803737u;
  return uint_to_unit_float((word >> 22u) ^ word);
}

Float2 PcgState::next_2d() {
  Float a = next_1d();
  Float b = next_1d();
  return make_float2(a, b);
}

} // namespace luisa::render::device
