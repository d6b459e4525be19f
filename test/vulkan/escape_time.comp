// The oracle of test/vulkan/GlslOracleTest.cpp: the same computation as the
// DSL kernel there, written in GLSL, compiled by glslangValidator and bound
// through Luisa's SPIR-V kernel ABI (luisa/codegen/spirv/SpirvCodegen.h):
// binding 0 the argument buffer (the output view as (first element, count),
// then the values), binding 1 the output buffer, the dispatch size as a push
// constant.
#version 460
#extension GL_EXT_scalar_block_layout : require
layout(local_size_x = 256, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, scalar) readonly buffer Arguments {
  uvec2 out_view;
  uint max_iterations;
  float scale;
} args;
layout(set = 0, binding = 1, scalar) buffer Output { uint data[]; } result;
layout(push_constant) uniform Dispatch { uvec4 size; } dispatch;

uint hash(uint x) {
  x ^= x >> 16u;
  x *= 0x7feb352du;
  x ^= x >> 15u;
  x *= 0x846ca68bu;
  x ^= x >> 16u;
  return x;
}

void main() {
  uvec3 id = gl_GlobalInvocationID;
  if (any(greaterThanEqual(id, dispatch.size.xyz)))
    return;
  uint i = id.x;
  // precise: every operation rounds once (NoContraction), as Luisa's
  // kernels do.
  precise float cx = float(i % 64u) * args.scale - 2.0;
  precise float cy = float(i / 64u) * args.scale - 1.0;
  precise float x = 0.0, y = 0.0;
  uint n = 0u;
  for (uint k = 0u; k < args.max_iterations; k++) {
    if (x * x + y * y > 4.0)
      break;
    precise float t = x * x - y * y + cx;
    y = 2.0 * x * y + cy;
    x = t;
    n++;
  }
  uint h = hash(i);
  switch (h % 3u) {
  case 0u:
    h = h ^ n;
    break;
  case 1u:
    h = h + n * 7u;
    break;
  default:
    h = h - n;
    break;
  }
  result.data[args.out_view.x + i] = h;
}
