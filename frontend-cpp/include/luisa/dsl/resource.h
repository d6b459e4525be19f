//===- resource.h - buffers and images in kernels ---------------*- C++ -*-===//
//
// Kernel and callable parameters of resource type: BufferVar<T>,
// ImageVar<T> (T = float, int or uint), VolumeVar<T>. They are handles:
// copying one copies the handle, and they cannot be assigned.
//
//   Kernel1D scale = [](BufferVar<float> buf, Float k) {
//     UInt i = dispatch_id().x;
//     buf.write(i, buf.read(i) * k);
//   };
//
// The runtime's resources can also be used directly (captured): the
// function gets a hidden parameter that every dispatch binds to them.
//
//   Kernel1D add = [&](Float k) { UInt i = dispatch_id().x;
//                                 out->write(i, in->read(i) + k); };
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/builtin.h"
#include "luisa/runtime/buffer.h"
#include "luisa/runtime/image.h"

namespace luisa::compute {

namespace detail {

template <typename T>
concept index_like = std::is_integral_v<expr_value_t<T>> && expr_like<T>;

/// `buffer.atomic(i)`: read-modify-write of one element, each returning the
/// old value.
template <typename T>
class AtomicRef {
public:
  AtomicRef(const Expression *buffer, const Expression *index) noexcept
      : _buffer{buffer}, _index{index} {}

#define LUISA_DSL_ATOMIC(name, op)                                             \
  template <typename V>                                                        \
    requires std::convertible_to<V, Expr<T>>                                   \
  Expr<T> name(const V &value,                                                 \
               SourceLocation location = SourceLocation::current()) const {    \
    return call<T>(CallOp::op, location, _buffer, _index,                      \
                   Expr<T>(value).expression());                               \
  }
  LUISA_DSL_ATOMIC(exchange, ATOMIC_EXCHANGE)
  LUISA_DSL_ATOMIC(fetch_add, ATOMIC_FETCH_ADD)
  LUISA_DSL_ATOMIC(fetch_sub, ATOMIC_FETCH_SUB)
  LUISA_DSL_ATOMIC(fetch_min, ATOMIC_FETCH_MIN)
  LUISA_DSL_ATOMIC(fetch_max, ATOMIC_FETCH_MAX)
#undef LUISA_DSL_ATOMIC
#define LUISA_DSL_ATOMIC_BITWISE(name, op)                                     \
  template <typename V>                                                        \
    requires(std::convertible_to<V, Expr<T>> && std::is_integral_v<T>)         \
  Expr<T> name(const V &value,                                                 \
               SourceLocation location = SourceLocation::current()) const {    \
    return call<T>(CallOp::op, location, _buffer, _index,                      \
                   Expr<T>(value).expression());                               \
  }
  LUISA_DSL_ATOMIC_BITWISE(fetch_and, ATOMIC_FETCH_AND)
  LUISA_DSL_ATOMIC_BITWISE(fetch_or, ATOMIC_FETCH_OR)
  LUISA_DSL_ATOMIC_BITWISE(fetch_xor, ATOMIC_FETCH_XOR)
#undef LUISA_DSL_ATOMIC_BITWISE

  /// Stores `desired` if the element equals `expected` (bitwise); returns the
  /// old element.
  template <typename E, typename D>
    requires(std::convertible_to<E, Expr<T>> && std::convertible_to<D, Expr<T>>)
  Expr<T> compare_exchange(const E &expected, const D &desired,
                           SourceLocation location = SourceLocation::current()) const {
    return call<T>(CallOp::ATOMIC_COMPARE_EXCHANGE, location, _buffer, _index,
                   Expr<T>(expected).expression(), Expr<T>(desired).expression());
  }

private:
  const Expression *_buffer;
  const Expression *_index;
};

} // namespace detail

namespace detail {

template <typename T>
const Expression *capture(const BufferView<T> &view, SourceLocation location) {
  CapturedResource resource{CapturedResource::Tag::BUFFER, view.handle(),
                            view.offset_bytes(), view.size_bytes(), view.stride()};
  return builder()->capture(Type::of<Buffer<T>>(), resource, location);
}
template <typename T>
const Expression *capture(const ImageView<T> &view, SourceLocation location) {
  CapturedResource resource{CapturedResource::Tag::IMAGE, view.handle()};
  return builder()->capture(Type::of<Image<T>>(), resource, location);
}
template <typename T>
const Expression *capture(const VolumeView<T> &view, SourceLocation location) {
  CapturedResource resource{CapturedResource::Tag::VOLUME, view.handle()};
  return builder()->capture(Type::of<Volume<T>>(), resource, location);
}

} // namespace detail

template <typename T>
struct Expr<Buffer<T>> {
  using value_type = Buffer<T>;
  explicit Expr(const detail::Expression *e) noexcept : _expression{e} {}
  /// Captures a runtime buffer or view.
  Expr(const BufferView<T> &view, SourceLocation location = SourceLocation::current())
      : _expression{detail::capture(view, location)} {}
  Expr(const Buffer<T> &buffer, SourceLocation location = SourceLocation::current())
      : Expr{buffer.view(), location} {}
  Expr(const Expr &) = default;
  Expr &operator=(const Expr &) = delete;
  [[nodiscard]] const detail::Expression *expression() const noexcept {
    return _expression;
  }

