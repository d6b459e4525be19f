//===- type.cpp - run-time descriptions of kernel types -------------------===//

#include "luisa/core/type.h"

#include <bit>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <unordered_map>

namespace luisa::compute {

/// Interns every Type. Types are never destroyed: pointers stay valid for the
/// whole program, as the recorder and the runtime keep them.
class TypeRegistry {
public:
  static TypeRegistry &instance() {
    static auto *registry = new TypeRegistry();
    return *registry;
  }

  const Type *intern(Type &&candidate) {
    std::string key = make_key(candidate);
    std::lock_guard lock{_mutex};
    auto [it, inserted] = _types.try_emplace(std::move(key));
    if (inserted) {
      it->second.reset(new Type(std::move(candidate)));
    }
    return it->second.get();
  }

  static Type make() { return Type(); }
  static void set_layout(Type &t, size_t size, size_t alignment) {
    t._size = size;
    t._alignment = alignment;
  }
  static Type &fill(Type &t, Type::Tag tag, uint32_t dimension,
                    const Type *element) {
    t._tag = tag;
    t._dimension = dimension;
    t._element = element;
    return t;
  }
  static void set_members(Type &t, std::vector<const Type *> members,
                          std::string name, uint32_t alignment) {
    t._members = std::move(members);
    t._name = std::move(name);
    t._explicit_alignment = alignment;
  }

private:
  static std::string make_key(const Type &t) {
    std::string key;
    key += std::to_string(static_cast<int>(t._tag));
    key += ':';
    key += std::to_string(t._dimension);
    key += ':';
    key += std::to_string(reinterpret_cast<uintptr_t>(t._element));
    key += ':';
    key += std::to_string(t._explicit_alignment);
    for (const Type *member : t._members) {
      key += ',';
      key += std::to_string(reinterpret_cast<uintptr_t>(member));
    }
    key += ':';
    key += t._name;
    return key;
  }

