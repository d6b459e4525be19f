// RUN: luisa-dsl-tests math | FileCheck %s --check-prefix=MATH
// RUN: luisa-dsl-tests geometry | FileCheck %s --check-prefix=GEO
// RUN: luisa-dsl-tests integers | FileCheck %s --check-prefix=INT
// RUN: luisa-dsl-tests threads_and_hints | FileCheck %s --check-prefix=HINT

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

// Sibling arguments evaluate in an unspecified order: checked as DAGs.
// MATH-LABEL: luisa.callable @math
// MATH-DAG:     math.sin
// MATH-DAG:     math.cos
// MATH-DAG:     math.exp2
// MATH-DAG:     math.log
// MATH-DAG:     math.powf
// MATH-DAG:     math.sqrt
// MATH-DAG:     math.rsqrt
// MATH-DAG:     math.floor
// MATH-DAG:     math.floor
// MATH-DAG:     arith.subf
// MATH-DAG:     arith.minnumf
// MATH-DAG:     arith.maxnumf
// MATH-DAG:     luisa.clamp
// MATH-DAG:     luisa.lerp
// MATH-DAG:     math.fma
// MATH-DAG:     luisa.saturate
// MATH-DAG:     math.atan2
// MATH-DAG:     math.absf
// MATH-DAG:     luisa.isnan
// MATH-DAG:     luisa.isinf
// MATH-DAG:     arith.select
// MATH-DAG:     arith.remf
LUISA_DSL_TEST(math) {
  Callable c{"math", [](Float x, Float y, Float &r, Bool &b) {
    r = sin(x) + cos(x) + exp2(x) + log(x) + pow(x, y) + sqrt(x) + rsqrt(x);
    r += floor(x) + fract(y);
    r += min(x, y) + max(x, 1.f) + clamp(x, 0.f, 1.f);
    r += lerp(x, y, 0.5f) + fma(x, y, 1.f) + saturate(x) + atan2(y, x) + abs(x);
    b = isnan(x) || isinf(y);
    r = ite(b, x, y);
    r = fmod(x, y);
  }};
  test::print(c);
}

// GEO-LABEL: luisa.callable @geometry
// GEO:         luisa.dot %{{.*}}, %{{.*}} : vector<3xf32>
// GEO:         luisa.cross
// GEO:         luisa.normalize
// A scalar argument is broadcast.
// GEO:         vector.from_elements
// GEO:         luisa.cross
// GEO:         luisa.length
// GEO:         luisa.reflect
// GEO:         luisa.faceforward
// GEO:         vector.reduction <add>
// GEO-DAG:     luisa.any
// GEO-DAG:     luisa.all
LUISA_DSL_TEST(geometry) {
  Callable c{"geometry", [](Float3 a, Float3 b, Float &r, Float3 &v, Bool &t) {
    r = dot(a, b);
    v = normalize(cross(a, b));
    v = cross(v, r);
    r += length(v);
    v = faceforward(reflect(a, v), a, b);
    r += reduce_sum(v);
    t = any(a > b) && all(a != b);
  }};
  test::print(c);
}

// INT-LABEL: luisa.callable @integers
// INT-DAG:     math.ctpop
// INT-DAG:     math.ctlz
// INT-DAG:     math.cttz
// INT-DAG:     arith.minui
// INT-DAG:     arith.maxsi
// INT-DAG:     math.absi
LUISA_DSL_TEST(integers) {
  Callable c{"integers", [](UInt u, Int i, UInt &r, Int &s) {
    r = popcount(u) + clz(u) + ctz(u) + min(u, 7u);
    s = max(i, 0) + abs(i);
  }};
  test::print(c);
}

// HINT-LABEL: luisa.kernel @threads_and_hints
// HINT-DAG:     luisa.thread_id
// HINT-DAG:     luisa.block_id
// HINT-DAG:     luisa.block_size
// HINT:         luisa.assume %{{.*}}
// HINT:         luisa.barrier
// HINT:         luisa.unreachable
LUISA_DSL_TEST(threads_and_hints) {
  Kernel3D k{"threads_and_hints", [](UInt n) {
    UInt3 t = thread_id() + block_id() * block_size();
    assume(t.x < n);
    barrier();
    $if (t.y > n) {
      unreachable();
    };
  }};
  test::print(k);
}