  template <typename I>
    requires detail::index_like<I>
  [[nodiscard]] Expr<T> read(const I &index,
                             SourceLocation location = SourceLocation::current()) const {
    return detail::call<T>(detail::CallOp::BUFFER_READ, location, _expression,
                           detail::convert<uint>(index));
  }
  template <typename I, typename V>
    requires(detail::index_like<I> && std::convertible_to<V, Expr<T>>)
  void write(const I &index, const V &value,
             SourceLocation location = SourceLocation::current()) const {
    const detail::Expression *args[] = {_expression, detail::convert<uint>(index),
                                        Expr<T>(value).expression()};
    detail::call_void(detail::CallOp::BUFFER_WRITE, location, args);
  }
  /// The element count, as an unsigned 32-bit integer.
  [[nodiscard]] Expr<uint> size(SourceLocation location = SourceLocation::current()) const {
    return detail::call<uint>(detail::CallOp::BUFFER_SIZE, location, _expression);
  }
  template <typename I>
    requires(detail::index_like<I> &&
             (std::is_same_v<T, int> || std::is_same_v<T, uint> ||
              std::is_same_v<T, slong> || std::is_same_v<T, ulong> ||
              std::is_same_v<T, float>))
  [[nodiscard]] detail::AtomicRef<T> atomic(const I &index) const {
    return detail::AtomicRef<T>{_expression, detail::convert<uint>(index)};
  }

private:
  const detail::Expression *_expression;
};

namespace detail {

template <typename T, uint32_t D>
struct ImageExpr {
  using texel_type = Vector<std::conditional_t<std::is_same_v<T, float>, float,
                                               std::conditional_t<std::is_same_v<T, int>, int, uint>>,
                            4>;
  using coord_type = Vector<uint, D>;
  explicit ImageExpr(const Expression *e) noexcept : _expression{e} {}
  [[nodiscard]] const Expression *expression() const noexcept {
    return _expression;
  }
  /// The texel at integer coordinates.
  template <typename C>
    requires(expr_like<C> && is_vector_v<expr_value_t<C>> &&
             expr_value_t<C>::dimension == D &&
             std::is_integral_v<typename expr_value_t<C>::value_type>)
  [[nodiscard]] Expr<texel_type> read(const C &coord,
                                      SourceLocation location = SourceLocation::current()) const {
    return call<texel_type>(CallOp::IMAGE_READ, location, _expression,
                            convert<coord_type>(coord));
  }
  template <typename C, typename V>
    requires(expr_like<C> && is_vector_v<expr_value_t<C>> &&
             expr_value_t<C>::dimension == D &&
             std::is_integral_v<typename expr_value_t<C>::value_type> &&
             std::convertible_to<V, Expr<texel_type>>)
  void write(const C &coord, const V &texel,
             SourceLocation location = SourceLocation::current()) const {
    const Expression *args[] = {_expression, convert<coord_type>(coord),
                                Expr<texel_type>(texel).expression()};
    call_void(CallOp::IMAGE_WRITE, location, args);
  }
  [[nodiscard]] Expr<coord_type> size(SourceLocation location = SourceLocation::current()) const {
    return call<coord_type>(CallOp::IMAGE_SIZE, location, _expression);
  }

private:
  const Expression *_expression;
};

} // namespace detail

template <typename T>
struct Expr<Image<T>> : detail::ImageExpr<T, 2> {
  using value_type = Image<T>;
  using detail::ImageExpr<T, 2>::ImageExpr;
  /// Captures a runtime image.
  Expr(const ImageView<T> &view, SourceLocation location = SourceLocation::current())
      : detail::ImageExpr<T, 2>{detail::capture(view, location)} {}
  Expr(const Image<T> &image, SourceLocation location = SourceLocation::current())
      : Expr{image.view(), location} {}
  Expr(const Expr &) = default;
  Expr &operator=(const Expr &) = delete;
};

template <typename T>
struct Expr<Volume<T>> : detail::ImageExpr<T, 3> {
  using value_type = Volume<T>;
  using detail::ImageExpr<T, 3>::ImageExpr;
  /// Captures a runtime volume.
  Expr(const VolumeView<T> &view, SourceLocation location = SourceLocation::current())
      : detail::ImageExpr<T, 3>{detail::capture(view, location)} {}
  Expr(const Volume<T> &volume, SourceLocation location = SourceLocation::current())
      : Expr{volume.view(), location} {}
  Expr(const Expr &) = default;
  Expr &operator=(const Expr &) = delete;
};

namespace detail {

/// `buffer->read(i)` on a runtime buffer: each use captures it (once per
/// function) and forwards to the DSL's Expr<Buffer<T>>.
template <typename T>
class CaptureProxy<BufferView<T>> {
public:
  explicit CaptureProxy(const BufferView<T> &view) noexcept : _view{view} {}
  [[nodiscard]] const CaptureProxy *operator->() const noexcept { return this; }

