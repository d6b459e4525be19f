// RUN: luisa-dsl-tests callables | FileCheck %s --check-prefix=CALL
// RUN: luisa-dsl-tests kernels | FileCheck %s --check-prefix=KERNEL
// RUN: luisa-dsl-tests meta_stage | FileCheck %s --check-prefix=META
// RUN: luisa-dsl-tests callable_in_body | FileCheck %s --check-prefix=INNER

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

// A function's module holds the callables it reaches, after it, each once.
// CALL-LABEL: luisa.callable @uses
// CALL:         %[[V:.*]] = luisa.var : !luisa.ref<i32>
// CALL:         luisa.call @increment_{{[0-9]+}}(%[[V]]) : (!luisa.ref<i32>) -> ()
// CALL:         %[[T:.*]] = luisa.call @twice_{{[0-9]+}}(%{{.*}}) : (f32) -> f32
// CALL:         luisa.call @twice_{{[0-9]+}}(%[[T]]) : (f32) -> f32
// CALL-LABEL: luisa.callable @increment
// CALL-SAME:    (%arg0: !luisa.ref<i32>)
// CALL-LABEL: luisa.callable @twice
// CALL-NOT:     luisa.callable @twice
LUISA_DSL_TEST(callables) {
  Callable twice{"twice", [](Float x) { return x * 2.f; }};
  Callable increment{"increment", [](Int &i) { i += 1; }};
  static_assert(std::is_same_v<decltype(twice), Callable<float(float)>>);
  static_assert(std::is_same_v<decltype(increment), Callable<void(int &)>>);
  Callable uses{"uses", [&](Float x) {
    Int counter;
    increment(counter);
    return twice(twice(x)) + cast<float>(counter);
  }};
  test::print(uses);
}

// KERNEL-LABEL: luisa.kernel @fill_{{[0-9]+}}(%arg0: f32, %arg1: vector<2xi32>) dimension(2) block_size(16, 16, 1)
// KERNEL:         %[[ID:.*]] = luisa.dispatch_id
// KERNEL:         vector.shuffle %[[ID]], %[[ID]] [0, 1]
// KERNEL:         luisa.call @to_srgb
// KERNEL-LABEL: luisa.callable @to_srgb
LUISA_DSL_TEST(kernels) {
  // The paper's Listing 4, with the image write replaced by a callable
  // result (images arrive with the runtime).
  Callable to_srgb{"to_srgb", [](Float3 x) {
    $if (all(x <= 0.00031308f)) {
      x = 12.92f * x;
    } $else {
      x = 1.055f * pow(x, 1.f / 2.4f) - .055f;
    };
    return x;
  }};
  Kernel2D fill{"fill", [&](Float alpha, Int2 offset) {
    auto coord = dispatch_id().xy();
    auto size = make_float2(dispatch_size().xy());
    auto rg = make_float2(coord) / size;
    auto srgb = to_srgb(make_float3(rg, alpha));
    Float4 color = make_float4(srgb, 1.f);
    $if (color.w < 0.f) {
      unreachable();
    };
  }};
  static_assert(std::is_same_v<decltype(fill), Kernel2D<void(float, int2)>>);
  test::print(fill);
}

// Plain C++ functions inline into the kernel: the host loop unrolls.
// META-LABEL: luisa.callable @tea
// META-COUNT-4: arith.shli
// META-NOT:     luisa.for
LUISA_DSL_TEST(meta_stage) {
  auto tea_round = [](UInt &v0, UInt &v1, UInt &sum) {
    sum += 0x9e3779b9u;
    v0 += ((v1 << 4u) + 0xa341316cu) ^ (v1 + sum) ^ ((v1 >> 5u) + 0xc8013ea4u);
  };
  Callable tea{"tea", [&](UInt v0, UInt v1) {
    UInt sum = 0u;
    for (int n = 0; n < 4; n++)
      tea_round(v0, v1, sum);
    return v0;
  }};
  test::print(tea);
}

// A callable defined (and destroyed) inside a kernel body is still linked
// into the kernel's module when the kernel closes.
// INNER-LABEL: luisa.kernel @outer
// INNER:         luisa.call @inner_{{[0-9]+}}
// INNER-LABEL: luisa.callable @inner
// INNER:         arith.mulf
LUISA_DSL_TEST(callable_in_body) {
  Kernel1D k{"outer", [](BufferFloat b) {
    UInt i = dispatch_id().x;
    {
      Callable inner{"inner", [](Float x) { return x * x; }};
      b.write(i, inner(b.read(i)));
    }
  }};
  test::print(k);
}
