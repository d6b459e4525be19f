//===- bindless.h - bindless arrays in kernels ------------------*- C++ -*-===//
//
// A BindlessArray (luisa/runtime/bindless.h), taken as a parameter
// (BindlessVar) or captured (`heap->buffer<float>(0)`), indexed at run time:
//
//   Kernel1D shade = [](BindlessVar heap, UInt material) {
//     Float3 albedo = heap.buffer<float3>(material).read(0u);
//     Float4 texel = heap.tex2d(material + 1u).sample(uv);
//   };
//
// Reads of an empty slot, a slot of another kind or past the end of the
// slot's buffer or texture give zero, sizes 0 (every backend).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/builtin.h"
#include "luisa/dsl/resource.h"
#include "luisa/runtime/bindless.h"

namespace luisa::compute {

namespace detail {

inline const Expression *capture(const BindlessArray &array, SourceLocation location) {
  CapturedResource resource{CapturedResource::Tag::BINDLESS, array.handle()};
  return builder()->capture(Type::of<BindlessArray>(), resource, location);
}

/// `heap.buffer<T>(slot)`: the buffer in a slot, viewed as elements of T.
template <typename T>
class BindlessBuffer {
public:
  BindlessBuffer(const Expression *heap, const Expression *slot) noexcept
      : _heap{heap}, _slot{slot} {}
  template <typename I>
    requires index_like<I>
  [[nodiscard]] Expr<T> read(const I &index,
                             SourceLocation location = SourceLocation::current()) const {
    return call<T>(CallOp::BINDLESS_BUFFER_READ, location, _heap, _slot, convert<uint>(index));
  }
  /// The number of whole elements of T in the slot's buffer.
  [[nodiscard]] Expr<uint> size(SourceLocation location = SourceLocation::current()) const {
    FunctionBuilder *b = builder();
    const Expression *e = b->bindless_buffer_size(Type::of<T>(), _heap, _slot);
    b->mark(location);
    return Expr<uint>{e};
  }

private:
  const Expression *_heap;
  const Expression *_slot;
};

/// `heap.tex2d(slot)` and `heap.tex3d(slot)`: the texture in a slot.
template <uint32_t D>
class BindlessTexture {
public:
  using coord_type = Vector<float, D>;
  using texel_coord_type = Vector<int, D>;
  BindlessTexture(const Expression *heap, const Expression *slot) noexcept
      : _heap{heap}, _slot{slot} {}

