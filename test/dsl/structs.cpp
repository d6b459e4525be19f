// RUN: luisa-dsl-tests structs | FileCheck %s

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

struct BSDFSample {
  float3 f;
  float3 w;
  float pdf;
};

LUISA_STRUCT(BSDFSample, f, w, pdf) {
  [[nodiscard]] auto valid() const { return pdf > 0.f; }
  [[nodiscard]] auto weight() const { return f / pdf; }
};

struct Nested {
  int id;
  BSDFSample sample;
  std::array<float, 2> extra;
};

LUISA_STRUCT(Nested, id, sample, extra) {};

static_assert(sizeof(BSDFSample) == 48 && alignof(BSDFSample) == 16);

// CHECK-DAG:   !BSDFSample = !luisa.struct<"BSDFSample", (vector<3xf32>, vector<3xf32>, f32)>
// CHECK-DAG:   !Nested = !luisa.struct<"Nested", (i32, !BSDFSample, !luisa.array<f32, 2>)>
// CHECK-LABEL: luisa.callable @structs
// CHECK-SAME:    (%arg0: !BSDFSample, %arg1: !luisa.ref<!Nested>) -> vector<3xf32>
// Members are addressed (variables) or extracted (values) when the struct
// value is made, then used.
// CHECK-DAG:     luisa.extract %arg0[2] : !BSDFSample
// CHECK-DAG:     %[[SAMPLE:.*]] = luisa.member %arg1[1] : !luisa.ref<!Nested>
// CHECK-DAG:     %[[PDF:.*]] = luisa.member %[[SAMPLE]][2] : !luisa.ref<!BSDFSample>
// CHECK-DAG:     %[[EXTRA:.*]] = luisa.member %arg1[2] : !luisa.ref<!Nested>
// CHECK:         luisa.store %{{.*}}, %[[PDF]] : !luisa.ref<f32>
// CHECK:         %[[E1:.*]] = luisa.member %[[EXTRA]][1] : !luisa.ref<!luisa.array<f32, 2>>
// CHECK:         luisa.store %{{.*}}, %[[E1]] : !luisa.ref<f32>
// Whole-struct assignment.
// CHECK:         luisa.store %arg0, %[[SAMPLE]] : !luisa.ref<!BSDFSample>
// Device member functions.
// CHECK:         arith.cmpf ogt
// CHECK:         arith.divf %{{.*}}, %{{.*}} : vector<3xf32>
LUISA_DSL_TEST(structs) {
  Callable c{"structs", [](Expr<BSDFSample> s, Var<Nested> &n) {
    Float pdf = s.pdf;
    n.sample.pdf = pdf * 2.f;
    n.extra[1] = pdf;
    n.sample = s;
    Float3 result = make_float3(0.f);
    $if (s->valid()) {
      result = s->weight();
    };
    return result;
  }};
  test::print(c);
}
