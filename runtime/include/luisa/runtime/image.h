//===- image.h - storage images and volumes ---------------------*- C++ -*-===//
//
// Image<T> (2D) and Volume<T> (3D) with T = float, int or uint, the texel
// type kernels see (float4 / int4 / uint4). Kernels read and write them by
// integer coordinates; sampling comes with the texture issue.
//
//   Image<float> img = device.create_image<float>(PixelStorage::BYTE4, 640, 480);
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/core/basic_types.h"
#include "luisa/runtime/error.h"
#include "luisa/runtime/resource.h"

namespace luisa::compute {

namespace detail {

template <typename T, uint32_t D>
class TextureView {
  static_assert(std::is_same_v<T, float> || std::is_same_v<T, int> ||
                    std::is_same_v<T, uint>,
                "image texels are float, int or uint");

public:
  TextureView() noexcept = default;
  TextureView(uint64_t handle, PixelStorage storage,
              Vector<uint, 3> size) noexcept
      : _handle{handle}, _storage{storage}, _size{size} {}

  [[nodiscard]] uint64_t handle() const noexcept { return _handle; }
  [[nodiscard]] bool valid() const noexcept {
    return _handle != invalid_resource_handle;
  }
  [[nodiscard]] PixelStorage storage() const noexcept { return _storage; }
  [[nodiscard]] size_t texel_count() const noexcept {
    return size_t(_size.x) * _size.y * _size.z;
  }
  /// Bytes of host memory copy_from reads and copy_to writes.
  [[nodiscard]] size_t size_bytes() const noexcept {
    return texel_count() * pixel_storage_size(_storage);
  }
  [[nodiscard]] std::unique_ptr<TextureUploadCommand> copy_from(const void *data) const {
    return std::make_unique<TextureUploadCommand>(_handle, size_bytes(), data);
  }
  [[nodiscard]] std::unique_ptr<TextureDownloadCommand> copy_to(void *data) const {
    return std::make_unique<TextureDownloadCommand>(_handle, size_bytes(), data);
  }

protected:
  uint64_t _handle = invalid_resource_handle;
  PixelStorage _storage = PixelStorage::BYTE4;
  Vector<uint, 3> _size{0u, 0u, 0u};
};

} // namespace detail

template <typename T>
class ImageView : public detail::TextureView<T, 2> {
public:
  using detail::TextureView<T, 2>::TextureView;
  [[nodiscard]] Vector<uint, 2> size() const noexcept {
    return {this->_size.x, this->_size.y};
  }
  /// In a kernel or callable: `image->read(xy)`, `image->write(xy, texel)`,
  /// `image->size()` capture the image.
  [[nodiscard]] detail::CaptureProxy<ImageView> operator->() const {
    return detail::CaptureProxy<ImageView>{*this};
  }
};

template <typename T>
class VolumeView : public detail::TextureView<T, 3> {
public:
  using detail::TextureView<T, 3>::TextureView;
  [[nodiscard]] Vector<uint, 3> size() const noexcept { return this->_size; }
  /// In a kernel or callable: captures the volume (see ImageView).
  [[nodiscard]] detail::CaptureProxy<VolumeView> operator->() const {
    return detail::CaptureProxy<VolumeView>{*this};
  }
};

template <typename T>
class Image final : public Resource {
public:
  Image() noexcept = default;
  Image(std::shared_ptr<DeviceInterface> device, uint64_t handle,
        PixelStorage storage, Vector<uint, 2> size) noexcept
      : Resource{std::move(device), Tag::TEXTURE, handle}, _storage{storage},
        _size{size} {}
  [[nodiscard]] Vector<uint, 2> size() const noexcept { return _size; }
  [[nodiscard]] PixelStorage storage() const noexcept { return _storage; }
  [[nodiscard]] ImageView<T> view() const noexcept {
    return ImageView<T>{handle(), _storage, {_size.x, _size.y, 1u}};
  }
  operator ImageView<T>() const noexcept { return view(); }
  /// In a kernel or callable: captures the image (see ImageView).
  [[nodiscard]] detail::CaptureProxy<ImageView<T>> operator->() const {
    return detail::CaptureProxy<ImageView<T>>{view()};
  }
  [[nodiscard]] size_t size_bytes() const noexcept { return view().size_bytes(); }
  [[nodiscard]] auto copy_from(const void *data) const { return view().copy_from(data); }
  [[nodiscard]] auto copy_to(void *data) const { return view().copy_to(data); }

private:
  PixelStorage _storage = PixelStorage::BYTE4;
  Vector<uint, 2> _size{0u, 0u};
};

template <typename T>
class Volume final : public Resource {
public:
  Volume() noexcept = default;
  Volume(std::shared_ptr<DeviceInterface> device, uint64_t handle,
         PixelStorage storage, Vector<uint, 3> size) noexcept
      : Resource{std::move(device), Tag::TEXTURE, handle}, _storage{storage},
        _size{size} {}
  [[nodiscard]] Vector<uint, 3> size() const noexcept { return _size; }
  [[nodiscard]] PixelStorage storage() const noexcept { return _storage; }
  [[nodiscard]] VolumeView<T> view() const noexcept {
    return VolumeView<T>{handle(), _storage, _size};
  }
  operator VolumeView<T>() const noexcept { return view(); }
  /// In a kernel or callable: captures the volume (see ImageView).
  [[nodiscard]] detail::CaptureProxy<VolumeView<T>> operator->() const {
    return detail::CaptureProxy<VolumeView<T>>{view()};
  }
  [[nodiscard]] size_t size_bytes() const noexcept { return view().size_bytes(); }
  [[nodiscard]] auto copy_from(const void *data) const { return view().copy_from(data); }
  [[nodiscard]] auto copy_to(void *data) const { return view().copy_to(data); }

private:
  PixelStorage _storage = PixelStorage::BYTE4;
  Vector<uint, 3> _size{0u, 0u, 0u};
};

} // namespace luisa::compute
