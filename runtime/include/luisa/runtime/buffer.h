//===- buffer.h - typed linear device memory --------------------*- C++ -*-===//
//
//   Buffer<float> b = device.create_buffer<float>(n);
//   stream << b.copy_from(host.data()) << kernel(b).dispatch(n)
//          << b.view(0, 16).copy_to(out.data()) << synchronize();
//
// In kernels, `b->read(i)` captures the buffer (luisa/dsl.h).
//
// Elements have the kernel memory layout (docs/ir.md): T is a scalar,
// luisa::Vector, luisa::Matrix, std::array or a LUISA_STRUCT.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/error.h"
#include "luisa/runtime/resource.h"

#include <string>
#include <type_traits>

namespace luisa::compute {

template <typename T>
class BufferView;

template <typename T>
class Buffer final : public Resource {
  static_assert(std::is_trivially_copyable_v<T>,
                "buffer elements must be trivially copyable");

public:
  Buffer() noexcept = default;
  Buffer(std::shared_ptr<DeviceInterface> device, const BufferCreationInfo &info,
         size_t size) noexcept
      : Resource{std::move(device), Tag::BUFFER, info.handle}, _size{size} {}

  [[nodiscard]] size_t size() const noexcept { return valid() ? _size : 0; }
  [[nodiscard]] size_t size_bytes() const noexcept { return size() * sizeof(T); }
  [[nodiscard]] static constexpr size_t stride() noexcept { return sizeof(T); }

  [[nodiscard]] BufferView<T> view() const noexcept {
    return BufferView<T>{handle(), 0, size(), size()};
  }
  /// Elements [offset, offset + count); throws RuntimeError past the end.
  [[nodiscard]] BufferView<T> view(size_t offset, size_t count) const {
    return view().subview(offset, count);
  }
  operator BufferView<T>() const noexcept { return view(); }
  /// In a kernel or callable: `buffer->read(i)`, `buffer->write(i, x)`,
  /// `buffer->atomic(i)`, `buffer->size()` capture the buffer.
  [[nodiscard]] detail::CaptureProxy<BufferView<T>> operator->() const {
    return detail::CaptureProxy<BufferView<T>>{view()};
  }

  [[nodiscard]] auto copy_from(const void *data) const { return view().copy_from(data); }
  [[nodiscard]] auto copy_to(void *data) const { return view().copy_to(data); }
  [[nodiscard]] auto copy_from(BufferView<T> source) const {
    return view().copy_from(source);
  }

private:
  size_t _size = 0;
};

/// A non-owning range of a buffer's elements.
template <typename T>
class BufferView {
public:
  BufferView() noexcept = default;
  BufferView(uint64_t handle, size_t offset, size_t size,
             size_t total_size) noexcept
      : _handle{handle}, _offset{offset}, _size{size}, _total_size{total_size} {}

  [[nodiscard]] uint64_t handle() const noexcept { return _handle; }
  [[nodiscard]] bool valid() const noexcept {
    return _handle != invalid_resource_handle;
  }
  [[nodiscard]] size_t offset() const noexcept { return _offset; }
  [[nodiscard]] size_t offset_bytes() const noexcept { return _offset * sizeof(T); }
  [[nodiscard]] size_t size() const noexcept { return _size; }
  [[nodiscard]] size_t size_bytes() const noexcept { return _size * sizeof(T); }
  [[nodiscard]] static constexpr size_t stride() noexcept { return sizeof(T); }

  [[nodiscard]] BufferView subview(size_t offset, size_t count) const {
    if (offset > _size || count > _size - offset)
      throw RuntimeError("buffer view [" + std::to_string(offset) + ", " +
                         std::to_string(offset + count) +
                         ") exceeds a view of " + std::to_string(_size) +
                         " elements");
    return BufferView{_handle, _offset + offset, count, _total_size};
  }

  /// In a kernel or callable: captures the view (see Buffer::operator->).
  [[nodiscard]] detail::CaptureProxy<BufferView> operator->() const {
    return detail::CaptureProxy<BufferView>{*this};
  }

  [[nodiscard]] std::unique_ptr<BufferUploadCommand> copy_from(const void *data) const {
    return std::make_unique<BufferUploadCommand>(_handle, offset_bytes(),
                                                 size_bytes(), data);
  }
  [[nodiscard]] std::unique_ptr<BufferDownloadCommand> copy_to(void *data) const {
    return std::make_unique<BufferDownloadCommand>(_handle, offset_bytes(),
                                                   size_bytes(), data);
  }
  /// Copies `source` into this view; both must have the same size.
  [[nodiscard]] std::unique_ptr<BufferCopyCommand> copy_from(BufferView source) const {
    if (source.size() != _size)
      throw RuntimeError("buffer copy from a view of " +
                         std::to_string(source.size()) + " elements into one of " +
                         std::to_string(_size));
    return std::make_unique<BufferCopyCommand>(source.handle(),
                                               _handle, source.offset_bytes(),
                                               offset_bytes(), size_bytes());
  }

private:
  uint64_t _handle = invalid_resource_handle;
  size_t _offset = 0, _size = 0, _total_size = 0;
};

} // namespace luisa::compute
