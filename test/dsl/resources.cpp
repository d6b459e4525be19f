// RUN: luisa-dsl-tests buffers | FileCheck %s --check-prefix=BUF
// RUN: luisa-dsl-tests atomics | FileCheck %s --check-prefix=ATOMIC
// RUN: luisa-dsl-tests images | FileCheck %s --check-prefix=IMG

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

struct Particle {
  float3 position;
  float mass;
};
LUISA_STRUCT(Particle, position, mass) {};

// BUF-LABEL: luisa.kernel @scale_{{[0-9]+}}(%arg0: !luisa.buffer<f32>, %arg1: f32, %arg2: !luisa.buffer<!Particle>) dimension(1)
// BUF:         %[[I:.*]] = vector.extract %dispatch_id[0]
// BUF:         luisa.buffer_size %arg0 : !luisa.buffer<f32>
// BUF:         %[[X:.*]] = luisa.buffer_read %arg0[%{{.*}}] : !luisa.buffer<f32>
// BUF:         %[[Y:.*]] = arith.mulf %[[X]], %{{.*}} : f32
// BUF:         luisa.buffer_write %arg0[%{{.*}}], %[[Y]] : !luisa.buffer<f32>
// BUF:         luisa.buffer_read %arg2[%{{.*}}] : !luisa.buffer<!Particle>
// BUF:         luisa.buffer_write %arg2[%{{.*}}], %{{.*}} : !luisa.buffer<!Particle>
LUISA_DSL_TEST(buffers) {
  Kernel1D k{"scale", [](BufferFloat buf, Float factor, BufferVar<Particle> particles) {
    UInt i = dispatch_id().x;
    $if (i < buf.size()) {
      buf.write(i, buf.read(i) * factor);
      Var p = particles.read(i);
      p.mass = p.mass * factor;
      particles.write(i, p);
    };
  }};
  test::print(k);
}

// ATOMIC-LABEL: luisa.kernel @atomics
// ATOMIC:         luisa.atomic add %arg0[%{{.*}}], %{{.*}} : !luisa.buffer<i32>
// ATOMIC:         luisa.atomic umax %arg1[%{{.*}}], %{{.*}} : !luisa.buffer<i32>
// ATOMIC:         luisa.atomic min %arg0[%{{.*}}], %{{.*}} : !luisa.buffer<i32>
// ATOMIC:         luisa.atomic xor %arg1
// ATOMIC:         luisa.atomic add %arg2[%{{.*}}], %{{.*}} : !luisa.buffer<f32>
// ATOMIC:         luisa.atomic_cas %arg0[%{{.*}}], %{{.*}}, %{{.*}} : !luisa.buffer<i32>
// ATOMIC:         luisa.atomic exchange %arg2
LUISA_DSL_TEST(atomics) {
  Kernel1D k{"atomics", [](BufferInt ints, BufferUInt uints, BufferFloat floats) {
    UInt i = dispatch_id().x;
    Int old = ints.atomic(0).fetch_add(1);
    UInt top = uints.atomic(1u).fetch_max(i);
    Int low = ints.atomic(2).fetch_min(-1);
    uints.atomic(3).fetch_xor(top);
    floats.atomic(i).fetch_add(0.5f);
    Int seen = ints.atomic(4).compare_exchange(old, low);
    floats.atomic(5).exchange(cast<float>(seen));
  }};
  test::print(k);
}

// IMG-LABEL: luisa.kernel @images
// IMG:         luisa.image_size %arg0 : !luisa.image<f32>
// IMG:         luisa.image_read %arg0[%{{.*}}] : !luisa.image<f32>
// IMG:         luisa.image_read %arg1[%{{.*}}] : !luisa.volume<u32>
// IMG:         luisa.image_write %arg0[%{{.*}}], %{{.*}} : !luisa.image<f32>
LUISA_DSL_TEST(images) {
  Kernel2D k{"images", [](ImageFloat image, VolumeVar<uint> volume) {
    UInt2 xy = dispatch_id().xy();
    $if (all(xy < image.size())) {
      Float4 color = image.read(xy);
      Float4 v = cast<float4>(volume.read(make_uint3(xy, 0u)));
      image.write(xy, color * 0.5f + v);
    };
  }};
  test::print(k);
}
