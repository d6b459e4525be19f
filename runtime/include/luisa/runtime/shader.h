//===- shader.h - compiled kernels and their typed dispatch -----*- C++ -*-===//
//
//   Kernel1D scale = [](BufferFloat b, Float k) { ... };
//   auto shader = device.compile(scale);          // Shader<1, Buffer<float>, float>
//   stream << shader(buffer, 2.f).dispatch(n);
//
// The arguments are checked against the kernel's signature when the program
// is compiled (a Buffer<T> parameter takes a Buffer<T> or BufferView<T>, an
// Image<T> an Image<T> or ImageView<T>, a value parameter a value of its
// type); the backend checks the rest (live resources, layouts) when the
// command is dispatched. Resources the kernel captures are bound after the
// declared arguments of every dispatch; they must outlive the shader's use.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/accel.h"
#include "luisa/runtime/bindless.h"
#include "luisa/runtime/buffer.h"
#include "luisa/runtime/image.h"

#include <array>
#include <string>

namespace luisa::compute {

namespace detail {

template <typename T>
struct shader_argument {
  using type = const T &;
};
template <typename T>
struct shader_argument<Buffer<T>> {
  using type = BufferView<T>;
};
template <typename T>
struct shader_argument<Image<T>> {
  using type = ImageView<T>;
};
template <typename T>
struct shader_argument<Volume<T>> {
  using type = VolumeView<T>;
};
template <typename T>
using shader_argument_t = typename shader_argument<T>::type;

[[noreturn]] void throw_invalid_argument(const std::string &kernel,
                                         size_t index, const char *what);

template <typename T>
void encode_argument(ShaderDispatchCommand &command, size_t index,
                     const T &value) {
  static_assert(std::is_trivially_copyable_v<T>,
                "kernel value arguments must be trivially copyable");
  command.encode_uniform(&value, sizeof(T), alignof(T));
}
template <typename T>
void encode_argument(ShaderDispatchCommand &command, size_t index,
                     const BufferView<T> &view) {
  if (!view.valid())
    throw_invalid_argument(command.kernel_name(), index,
                           "a buffer that was moved from or never created");
  command.encode_buffer(view.handle(), view.offset_bytes(), view.size_bytes(),
                        view.stride());
}
template <typename T, uint32_t D>
void encode_texture(ShaderDispatchCommand &command, size_t index,
                    const TextureView<T, D> &view) {
  if (!view.valid())
    throw_invalid_argument(command.kernel_name(), index,
                           "an image that was moved from or never created");
  command.encode_texture(view.handle());
}
template <typename T>
void encode_argument(ShaderDispatchCommand &command, size_t index,
                     const ImageView<T> &view) {
  encode_texture(command, index, view);
}
template <typename T>
void encode_argument(ShaderDispatchCommand &command, size_t index,
                     const VolumeView<T> &view) {
  encode_texture(command, index, view);
}

inline void encode_argument(ShaderDispatchCommand &command, size_t index,
                            const Accel &accel) {
  if (!accel.valid())
    throw_invalid_argument(command.kernel_name(), index,
                           "an accel that was moved from or never created");
  command.encode_accel(accel.handle());
}

inline void encode_argument(ShaderDispatchCommand &command, size_t index,
                            const BindlessArray &array) {
  if (!array.valid())
    throw_invalid_argument(command.kernel_name(), index,
                           "a bindless array that was moved from or never created");
  command.encode_bindless(array.handle());
}

/// Binds the resources the kernel captures, after its declared arguments.
void encode_captures(ShaderDispatchCommand &command,
                     const std::vector<CapturedResource> &captures);

/// Throws RuntimeError for a dispatch with no thread.
void check_dispatch_size(const std::string &kernel,
                         std::array<uint32_t, 3> size);

} // namespace detail

/// An encoded call, waiting for its dispatch size.
template <size_t N>
class ShaderInvoke {
public:
  explicit ShaderInvoke(std::unique_ptr<ShaderDispatchCommand> command) noexcept
      : _command{std::move(command)} {}

  [[nodiscard]] std::unique_ptr<Command> dispatch(uint32_t x) &&
    requires(N == 1)
  {
    return finish({x, 1u, 1u});
  }
  [[nodiscard]] std::unique_ptr<Command> dispatch(uint32_t x, uint32_t y) &&
    requires(N == 2)
  {
    return finish({x, y, 1u});
  }
  [[nodiscard]] std::unique_ptr<Command> dispatch(Vector<uint, 2> size) &&
    requires(N == 2)
  {
    return finish({size.x, size.y, 1u});
  }
  [[nodiscard]] std::unique_ptr<Command> dispatch(uint32_t x, uint32_t y,
                                                  uint32_t z) &&
    requires(N == 3)
  {
    return finish({x, y, z});
  }
  [[nodiscard]] std::unique_ptr<Command> dispatch(Vector<uint, 3> size) &&
    requires(N == 3)
  {
    return finish({size.x, size.y, size.z});
  }

private:
  std::unique_ptr<Command> finish(std::array<uint32_t, 3> size) {
    detail::check_dispatch_size(_command->kernel_name(), size);
    _command->set_dispatch_size(size);
    return std::move(_command);
  }

  std::unique_ptr<ShaderDispatchCommand> _command;
};

template <size_t N, typename... Args>
class Shader final : public Resource {
public:
  Shader() noexcept = default;
  Shader(std::shared_ptr<DeviceInterface> device, const ShaderModule &module,
         const ShaderOption &option)
      : Resource{device, Tag::SHADER,
                 device->create_shader(module, option).handle},
        _name{module.kernel_symbol}, _captures{module.captures},
        _usage{device->shader_argument_usage(handle())} {}

  [[nodiscard]] ShaderInvoke<N>
  operator()(detail::shader_argument_t<Args>... args) const {
    if (!valid())
      throw RuntimeError("dispatching a shader that was moved from or never "
                         "compiled");
    auto command = std::make_unique<ShaderDispatchCommand>(handle(), _name);
    size_t index = 0;
    (detail::encode_argument(*command, index++, args), ...);
    detail::encode_captures(*command, _captures);
    for (size_t i = 0; i < _usage.size(); ++i)
      command->set_usage(i, _usage[i]);
    return ShaderInvoke<N>{std::move(command)};
  }

  /// The kernel's symbol in the IR (its name with a unique suffix).
  [[nodiscard]] const std::string &name() const noexcept { return _name; }

  /// The resources the kernel captures, bound to every dispatch.
  [[nodiscard]] const std::vector<CapturedResource> &captures() const noexcept {
    return _captures;
  }
  /// How the kernel uses each argument (declared, then captured), from the
  /// IR's usage analysis; empty when the backend does not say.
  [[nodiscard]] const std::vector<ResourceUsage> &argument_usage() const noexcept {
    return _usage;
  }

private:
  std::string _name;
  std::vector<CapturedResource> _captures;
  std::vector<ResourceUsage> _usage;
};

} // namespace luisa::compute
