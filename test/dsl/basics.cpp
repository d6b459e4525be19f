// RUN: luisa-dsl-tests variables | FileCheck %s --check-prefix=VARS
// RUN: luisa-dsl-tests literals | FileCheck %s --check-prefix=LIT
// RUN: luisa-dsl-tests conversions | FileCheck %s --check-prefix=CONV

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

// Unused values are dropped when the recording closes, so these tests keep
// results alive by returning them or storing them through references.

// VARS-LABEL: luisa.callable @vars_{{[0-9]+}}(%arg0: f32, %arg1: !luisa.ref<i32>) -> f32
// A by-value Var parameter is a local copy.
// VARS:         %[[X:.*]] = luisa.var %arg0 : !luisa.ref<f32>
// VARS:         %[[Z:.*]] = luisa.var : !luisa.ref<i32>
// VARS:         %[[ONE:.*]] = arith.constant 1 : i32
// VARS:         luisa.store %[[ONE]], %[[Z]] : !luisa.ref<i32>
// VARS:         %[[ZV:.*]] = luisa.load %[[Z]]
// VARS:         luisa.store %[[ZV]], %arg1 : !luisa.ref<i32>
// VARS:         %[[XV:.*]] = luisa.load %[[X]]
// VARS:         %[[C:.*]] = luisa.var %[[XV]] : !luisa.ref<f32>
// VARS:         luisa.store %{{.*}}, %[[X]]
// VARS:         %[[CV:.*]] = luisa.load %[[C]]
// VARS:         luisa.return %[[CV]] : f32
LUISA_DSL_TEST(variables) {
  Callable c{"vars", [](Float x, Int &out) {
    Int zero;   // zero-initialized
    zero = 1;
    out = zero;
    Var copy = x; // CTAD: Var<float>; a new variable
    x = 2.f;      // does not change copy
    return copy;
  }};
  test::print(c);
}

// LIT-LABEL: luisa.callable @literals
// LIT-DAG:     arith.constant 1.500000e+00 : f32
// LIT-DAG:     arith.constant -7 : i32
// LIT-DAG:     arith.constant 4000000000 : i64
// LIT-DAG:     arith.constant true
// LIT-DAG:     arith.constant dense<[1.000000e+00, 2.000000e+00, 3.000000e+00]> : vector<3xf32>
// LIT-DAG:     arith.constant dense<[true, false]> : vector<2xi1>
// LIT-DAG:     arith.constant 2.500000e-01 : f16
LUISA_DSL_TEST(literals) {
  Callable c{"literals", [](Float &f, Int &i, SLong &l, Bool &b, Float3 &v,
                            Bool2 &bv, Half &h) {
    f = 1.5f;
    i = -7;
    l = slong(4000000000);
    b = true;
    v = float3{1.f, 2.f, 3.f};
    bv = bool2{true, false};
    h = half(0.25f);
  }};
  test::print(c);
}

// CONV-LABEL: luisa.callable @conversions
// CONV:         arith.sitofp %{{.*}} : i32 to f32
// CONV:         arith.fptoui %{{.*}} : f32 to i32
// CONV:         arith.extsi %{{.*}} : i32 to i64
// CONV:         arith.extf %{{.*}} : f32 to f64
// CONV:         arith.cmpf une
// CONV:         arith.bitcast %{{.*}} : f32 to i32
// CONV:         arith.uitofp %{{.*}} : vector<3xi32> to vector<3xf32>
// cast<T> reads a variable where it is written, also when T is its type.
// CONV:         %[[SNAP:.*]] = luisa.load %[[K:.*]] : !luisa.ref<i32>
// CONV:         luisa.store %{{.*}}, %[[K]]
// CONV:         luisa.store %[[SNAP]], %arg4
LUISA_DSL_TEST(conversions) {
  Callable c{"conversions", [](Int i, Float f, UInt3 u, Float &a, UInt &b,
                               SLong &c, Double &d, Bool &e, UInt &bits,
                               Float3 &v) {
    a = cast<float>(i);
    b = cast<uint>(f);
    c = cast<slong>(i);
    d = cast<double>(f);
    e = cast<bool>(f);
    bits = as<uint>(f);
    v = cast<float3>(u);
    Int k = 1;
    auto snapshot = cast<int>(k);
    k = 5;
    b = cast<uint>(snapshot);
  }};
  test::print(c);
}
