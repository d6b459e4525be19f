//===- device.h - a compute device ------------------------------*- C++ -*-===//
//
//   Context context{argv[0]};
//   Device device = context.create_device("cpu");
//   Buffer<float> buffer = device.create_buffer<float>(1024);
//   Stream stream = device.create_stream();
//   auto shader = device.compile(kernel);
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/accel.h"
#include "luisa/runtime/bindless.h"
#include "luisa/runtime/buffer.h"
#include "luisa/runtime/event.h"
#include "luisa/runtime/image.h"
#include "luisa/runtime/shader.h"
#include "luisa/runtime/stream.h"

#include <memory>
#include <string_view>

namespace luisa::compute {

class Device {
public:
  explicit Device(std::shared_ptr<DeviceInterface> impl) noexcept
      : _impl{std::move(impl)} {}

  [[nodiscard]] std::string_view backend_name() const noexcept {
    return _impl->backend_name();
  }
  [[nodiscard]] DeviceInterface *impl() const noexcept { return _impl.get(); }

  template <typename T>
  [[nodiscard]] Buffer<T> create_buffer(size_t size) {
    return Buffer<T>{_impl, _impl->create_buffer(sizeof(T), size), size};
  }

  template <typename T>
  [[nodiscard]] Image<T> create_image(PixelStorage storage, uint32_t width,
                                      uint32_t height) {
    check_storage<T>(storage);
    return Image<T>{_impl,
                    _impl->create_texture(storage, 2, width, height, 1).handle,
                    storage,
                    {width, height}};
  }
  template <typename T>
  [[nodiscard]] Image<T> create_image(PixelStorage storage,
                                      Vector<uint, 2> size) {
    return create_image<T>(storage, size.x, size.y);
  }

  template <typename T>
  [[nodiscard]] Volume<T> create_volume(PixelStorage storage, uint32_t width,
                                        uint32_t height, uint32_t depth) {
    check_storage<T>(storage);
    return Volume<T>{
        _impl, _impl->create_texture(storage, 3, width, height, depth).handle,
        storage, {width, height, depth}};
  }

  /// A mesh over a vertex buffer (positions: a float3 at the start of each
  /// element, so float3, float4 or a struct beginning with one) and a
  /// triangle buffer (Triangle, or uint in threes). Build it in a stream.
  template <typename V, typename I>
    requires(sizeof(V) >= 12 && (std::is_same_v<I, Triangle> || std::is_same_v<I, uint>))
  [[nodiscard]] Mesh create_mesh(BufferView<V> vertices, BufferView<I> triangles) {
    if (!vertices.valid() || !triangles.valid())
      throw RuntimeError(std::string("create_mesh: the ") +
                         (vertices.valid() ? "triangle" : "vertex") +
                         " buffer was moved from or never created");
    if (triangles.size_bytes() % sizeof(Triangle) != 0)
      throw RuntimeError("create_mesh: the triangle buffer has " +
                         std::to_string(triangles.size_bytes() / sizeof(uint)) +
                         " indices, not a multiple of 3");
    return Mesh{_impl, _impl->create_mesh().handle,
                vertices.handle(), vertices.offset_bytes(), vertices.size_bytes(),
                vertices.stride(), triangles.handle(), triangles.offset_bytes(),
                triangles.size_bytes()};
  }
  template <typename V, typename I>
  [[nodiscard]] Mesh create_mesh(const Buffer<V> &vertices, const Buffer<I> &triangles) {
    return create_mesh(vertices.view(), triangles.view());
  }
  [[nodiscard]] Accel create_accel() {
    return Accel{_impl, _impl->create_accel().handle};
  }
  /// A bindless array of `size` empty slots.
  [[nodiscard]] BindlessArray create_bindless_array(size_t size) {
    return BindlessArray{_impl, _impl->create_bindless_array(size).handle, size};
  }

  /// A stream; by default its command lists run in dependency layers
  /// (StreamOption::reorder).
  [[nodiscard]] Stream create_stream(const StreamOption &option = {}) {
    return Stream{_impl, _impl->create_stream(option).handle};
  }

  [[nodiscard]] Event create_event() {
    return Event{_impl, _impl->create_event().handle};
  }

  /// Compiles a Kernel1D/2D/3D (see luisa/dsl/func.h) into a Shader.
  template <typename Kernel>
    requires requires(const Kernel &k) {
      typename Kernel::shader_type;
      { k.shader_module() } -> std::convertible_to<ShaderModule>;
    }
  [[nodiscard]] typename Kernel::shader_type
  compile(const Kernel &kernel, const ShaderOption &option = {}) {
    return typename Kernel::shader_type{_impl, kernel.shader_module(), option};
  }

private:
  template <typename T>
  static void check_storage(PixelStorage storage) {
    if (!pixel_storage_compatible<T>(storage))
      throw RuntimeError(std::is_same_v<T, float>
                             ? "float images cannot use INT storage"
                             : "integer images cannot use HALF or FLOAT storage");
  }

  std::shared_ptr<DeviceInterface> _impl;
};

} // namespace luisa::compute
