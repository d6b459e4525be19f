//===- resource_types.h - resource types of the kernel language -*- C++ -*-===//
//
// The runtime defines these classes (RAII handles to device resources); the
// DSL and the type system only need their names: Type::of<Buffer<float>>()
// describes `!luisa.buffer<f32>`, and kernels take BufferVar<float>.
//
//===----------------------------------------------------------------------===//

#pragma once

namespace luisa::compute {

template <typename T>
class Buffer;
template <typename T>
class Image;
template <typename T>
class Volume;
class BindlessArray;
class Accel;

} // namespace luisa::compute
