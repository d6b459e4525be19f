// RUN: luisa-dsl-tests arithmetic | FileCheck %s --check-prefix=ARITH
// RUN: luisa-dsl-tests promotions | FileCheck %s --check-prefix=PROMO
// RUN: luisa-dsl-tests comparisons | FileCheck %s --check-prefix=CMP
// RUN: luisa-dsl-tests bits | FileCheck %s --check-prefix=BITS
// RUN: luisa-dsl-tests compound | FileCheck %s --check-prefix=COMPOUND

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

// C++ leaves the order of operand evaluation of overloaded operators
// unspecified, so sibling sub-expressions are checked as a DAG.
// ARITH-LABEL: luisa.callable @arithmetic
// ARITH-DAG:     %[[SUM:.*]] = arith.addf %{{.*}}, %{{.*}} : f32
// ARITH-DAG:     %[[PRODUCT:.*]] = arith.mulf %{{.*}}, %{{.*}} : f32
// ARITH-DAG:     %[[QUOTIENT:.*]] = arith.divf %[[PRODUCT]], %{{.*}} : f32
// ARITH:         %[[DIFFERENCE:.*]] = arith.subf %[[SUM]], %[[QUOTIENT]] : f32
// ARITH:         arith.negf %[[DIFFERENCE]] : f32
// ARITH-DAG:     arith.divsi %{{.*}}, %{{.*}} : i32
// ARITH-DAG:     arith.remsi %{{.*}}, %{{.*}} : i32
// ARITH:         arith.addi
// ARITH-DAG:     arith.divui %{{.*}}, %{{.*}} : i32
// ARITH-DAG:     arith.remui %{{.*}}, %{{.*}} : i32
// ARITH:         arith.addi
// ARITH:         arith.subi %{{.*}}, %{{.*}} : i32
LUISA_DSL_TEST(arithmetic) {
  Callable c{"arithmetic", [](Float a, Float b, Int i, Int j, UInt u, UInt v,
                              Float &f, Int &k, UInt &w) {
    f = -((a + b) - a * b / b);
    k = i / j + i % j;
    w = u / v + u % v;
    k = -k;
  }};
  test::print(c);
}

// PROMO-LABEL: luisa.callable @promotions
// int + float: the int converts (usual arithmetic conversions).
// PROMO:         %[[I:.*]] = arith.sitofp %{{.*}} : i32 to f32
// PROMO:         arith.addf %[[I]], %{{.*}} : f32
// int + uint is uint: no conversion instruction, an unsigned division.
// PROMO:         arith.divui
// Host literals adopt the DSL type: Float * 2 multiplies by 2.0f.
// PROMO:         %[[TWO:.*]] = arith.constant 2.000000e+00 : f32
// PROMO:         arith.mulf %{{.*}}, %[[TWO]] : f32
// Int * 0.5f is a float product.
// PROMO:         arith.sitofp %{{.*}} : i32 to f32
// PROMO:         arith.mulf
// A scalar operand of a vector operation is broadcast.
// PROMO:         %[[B:.*]] = vector.broadcast %{{.*}} : f32 to vector<3xf32>
// PROMO:         arith.mulf %{{.*}}, %[[B]] : vector<3xf32>
LUISA_DSL_TEST(promotions) {
  Callable c{"promotions", [](Int i, UInt u, Float f, Float3 v, Float &r,
                              UInt &q, Float3 &rv) {
    r = i + f;
    q = i / u;
    r = f * 2;
    r = i * 0.5f;
    rv = v * f;
  }};
  test::print(c);
}

// CMP-LABEL: luisa.callable @comparisons
// CMP:         arith.cmpf olt, %{{.*}}, %{{.*}} : f32
// CMP:         arith.cmpi ult, %{{.*}}, %{{.*}} : i32
// CMP:         arith.cmpi sge, %{{.*}}, %{{.*}} : i32
// NaN != x is true, as in C++.
// CMP:         arith.cmpf une
// CMP:         arith.cmpf oeq, %{{.*}}, %{{.*}} : vector<3xf32>
// CMP:         luisa.all %{{.*}} : vector<3xi1>
// CMP-DAG:     %[[LEFT:.*]] = arith.andi %{{.*}}, %{{.*}} : i1
// CMP-DAG:     %[[NOT:.*]] = arith.xori %{{.*}}, %true : i1
// CMP:         arith.ori %[[LEFT]], %[[NOT]] : i1
LUISA_DSL_TEST(comparisons) {
  Callable c{"comparisons", [](Float a, UInt u, Int i, Float3 v, Bool &r) {
    Bool lt = a < 1.f;
    Bool ult = u < 3u;
    Bool sge = i >= 0;
    Bool ne = a != a;
    Bool eq = all(v == v);
    r = (lt && ult) || !(sge && ne && eq);
  }};
  test::print(c);
}

// BITS-LABEL: luisa.callable @bits
// BITS-DAG:     %[[AND:.*]] = arith.andi %{{.*}}, %{{.*}} : i32
// BITS-DAG:     %[[XOR:.*]] = arith.xori
// BITS:         arith.ori %[[AND]], %[[XOR]]
// BITS:         arith.shli
// BITS:         arith.shrui
// BITS:         arith.shrsi
// BITS:         %[[ONES:.*]] = arith.constant -1 : i32
// BITS:         arith.xori %{{.*}}, %[[ONES]] : i32
LUISA_DSL_TEST(bits) {
  Callable c{"bits", [](UInt a, UInt b, Int s, UInt &r, Int &t) {
    r = ((a & b) | (a ^ 0xffu)) << 3u;
    r = r >> 1u;
    t = s >> 2;
    r = ~r;
  }};
  test::print(c);
}

// COMPOUND-LABEL: luisa.callable @compound
// COMPOUND:         %[[V:.*]] = luisa.load %arg0 : !luisa.ref<f32>
// COMPOUND:         %[[S:.*]] = arith.addf %[[V]], %{{.*}} : f32
// COMPOUND:         luisa.store %[[S]], %arg0
// COMPOUND:         arith.mulf
// COMPOUND:         arith.addi
// The postfix increment returns the old value.
// COMPOUND:         %[[OLD:.*]] = luisa.load %arg1 : !luisa.ref<i32>
// COMPOUND:         arith.addi
// COMPOUND:         luisa.store %[[OLD]], %arg2
// Vector compound assignment by a scalar.
// COMPOUND:         vector.broadcast
// COMPOUND:         arith.mulf %{{.*}}, %{{.*}} : vector<3xf32>
LUISA_DSL_TEST(compound) {
  Callable c{"compound", [](Float &x, Int &i, Int &old, Float3 &v) {
    x += 1.f;
    x *= x;
    ++i;
    old = i++;
    v *= 2.f;
  }};
  test::print(c);
}
