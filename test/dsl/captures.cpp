// RUN: luisa-dsl-tests captures | FileCheck %s
// RUN: luisa-dsl-tests capture_in_callable | FileCheck %s --check-prefix=CALL
// RUN: luisa-dsl-tests capture_errors | FileCheck %s --check-prefix=ERR

// Runtime resources used in a kernel become hidden parameters after the
// declared ones; the same view used twice is one parameter.

#include "dsl_test.h"

#include <luisa/runtime/buffer.h>
#include <luisa/runtime/image.h>

using namespace luisa;
using namespace luisa::compute;

namespace {

// Resources without a device: recording needs only their handles.
template <typename T>
Buffer<T> fake_buffer(uint64_t handle, size_t size) {
  return Buffer<T>{nullptr, BufferCreationInfo{handle, nullptr, sizeof(T), size * sizeof(T)},
                   size};
}

} // namespace

// CHECK-LABEL: luisa.kernel @captures_{{[0-9]+}}(%arg0: f32, %arg1: !luisa.buffer<f32>, %arg2: !luisa.image<f32>, %arg3: !luisa.buffer<f32>, %arg4: !luisa.buffer<f32>) dimension(1)
// CHECK:         luisa.buffer_read %arg1[
// CHECK:         luisa.buffer_read %arg1[
// CHECK:         luisa.buffer_size %arg3
// CHECK:         luisa.image_write %arg2[
// CHECK:         luisa.buffer_write %arg4[
LUISA_DSL_TEST(captures) {
  Buffer<float> in = fake_buffer<float>(1, 64);
  Buffer<float> out = fake_buffer<float>(2, 64);
  Image<float> image{nullptr, 3, PixelStorage::FLOAT4, {8u, 8u}};
  BufferView<float> half = in.view(32, 32);
  Kernel1D k{"captures", [&](Float bias) {
    UInt i = dispatch_id().x;
    Float x = in->read(i) + in->read(i + 1u) + bias;
    Expr<Image<float>> img = image; // captured by conversion
    $if (i < half->size()) {
      img.write(make_uint2(i), make_float4(x));
    };
    out->write(i, x);
  }};
  test::print(k);
  std::cout << "captures: " << k.shader_module().captures.size() << std::endl;
}
// CHECK: captures: 4

// CALL-LABEL: luisa.kernel @uses_{{[0-9]+}}(%arg0: !luisa.buffer<i32>, %arg1: !luisa.buffer<i32>)
// CALL:         luisa.buffer_write %arg0[
// CALL:         luisa.call @bump_{{[0-9]+}}(%arg1) : (!luisa.buffer<i32>) -> ()
// CALL:         luisa.buffer_write %arg1[
// CALL-LABEL: luisa.callable @bump_{{[0-9]+}}(%arg0: !luisa.buffer<i32>)
// CALL:         luisa.atomic add %arg0[
LUISA_DSL_TEST(capture_in_callable) {
  Buffer<int> counts = fake_buffer<int>(7, 4);
  Callable bump{"bump", [&] { (void)counts->atomic(0u).fetch_add(1); }};
  Kernel1D k{"uses", [&](BufferInt declared) {
    declared.write(0u, 1);
    bump();
    counts->write(1u, 2);
  }};
  test::print(k);
}

// ERR: capture error: {{.*}}captures.cpp:[[# @LINE + 5]]: @bad_{{[0-9]+}} captures a buffer<int> that was moved from or never created
LUISA_DSL_TEST(capture_errors) {
  Buffer<int> empty;
  try {
    Kernel1D k{"bad", [&] {
      empty->write(0u, 1);
    }};
  } catch (const DslError &e) {
    std::cout << "capture error: " << e.what() << std::endl;
  }
}