  std::mutex _mutex;
  std::unordered_map<std::string, std::unique_ptr<Type>> _types;
};

namespace {

size_t align_to(size_t offset, size_t alignment) {
  return (offset + alignment - 1) / alignment * alignment;
}

[[noreturn]] void invalid(const std::string &message) {
  throw std::invalid_argument("invalid kernel type: " + message);
}

} // namespace

const Type *Type::scalar(Tag tag) {
  if (tag > Tag::FLOAT64)
    invalid("Type::scalar needs a scalar tag");
  static constexpr size_t sizes[] = {1, 1, 1, 2, 2, 4, 4, 8, 8, 2, 4, 8};
  Type t = TypeRegistry::make();
  TypeRegistry::fill(t, tag, 1, nullptr);
  size_t size = sizes[static_cast<size_t>(tag)];
  TypeRegistry::set_layout(t, size, size);
  return TypeRegistry::instance().intern(std::move(t));
}

const Type *Type::vector(const Type *element, uint32_t dimension) {
  if (element == nullptr || !element->is_scalar())
    invalid("vector elements must be scalars");
  if (dimension < 2 || dimension > 4)
    invalid("vector dimension must be 2, 3 or 4, got " +
            std::to_string(dimension));
  Type t = TypeRegistry::make();
  TypeRegistry::fill(t, Tag::VECTOR, dimension, element);
  // vector<3> is padded to four elements, as in OpenCL C.
  size_t size = element->size() * (dimension == 2 ? 2 : 4);
  TypeRegistry::set_layout(t, size, size);
  return TypeRegistry::instance().intern(std::move(t));
}

const Type *Type::matrix(uint32_t dimension) {
  if (dimension < 2 || dimension > 4)
    invalid("matrix dimension must be 2, 3 or 4, got " +
            std::to_string(dimension));
  const Type *column = vector(scalar(Tag::FLOAT32), dimension);
  Type t = TypeRegistry::make();
  TypeRegistry::fill(t, Tag::MATRIX, dimension, column);
  TypeRegistry::set_layout(t, column->size() * dimension, column->alignment());
  return TypeRegistry::instance().intern(std::move(t));
}

const Type *Type::array(const Type *element, uint32_t size) {
  if (element == nullptr || !element->is_value())
    invalid("array elements must be value types");
  if (size == 0)
    invalid("array size must be positive");
  if (element->size() * size > UINT32_MAX)
    invalid("array exceeds 4 GiB");
  Type t = TypeRegistry::make();
  TypeRegistry::fill(t, Tag::ARRAY, size, element);
  TypeRegistry::set_layout(t, element->size() * size, element->alignment());
  return TypeRegistry::instance().intern(std::move(t));
}

const Type *Type::structure(std::string_view name,
                            std::span<const Type *const> members,
                            uint32_t alignment) {
  if (name.empty())
    invalid("struct name must not be empty");
  if (members.empty())
    invalid("struct " + std::string(name) + " must have at least one member");
  size_t natural = 1;
  size_t offset = 0;
  for (const Type *member : members) {
    if (member == nullptr || !member->is_value())
      invalid("members of struct " + std::string(name) +
              " must be value types");
    offset = align_to(offset, member->alignment()) + member->size();
    natural = std::max(natural, member->alignment());
  }
  if (alignment != 0 && (!std::has_single_bit(alignment) || alignment < natural))
    invalid("alignment " + std::to_string(alignment) + " of struct " +
            std::string(name) + " must be a power of two no smaller than " +
            std::to_string(natural));
  // An explicit alignment equal to the natural one is no alignment at all.
  uint32_t explicit_alignment = alignment > natural ? alignment : 0;
  size_t struct_alignment = std::max<size_t>(natural, explicit_alignment);
  Type t = TypeRegistry::make();
  TypeRegistry::fill(t, Tag::STRUCTURE, static_cast<uint32_t>(members.size()),
                     nullptr);
  TypeRegistry::set_members(t, {members.begin(), members.end()},
                            std::string(name), explicit_alignment);
  TypeRegistry::set_layout(t, align_to(offset, struct_alignment),
                           struct_alignment);
  return TypeRegistry::instance().intern(std::move(t));
}

const Type *Type::buffer(const Type *element) {
  if (element == nullptr || !element->is_value())
    invalid("buffer elements must be value types");
  Type t = TypeRegistry::make();
  TypeRegistry::fill(t, Tag::BUFFER, 1, element);
  return TypeRegistry::instance().intern(std::move(t));
}

static const Type *image_like(Type::Tag tag, const Type *texel) {
  if (texel == nullptr ||
      (texel->tag() != Type::Tag::FLOAT32 && texel->tag() != Type::Tag::INT32 &&
       texel->tag() != Type::Tag::UINT32))
    invalid("image texels are read as float, int or uint");
  Type t = TypeRegistry::make();
  TypeRegistry::fill(t, tag, tag == Type::Tag::IMAGE ? 2 : 3, texel);
  return TypeRegistry::instance().intern(std::move(t));
}

const Type *Type::image(const Type *texel) {
  return image_like(Tag::IMAGE, texel);
}

const Type *Type::volume(const Type *texel) {
  return image_like(Tag::VOLUME, texel);
}

const Type *Type::bindless_array() {
  Type t = TypeRegistry::make();
  TypeRegistry::fill(t, Tag::BINDLESS_ARRAY, 0, nullptr);
  return TypeRegistry::instance().intern(std::move(t));
}

const Type *Type::accel() {
  Type t = TypeRegistry::make();
  TypeRegistry::fill(t, Tag::ACCEL, 0, nullptr);
  return TypeRegistry::instance().intern(std::move(t));
}

bool Type::is_signed() const noexcept {
  switch (_tag) {
  case Tag::INT8:
  case Tag::INT16:
  case Tag::INT32:
  case Tag::INT64:
  case Tag::FLOAT16:
  case Tag::FLOAT32:
  case Tag::FLOAT64:
    return true;
  default:
    return false;
  }
}

std::string Type::description() const {
  static constexpr const char *scalars[] = {
      "bool",  "byte",  "ubyte", "short", "ushort", "int",
      "uint",  "slong", "ulong", "half",  "float",  "double"};
  switch (_tag) {
  case Tag::VECTOR:
    return "vector<" + _element->description() + "," +
           std::to_string(_dimension) + ">";
  case Tag::MATRIX:
    return "matrix<" + std::to_string(_dimension) + ">";
  case Tag::ARRAY:
    return "array<" + _element->description() + "," +
           std::to_string(_dimension) + ">";
  case Tag::STRUCTURE:
    return "struct " + _name;
  case Tag::BUFFER:
    return "buffer<" + _element->description() + ">";
  case Tag::IMAGE:
    return "image<" + _element->description() + ">";
  case Tag::VOLUME:
    return "volume<" + _element->description() + ">";
  case Tag::BINDLESS_ARRAY:
    return "bindless_array";
  case Tag::ACCEL:
    return "accel";
  default:
    return scalars[static_cast<size_t>(_tag)];
  }
}

std::vector<size_t> Type::member_offsets() const {
  std::vector<size_t> offsets;
  size_t offset = 0;
  for (const Type *member : _members) {
    offset = align_to(offset, member->alignment());
    offsets.push_back(offset);
    offset += member->size();
  }
  return offsets;
}

} // namespace luisa::compute