  /// Samples at normalized coordinates with the slot's sampler.
  template <typename C>
    requires std::convertible_to<C, Expr<coord_type>>
  [[nodiscard]] Expr<float4> sample(const C &uv,
                                    SourceLocation location = SourceLocation::current()) const {
    return call<float4>(CallOp::BINDLESS_SAMPLE, location, _heap, _slot,
                        Expr<coord_type>(uv).expression());
  }
  /// Samples mip level `level`: the nearest level with a point filter, a
  /// blend of the two around it with a linear one (clamped to the levels).
  template <typename C, typename L>
    requires(std::convertible_to<C, Expr<coord_type>> && std::convertible_to<L, Expr<float>>)
  [[nodiscard]] Expr<float4> sample(const C &uv, const L &level,
                                    SourceLocation location = SourceLocation::current()) const {
    return call<float4>(CallOp::BINDLESS_SAMPLE, location, _heap, _slot,
                        Expr<coord_type>(uv).expression(), Expr<float>(level).expression());
  }
  /// The texel at integer coordinates of level 0, or of level `level`,
  /// without filtering.
  template <typename C>
    requires(expr_like<C> && is_vector_v<expr_value_t<C>> && expr_value_t<C>::dimension == D &&
             std::is_integral_v<typename expr_value_t<C>::value_type>)
  [[nodiscard]] Expr<float4> read(const C &coord,
                                  SourceLocation location = SourceLocation::current()) const {
    return call<float4>(CallOp::BINDLESS_READ, location, _heap, _slot,
                        convert<texel_coord_type>(coord));
  }
  template <typename C, typename L>
    requires(expr_like<C> && is_vector_v<expr_value_t<C>> && expr_value_t<C>::dimension == D &&
             std::is_integral_v<typename expr_value_t<C>::value_type> && index_like<L>)
  [[nodiscard]] Expr<float4> read(const C &coord, const L &level,
                                  SourceLocation location = SourceLocation::current()) const {
    return call<float4>(CallOp::BINDLESS_READ, location, _heap, _slot,
                        convert<texel_coord_type>(coord), convert<int>(level));
  }
  /// The size in texels of level 0, or of level `level`.
  [[nodiscard]] Expr<Vector<uint, D>> size(SourceLocation location = SourceLocation::current()) const {
    Expr<texel_coord_type> extent = call<texel_coord_type>(CallOp::BINDLESS_SIZE, location, _heap, _slot);
    return cast<Vector<uint, D>>(extent);
  }
  template <typename L>
    requires index_like<L>
  [[nodiscard]] Expr<Vector<uint, D>> size(const L &level,
                                           SourceLocation location = SourceLocation::current()) const {
    Expr<texel_coord_type> extent =
        call<texel_coord_type>(CallOp::BINDLESS_SIZE, location, _heap, _slot, convert<int>(level));
    return cast<Vector<uint, D>>(extent);
  }

private:
  const Expression *_heap;
  const Expression *_slot;
};

} // namespace detail

template <>
struct Expr<BindlessArray> {
  using value_type = BindlessArray;
  explicit Expr(const detail::Expression *e) noexcept : _expression{e} {}
  /// Captures a runtime bindless array.
  Expr(const BindlessArray &array, SourceLocation location = SourceLocation::current())
      : _expression{detail::capture(array, location)} {}
  Expr(const Expr &) = default;
  Expr &operator=(const Expr &) = delete;
  [[nodiscard]] const detail::Expression *expression() const noexcept { return _expression; }

  template <typename T, typename S>
    requires detail::index_like<S>
  [[nodiscard]] detail::BindlessBuffer<T> buffer(const S &slot) const {
    return {_expression, detail::convert<uint>(slot)};
  }
  template <typename S>
    requires detail::index_like<S>
  [[nodiscard]] detail::BindlessTexture<2> tex2d(const S &slot) const {
    return {_expression, detail::convert<uint>(slot)};
  }
  template <typename S>
    requires detail::index_like<S>
  [[nodiscard]] detail::BindlessTexture<3> tex3d(const S &slot) const {
    return {_expression, detail::convert<uint>(slot)};
  }

private:
  const detail::Expression *_expression;
};

namespace detail {

/// `heap->buffer<T>(slot)` on a runtime array captures it.
template <>
class CaptureProxy<BindlessArray> {
public:
  explicit CaptureProxy(const BindlessArray &array) noexcept : _array{&array} {}
  [[nodiscard]] const CaptureProxy *operator->() const noexcept { return this; }
  template <typename T, typename S>
  [[nodiscard]] BindlessBuffer<T> buffer(const S &slot,
                                         SourceLocation location = SourceLocation::current()) const {
    return Expr<BindlessArray>{*_array, location}.template buffer<T>(slot);
  }
  template <typename S>
  [[nodiscard]] BindlessTexture<2> tex2d(const S &slot,
                                         SourceLocation location = SourceLocation::current()) const {
    return Expr<BindlessArray>{*_array, location}.tex2d(slot);
  }
  template <typename S>
  [[nodiscard]] BindlessTexture<3> tex3d(const S &slot,
                                         SourceLocation location = SourceLocation::current()) const {
    return Expr<BindlessArray>{*_array, location}.tex3d(slot);
  }

private:
  const BindlessArray *_array;
};

} // namespace detail

using BindlessVar = Var<BindlessArray>;

} // namespace luisa::compute
