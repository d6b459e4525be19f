//===- type.h - run-time descriptions of kernel types -----------*- C++ -*-===//
//
// A Type describes a type of the kernel language without any MLIR: the DSL
// records with it, the runtime checks kernel arguments with it, and the
// recorder turns it into the IR type in one place. Types are interned: two
// equal descriptions are the same pointer, so pointer equality is type
// equality. Unlike the IR, a Type keeps the signedness of integers.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/core/basic_types.h"
#include "luisa/core/resource_types.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace luisa::compute {

class Type {
public:
  enum class Tag : uint8_t {
    BOOL,
    INT8,
    UINT8,
    INT16,
    UINT16,
    INT32,
    UINT32,
    INT64,
    UINT64,
    FLOAT16,
    FLOAT32,
    FLOAT64,
    VECTOR,
    MATRIX,
    ARRAY,
    STRUCTURE,
    BUFFER,
    IMAGE,
    VOLUME,
    BINDLESS_ARRAY,
    ACCEL,
  };

  /// Interned constructors. They validate their arguments the way the IR's
  /// verifier does and throw std::invalid_argument on a violation.
  static const Type *scalar(Tag tag);
  static const Type *vector(const Type *element, uint32_t dimension);
  static const Type *matrix(uint32_t dimension);
  static const Type *array(const Type *element, uint32_t size);
  static const Type *structure(std::string_view name,
                               std::span<const Type *const> members,
                               uint32_t alignment = 0);
  static const Type *buffer(const Type *element);
  static const Type *image(const Type *texel);
  static const Type *volume(const Type *texel);
  static const Type *bindless_array();
  static const Type *accel();

  /// The type of the host type T (scalars, Vector, Matrix, std::array, and
  /// structs reflected with LUISA_STRUCT).
  template <typename T>
  static const Type *of() noexcept;

  [[nodiscard]] Tag tag() const noexcept { return _tag; }
  [[nodiscard]] size_t size() const noexcept { return _size; }
  [[nodiscard]] size_t alignment() const noexcept { return _alignment; }
  /// Vector and matrix dimension, array length, member count of a struct.
  [[nodiscard]] uint32_t dimension() const noexcept { return _dimension; }
  /// Vector, array and buffer element; image texel.
  [[nodiscard]] const Type *element() const noexcept { return _element; }
  [[nodiscard]] std::span<const Type *const> members() const noexcept {
    return _members;
  }
  [[nodiscard]] std::string_view name() const noexcept { return _name; }
  /// The explicit alignment of a struct, 0 when natural.
  [[nodiscard]] uint32_t explicit_alignment() const noexcept {
    return _explicit_alignment;
  }
  /// A readable description, e.g. "vector<float,3>" or "struct Ray".
  [[nodiscard]] std::string description() const;

  [[nodiscard]] bool is_scalar() const noexcept { return _tag <= Tag::FLOAT64; }
  [[nodiscard]] bool is_bool() const noexcept { return _tag == Tag::BOOL; }
  [[nodiscard]] bool is_integral() const noexcept {
    return _tag >= Tag::INT8 && _tag <= Tag::UINT64;
  }
  [[nodiscard]] bool is_signed() const noexcept;
  [[nodiscard]] bool is_floating_point() const noexcept {
    return _tag >= Tag::FLOAT16 && _tag <= Tag::FLOAT64;
  }
  [[nodiscard]] bool is_vector() const noexcept { return _tag == Tag::VECTOR; }
  [[nodiscard]] bool is_matrix() const noexcept { return _tag == Tag::MATRIX; }
  [[nodiscard]] bool is_array() const noexcept { return _tag == Tag::ARRAY; }
  [[nodiscard]] bool is_structure() const noexcept {
    return _tag == Tag::STRUCTURE;
  }
  [[nodiscard]] bool is_resource() const noexcept { return _tag >= Tag::BUFFER; }
  /// Scalars, vectors, matrices, arrays and structs.
  [[nodiscard]] bool is_value() const noexcept { return !is_resource(); }
  /// The scalar of a scalar or vector type.
  [[nodiscard]] const Type *scalar_type() const noexcept {
    return is_vector() ? _element : this;
  }

