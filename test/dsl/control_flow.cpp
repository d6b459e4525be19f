// RUN: luisa-dsl-tests if_elif_else | FileCheck %s --check-prefix=IF
// RUN: luisa-dsl-tests loops | FileCheck %s --check-prefix=LOOP
// RUN: luisa-dsl-tests for_loops | FileCheck %s --check-prefix=FOR
// RUN: luisa-dsl-tests switches | FileCheck %s --check-prefix=SWITCH
// RUN: luisa-dsl-tests early_return | FileCheck %s --check-prefix=RETURN
// RUN: luisa-dsl-tests dead_code | FileCheck %s --check-prefix=DEAD

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

// IF-LABEL: luisa.callable @if_elif_else
// IF:         luisa.if %{{.*}} {
// IF:           luisa.store %{{.*}}, %arg1
// IF:         } else {
// IF:           %[[C:.*]] = arith.cmpf olt
// IF:           luisa.if %[[C]] {
// IF:             luisa.store
// IF:           } else {
// IF:             luisa.store
// IF:           }
// IF:         }
// IF:         luisa.if %{{.*}} {
// IF:           luisa.store
// IF-NEXT:    }
// IF-NEXT:    luisa.return
LUISA_DSL_TEST(if_elif_else) {
  Callable c{"if_elif_else", [](Float x, Float &sign) {
    $if (x > 0.f) {
      sign = 1.f;
    } $elif (x < 0.f) {
      sign = -1.f;
    } $else {
      sign = 0.f;
    };
    $if (isnan(x)) {
      sign = x;
    };
  }};
  test::print(c);
}

// LOOP-LABEL: luisa.callable @loops
// LOOP:         luisa.loop {
// LOOP:           luisa.if %{{.*}} {
// LOOP-NEXT:        luisa.break
// LOOP-NEXT:      }
// LOOP:         }
// $while (i < n) tests at the top of each iteration.
// LOOP:         luisa.loop {
// LOOP:           %[[LT:.*]] = arith.cmpi slt
// LOOP:           %[[NOT:.*]] = arith.xori %[[LT]], %true
// LOOP:           luisa.if %[[NOT]] {
// LOOP-NEXT:        luisa.break
// LOOP-NEXT:      }
// LOOP:           luisa.if %{{.*}} {
// LOOP-NEXT:        luisa.continue
// LOOP-NEXT:      }
// LOOP:         }
LUISA_DSL_TEST(loops) {
  Callable c{"loops", [](Int n, Int &i) {
    $loop {
      i += 1;
      $if (i >= n) {
        $break;
      };
    };
    $while (i < n) {
      i += 2;
      $if (i % 3 == 0) {
        $continue;
      };
      i += 1;
    };
  }};
  test::print(c);
}

// FOR-LABEL: luisa.callable @for_loops
// FOR:         luisa.for %[[I:.*]] = %{{.*}} to %{{.*}} step %{{.*}} : i32 {
// FOR:         luisa.for %{{.*}} = %c2_i32 to %{{.*}} step %c3_i32 : i32 {
// Unsigned bounds compare unsigned; the unroll hint is recorded.
// FOR:         luisa.for unsigned %{{.*}} = %{{.*}} to %{{.*}} step %{{.*}} : i32 unroll(4) {
// FOR:         luisa.for unsigned %{{.*}} = %{{.*}} to %c8_i32 step %{{.*}} : i32 unroll(full) {
LUISA_DSL_TEST(for_loops) {
  Callable c{"for_loops", [](Int n, UInt m, Int &sum) {
    $for (i, n) {
      sum += i;
    };
    $for (i, 2, n, 3) {
      sum -= i;
    };
    $for (j, range(0u, m).unroll(4)) {
      sum += cast<int>(j);
    };
    $for (k, range(8u).unroll()) {
      sum += cast<int>(k);
    };
  }};
  test::print(c);
}

// SWITCH-LABEL: luisa.callable @switches
// SWITCH:         luisa.switch %{{.*}} : i32
// SWITCH-NEXT:    case 0 {
// SWITCH:           luisa.store
// SWITCH:         }
// SWITCH-NEXT:    case 2 {
// SWITCH:           luisa.break
// SWITCH:         }
// SWITCH-NEXT:    default {
// SWITCH:           luisa.store
// SWITCH:         }
LUISA_DSL_TEST(switches) {
  Callable c{"switches", [](UInt tag, Float &out) {
    $switch (tag) {
      $case (0) {
        out = 1.f;
      };
      $case (2) {
        $break;
      };
      $default {
        out = 2.f;
      };
    };
  }};
  test::print(c);
}

// RETURN-LABEL: luisa.callable @early_return
// RETURN-SAME:    -> f32
// RETURN:         luisa.if %{{.*}} {
// RETURN:           luisa.return %{{.*}} : f32
// RETURN-NEXT:    }
// RETURN:         %[[ROOT:.*]] = math.sqrt
// RETURN-NEXT:    luisa.return %[[ROOT]] : f32
LUISA_DSL_TEST(early_return) {
  Callable<float(float)> c{"early_return", [](Float x) {
    $if (x < 0.f) {
      $return(0.f);
    };
    $return(sqrt(x));
  }};
  test::print(c);
}

// Statements after $break in the same block never run and are not recorded.
// DEAD-LABEL: luisa.callable @dead_code
// DEAD:         luisa.loop {
// DEAD-NEXT:      luisa.break
// DEAD-NEXT:    }
// DEAD-NEXT:    luisa.return
LUISA_DSL_TEST(dead_code) {
  Callable c{"dead_code", [](Float &x) {
    $loop {
      $break;
      x = 1.f;
      Float y = x * 2.f;
      $break;
      x = y; // dead code using dead code
    };
  }};
  test::print(c);
}