  template <typename I>
    requires index_like<I>
  [[nodiscard]] Expr<T> read(const I &index,
                             SourceLocation location = SourceLocation::current()) const {
    return Expr<Buffer<T>>{_view, location}.read(index, location);
  }
  template <typename I, typename V>
    requires(index_like<I> && std::convertible_to<V, Expr<T>>)
  void write(const I &index, const V &value,
             SourceLocation location = SourceLocation::current()) const {
    Expr<Buffer<T>>{_view, location}.write(index, value, location);
  }
  [[nodiscard]] Expr<uint> size(SourceLocation location = SourceLocation::current()) const {
    return Expr<Buffer<T>>{_view, location}.size(location);
  }
  template <typename I>
    requires index_like<I>
  [[nodiscard]] auto atomic(const I &index,
                            SourceLocation location = SourceLocation::current()) const {
    return Expr<Buffer<T>>{_view, location}.atomic(index);
  }

private:
  BufferView<T> _view;
};

template <typename View, typename Tag>
class TextureCaptureProxy {
public:
  explicit TextureCaptureProxy(const View &view) noexcept : _view{view} {}
  [[nodiscard]] const TextureCaptureProxy *operator->() const noexcept {
    return this;
  }
  template <typename C>
  [[nodiscard]] auto read(const C &coord,
                          SourceLocation location = SourceLocation::current()) const {
    return Expr<Tag>{_view, location}.read(coord, location);
  }
  template <typename C, typename V>
  void write(const C &coord, const V &texel,
             SourceLocation location = SourceLocation::current()) const {
    Expr<Tag>{_view, location}.write(coord, texel, location);
  }
  [[nodiscard]] auto size(SourceLocation location = SourceLocation::current()) const {
    return Expr<Tag>{_view, location}.size(location);
  }

private:
  View _view;
};

template <typename T>
class CaptureProxy<ImageView<T>> : public TextureCaptureProxy<ImageView<T>, Image<T>> {
public:
  using TextureCaptureProxy<ImageView<T>, Image<T>>::TextureCaptureProxy;
};
template <typename T>
class CaptureProxy<VolumeView<T>> : public TextureCaptureProxy<VolumeView<T>, Volume<T>> {
public:
  using TextureCaptureProxy<VolumeView<T>, Volume<T>>::TextureCaptureProxy;
};

} // namespace detail

/// Resource parameters are handles: Var<Buffer<T>> is the handle itself.
template <typename T>
  requires(detail::is_resource_tag_v<T>)
struct Var<T> : Expr<T> {
  using Expr<T>::Expr;
  Var(const Expr<T> &e, SourceLocation = SourceLocation::current())
      : Expr<T>{e} {}
  Var(const Var &) = default;
  Var &operator=(const Var &) = delete;
};

/// Block-shared memory: `size` elements of T that the threads of a block
/// share, indexed like an array. Declared anywhere in a kernel, it lives for
/// the whole block; its content starts undefined. Use barrier() between the
/// writes of one thread and the reads of another.
///
///   Shared<float> tile{256};
///   tile[thread_id().x] = x;
///   barrier();
template <typename T>
class Shared {
public:
  explicit Shared(uint32_t size, SourceLocation location = SourceLocation::current())
      : _size{size},
        _expression{detail::builder()->shared(Type::array(Type::of<T>(), size))} {
    detail::builder()->mark(location);
  }
  Shared(const Shared &) = delete;
  Shared &operator=(const Shared &) = delete;

  template <typename I>
    requires detail::index_like<I>
  [[nodiscard]] Ref<T> operator[](const I &index) const {
    return detail::element_at<T, true>(_expression, index);
  }
  [[nodiscard]] uint32_t size() const noexcept { return _size; }

private:
  uint32_t _size;
  const detail::Expression *_expression;
};

template <typename T>
using BufferVar = Var<Buffer<T>>;
template <typename T>
using ImageVar = Var<Image<T>>;
template <typename T>
using VolumeVar = Var<Volume<T>>;
using BufferFloat = BufferVar<float>;
using BufferInt = BufferVar<int>;
using BufferUInt = BufferVar<uint>;
using ImageFloat = ImageVar<float>;
using ImageInt = ImageVar<int>;
using ImageUInt = ImageVar<uint>;

} // namespace luisa::compute
