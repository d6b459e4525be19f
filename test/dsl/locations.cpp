// RUN: luisa-dsl-tests locations | FileCheck %s

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

// Every op carries the file:line of the DSL statement that made it (the
// columns depend on the compiler; the lines do not, each statement being on
// one line). The function and its parameters are located at the definition.
// CHECK:       #loc = loc("{{.*}}locations.cpp":[[@LINE+23]]:{{[0-9]+}})
// CHECK-LABEL: luisa.callable @located
// CHECK:         luisa.var %arg0 : !luisa.ref<f32> loc(#loc)
// CHECK:         arith.mulf {{.*}} loc(#[[MUL:[a-z0-9]+]])
// CHECK:         luisa.var {{.*}} loc(#[[MUL]])
// CHECK:         luisa.if {{.*}} {
// CHECK:           luisa.store {{.*}} loc(#[[STORE:[a-z0-9]+]])
// CHECK:         } loc(#[[IF:[a-z0-9]+]])
// CHECK:         math.sqrt {{.*}} loc(#[[CALL:[a-z0-9]+]])
// The implicit return belongs to the last statement.
// CHECK-NEXT:    luisa.return {{.*}} loc(#[[CALL]])
// CHECK-DAG:   #[[MUL]] = loc("{{.*}}locations.cpp":[[@LINE+6]]:{{[0-9]+}})
// CHECK-DAG:   #[[IF]] = loc("{{.*}}locations.cpp":[[@LINE+6]]:{{[0-9]+}})
// CHECK-DAG:   #[[STORE]] = loc("{{.*}}locations.cpp":[[@LINE+6]]:{{[0-9]+}})
// CHECK-DAG:   #[[CALL]] = loc("{{.*}}locations.cpp":[[@LINE+7]]:{{[0-9]+}})
LUISA_DSL_TEST(locations) {
  auto body = [](Float x) {
    Float y = x * 2.f;
    $if (y > 1.f) {
      y = 1.f;
    };
    return sqrt(y);
  };
  Callable c{"located", body};
  test::print(c, /*locations=*/true);
}