  /// Byte offsets of a struct's members.
  [[nodiscard]] std::vector<size_t> member_offsets() const;

private:
  friend class TypeRegistry;
  Type() = default;

  Tag _tag{};
  uint32_t _dimension{};
  uint32_t _explicit_alignment{};
  size_t _size{};
  size_t _alignment{};
  const Type *_element{};
  std::vector<const Type *> _members;
  std::string _name;
};

/// Specialize for host structs (LUISA_STRUCT does it): provides `name` and
/// `members()` returning the member types in order.
template <typename T>
struct struct_reflection;

namespace detail {

template <typename T>
struct TypeOf;

template <typename T>
  requires scalar<T>
struct TypeOf<T> {
  static const Type *get() noexcept {
    using Tag = Type::Tag;
    constexpr Tag tag = [] {
      if constexpr (std::is_same_v<T, bool>) return Tag::BOOL;
      else if constexpr (std::is_same_v<T, byte>) return Tag::INT8;
      else if constexpr (std::is_same_v<T, ubyte>) return Tag::UINT8;
      else if constexpr (std::is_same_v<T, short>) return Tag::INT16;
      else if constexpr (std::is_same_v<T, ushort>) return Tag::UINT16;
      else if constexpr (std::is_same_v<T, int>) return Tag::INT32;
      else if constexpr (std::is_same_v<T, uint>) return Tag::UINT32;
      else if constexpr (std::is_same_v<T, slong>) return Tag::INT64;
      else if constexpr (std::is_same_v<T, ulong>) return Tag::UINT64;
      else if constexpr (std::is_same_v<T, half>) return Tag::FLOAT16;
      else if constexpr (std::is_same_v<T, float>) return Tag::FLOAT32;
      else return Tag::FLOAT64;
    }();
    static const Type *type = Type::scalar(tag);
    return type;
  }
};

template <typename T, size_t N>
struct TypeOf<Vector<T, N>> {
  static const Type *get() noexcept {
    static const Type *type = Type::vector(TypeOf<T>::get(), N);
    return type;
  }
};

template <size_t N>
struct TypeOf<Matrix<N>> {
  static const Type *get() noexcept {
    static const Type *type = Type::matrix(N);
    return type;
  }
};

template <typename T, size_t N>
struct TypeOf<std::array<T, N>> {
  static const Type *get() noexcept {
    static const Type *type = Type::array(TypeOf<T>::get(), N);
    return type;
  }
};

template <typename T>
struct TypeOf<Buffer<T>> {
  static const Type *get() noexcept {
    static const Type *type = Type::buffer(TypeOf<T>::get());
    return type;
  }
};

template <typename T>
struct TypeOf<Image<T>> {
  static const Type *get() noexcept {
    static const Type *type = Type::image(TypeOf<T>::get());
    return type;
  }
};

template <typename T>
struct TypeOf<Volume<T>> {
  static const Type *get() noexcept {
    static const Type *type = Type::volume(TypeOf<T>::get());
    return type;
  }
};

template <>
struct TypeOf<BindlessArray> {
  static const Type *get() noexcept {
    static const Type *type = Type::bindless_array();
    return type;
  }
};

template <>
struct TypeOf<Accel> {
  static const Type *get() noexcept {
    static const Type *type = Type::accel();
    return type;
  }
};

template <typename T>
  requires requires { struct_reflection<T>::name; }
struct TypeOf<T> {
  static const Type *get() noexcept {
    static const Type *type = [] {
      auto members = struct_reflection<T>::members();
      return Type::structure(struct_reflection<T>::name, members, alignof(T));
    }();
    return type;
  }
};

} // namespace detail

template <typename T>
const Type *Type::of() noexcept {
  return detail::TypeOf<std::remove_cvref_t<T>>::get();
}

} // namespace luisa::compute
