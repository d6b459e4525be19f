//===- resource.h - RAII ownership of device resources ----------*- C++ -*-===//

#pragma once

#include "luisa/runtime/rhi/device_interface.h"

#include <memory>
#include <utility>

namespace luisa::compute {

namespace detail {
/// What `resource->` gives inside a kernel: the DSL's handle on a captured
/// buffer, image or volume view (defined in luisa/dsl/resource.h, so using
/// it needs the DSL).
template <typename View>
class CaptureProxy;
} // namespace detail

/// Owns one device resource: move-only, destroys it on destruction. A
/// moved-from or default-constructed resource is invalid.
class Resource {
public:
  enum class Tag : uint8_t { BUFFER, TEXTURE, STREAM, SHADER, EVENT, MESH, ACCEL, BINDLESS };

  Resource() noexcept = default;
  Resource(std::shared_ptr<DeviceInterface> device, Tag tag,
           uint64_t handle) noexcept
      : _device{std::move(device)}, _tag{tag}, _handle{handle} {}
  Resource(Resource &&other) noexcept
      : _device{std::move(other._device)}, _tag{other._tag},
        _handle{std::exchange(other._handle, invalid_resource_handle)} {}
  Resource &operator=(Resource &&other) noexcept {
    if (this != &other) {
      release();
      _device = std::move(other._device);
      _tag = other._tag;
      _handle = std::exchange(other._handle, invalid_resource_handle);
    }
    return *this;
  }
  Resource(const Resource &) = delete;
  Resource &operator=(const Resource &) = delete;
  ~Resource() noexcept { release(); }

  [[nodiscard]] uint64_t handle() const noexcept { return _handle; }
  [[nodiscard]] bool valid() const noexcept {
    return _handle != invalid_resource_handle;
  }
  explicit operator bool() const noexcept { return valid(); }
  [[nodiscard]] DeviceInterface *device() const noexcept { return _device.get(); }

protected:
  [[nodiscard]] const std::shared_ptr<DeviceInterface> &device_ptr() const noexcept {
    return _device;
  }

private:
  void release() noexcept {
    if (!valid() || !_device)
      return;
    switch (_tag) {
    case Tag::BUFFER:
      _device->destroy_buffer(_handle);
      break;
    case Tag::TEXTURE:
      _device->destroy_texture(_handle);
      break;
    case Tag::STREAM:
      _device->destroy_stream(_handle);
      break;
    case Tag::SHADER:
      _device->destroy_shader(_handle);
      break;
    case Tag::EVENT:
      _device->destroy_event(_handle);
      break;
    case Tag::MESH:
      _device->destroy_mesh(_handle);
      break;
    case Tag::ACCEL:
      _device->destroy_accel(_handle);
      break;
    case Tag::BINDLESS:
      _device->destroy_bindless_array(_handle);
      break;
    }
    _handle = invalid_resource_handle;
  }

  std::shared_ptr<DeviceInterface> _device;
  Tag _tag = Tag::BUFFER;
  uint64_t _handle = invalid_resource_handle;
};

} // namespace luisa::compute
