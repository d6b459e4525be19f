// RUN: luisa-dsl-tests vectors | FileCheck %s --check-prefix=VEC
// RUN: luisa-dsl-tests matrices | FileCheck %s --check-prefix=MAT
// RUN: luisa-dsl-tests arrays | FileCheck %s --check-prefix=ARR

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

// VEC-LABEL: luisa.callable @vectors
// Reading a component of a variable addresses it.
// VEC:         %[[X:.*]] = luisa.member %{{.*}}[0] : !luisa.ref<vector<3xf32>>
// VEC:         luisa.load %[[X]] : !luisa.ref<f32>
// Writing one stores through its address.
// VEC:         %[[Y:.*]] = luisa.member %arg1[1] : !luisa.ref<vector<3xf32>>
// VEC:         luisa.store %{{.*}}, %[[Y]] : !luisa.ref<f32>
// Swizzles shuffle.
// VEC:         vector.shuffle %{{.*}}, %{{.*}} [2, 1, 0] : vector<3xf32>, vector<3xf32>
// VEC:         vector.shuffle %{{.*}}, %{{.*}} [0, 1] : vector<3xf32>, vector<3xf32>
// A component of a value is extracted.
// VEC:         vector.extract %{{.*}}[2] : f32 from vector<3xf32>
// Dynamic indexing of a variable, and of a value.
// VEC:         luisa.index %{{.*}}[%{{.*}}] : !luisa.ref<vector<3xf32>>
// VEC:         vector.extractelement %{{.*}}[%{{.*}} : i32] : vector<3xf32>
// make_float3(xy, z) and make_float4(s).
// VEC:         vector.from_elements %{{.*}}, %{{.*}}, %{{.*}} : vector<3xf32>
// VEC:         vector.from_elements %{{.*}}, %{{.*}}, %{{.*}}, %{{.*}} : vector<4xf32>
LUISA_DSL_TEST(vectors) {
  Callable c{"vectors", [](Float3 v, Float3 &out, UInt i, Float4 &w) {
    Float x = v.x;
    out.y = x;
    Float3 r = v.zyx();
    Float2 xy = v.xy();
    Float z = (v + r).z;
    Float e = v[i];
    Float e2 = (v + r)[i];
    out = make_float3(xy, z + e + e2);
    w = make_float4(x);
  }};
  test::print(c);
}

// MAT-LABEL: luisa.callable @matrices
// MAT:         luisa.make %{{.*}}, %{{.*}}, %{{.*}} : !luisa.matrix<3xf32>
// MAT:         luisa.matmul %{{.*}}, %{{.*}} : !luisa.matrix<3xf32>, vector<3xf32>
// MAT:         luisa.matmul %{{.*}}, %{{.*}} : !luisa.matrix<3xf32>, !luisa.matrix<3xf32>
// MAT:         luisa.mat_scale %{{.*}}, %{{.*}} : !luisa.matrix<3xf32>
// MAT:         luisa.mat_add
// MAT:         luisa.inverse
// MAT:         luisa.transpose
// MAT:         luisa.determinant
// MAT:         luisa.member %{{.*}}[1] : !luisa.ref<!luisa.matrix<3xf32>>
// A host matrix next to a DSL one is a constant.
// MAT:         luisa.make %{{.*}}, %{{.*}}, %{{.*}} : !luisa.matrix<3xf32>
// MAT:         luisa.matmul %{{.*}}, %{{.*}} : !luisa.matrix<3xf32>, !luisa.matrix<3xf32>
LUISA_DSL_TEST(matrices) {
  Callable c{"matrices", [](Float3 a, Float3 b, Float3 d, Float3 &out,
                            Float &det) {
    Float3x3 m = make_float3x3(a, b, d);
    Float3 mv = m * a;
    Float3x3 mm = m * m;
    Float3x3 scaled = 2.f * mm + m;
    out = mv + transpose(inverse(scaled))[0];
    det = determinant(m);
    out = m[1];
    Float3x3 h = float3x3{2.f} * m;
    out = h[0];
  }};
  test::print(c);
}

// ARR-LABEL: luisa.callable @arrays
// ARR:         %[[A:.*]] = luisa.var : !luisa.ref<!luisa.array<f32, 4>>
// ARR:         %[[E:.*]] = luisa.member %[[A]][2] : !luisa.ref<!luisa.array<f32, 4>>
// ARR:         luisa.store %{{.*}}, %[[E]] : !luisa.ref<f32>
// ARR:         %[[D:.*]] = luisa.index %[[A]][%{{.*}}] : !luisa.ref<!luisa.array<f32, 4>>
// ARR:         luisa.load %[[D]] : !luisa.ref<f32>
LUISA_DSL_TEST(arrays) {
  Callable c{"arrays", [](UInt i) {
    ArrayVar<float, 4> a;
    a[2] = 1.f;
    return a[i];
  }};
  test::print(c);
}
