//===- command.h - commands and command lists -------------------*- C++ -*-===//
//
// Commands are what streams execute: copies between host and device memory,
// copies between resources and kernel dispatches. They name resources by
// handle; a backend resolves and validates them when the list is dispatched.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/rhi/pixel.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace luisa::compute {

inline constexpr uint64_t invalid_resource_handle = ~uint64_t{0};

class Command {
public:
  enum class Tag : uint8_t {
    BUFFER_UPLOAD,
    BUFFER_DOWNLOAD,
    BUFFER_COPY,
    TEXTURE_UPLOAD,
    TEXTURE_DOWNLOAD,
    SHADER_DISPATCH,
    MESH_BUILD,
    ACCEL_BUILD,
    BINDLESS_UPDATE,
  };
  virtual ~Command() noexcept = default;
  [[nodiscard]] Tag tag() const noexcept { return _tag; }

protected:
  explicit Command(Tag tag) noexcept : _tag{tag} {}

private:
  Tag _tag;
};

/// Host memory -> buffer bytes [offset, offset + size).
class BufferUploadCommand final : public Command {
public:
  BufferUploadCommand(uint64_t handle, size_t offset, size_t size,
                      const void *data) noexcept
      : Command{Tag::BUFFER_UPLOAD}, _handle{handle}, _offset{offset},
        _size{size}, _data{data} {}
  [[nodiscard]] uint64_t handle() const noexcept { return _handle; }
  [[nodiscard]] size_t offset() const noexcept { return _offset; }
  [[nodiscard]] size_t size() const noexcept { return _size; }
  [[nodiscard]] const void *data() const noexcept { return _data; }

private:
  uint64_t _handle;
  size_t _offset, _size;
  const void *_data;
};

/// Buffer bytes [offset, offset + size) -> host memory.
class BufferDownloadCommand final : public Command {
public:
  BufferDownloadCommand(uint64_t handle, size_t offset, size_t size,
                        void *data) noexcept
      : Command{Tag::BUFFER_DOWNLOAD}, _handle{handle}, _offset{offset},
        _size{size}, _data{data} {}
  [[nodiscard]] uint64_t handle() const noexcept { return _handle; }
  [[nodiscard]] size_t offset() const noexcept { return _offset; }
  [[nodiscard]] size_t size() const noexcept { return _size; }
  [[nodiscard]] void *data() const noexcept { return _data; }

private:
  uint64_t _handle;
  size_t _offset, _size;
  void *_data;
};

class BufferCopyCommand final : public Command {
public:
  BufferCopyCommand(uint64_t src, uint64_t dst, size_t src_offset,
                    size_t dst_offset, size_t size) noexcept
      : Command{Tag::BUFFER_COPY}, _src{src}, _dst{dst},
        _src_offset{src_offset}, _dst_offset{dst_offset}, _size{size} {}
  [[nodiscard]] uint64_t src_handle() const noexcept { return _src; }
  [[nodiscard]] uint64_t dst_handle() const noexcept { return _dst; }
  [[nodiscard]] size_t src_offset() const noexcept { return _src_offset; }
  [[nodiscard]] size_t dst_offset() const noexcept { return _dst_offset; }
  [[nodiscard]] size_t size() const noexcept { return _size; }

private:
  uint64_t _src, _dst;
  size_t _src_offset, _dst_offset, _size;
};

/// Host texels (dense, x fastest, in the texture's storage) <-> a whole
/// image or volume. `size` is the bytes of host memory read or written (the
/// texture's size, checked by the backend; the scheduler orders host memory
/// by it).
class TextureUploadCommand final : public Command {
public:
  TextureUploadCommand(uint64_t handle, size_t size, const void *data) noexcept
      : Command{Tag::TEXTURE_UPLOAD}, _handle{handle}, _size{size}, _data{data} {}
  [[nodiscard]] uint64_t handle() const noexcept { return _handle; }
  [[nodiscard]] size_t size() const noexcept { return _size; }
  [[nodiscard]] const void *data() const noexcept { return _data; }

private:
  uint64_t _handle;
  size_t _size;
  const void *_data;
};

class TextureDownloadCommand final : public Command {
public:
  TextureDownloadCommand(uint64_t handle, size_t size, void *data) noexcept
      : Command{Tag::TEXTURE_DOWNLOAD}, _handle{handle}, _size{size}, _data{data} {}
  [[nodiscard]] uint64_t handle() const noexcept { return _handle; }
  [[nodiscard]] size_t size() const noexcept { return _size; }
  [[nodiscard]] void *data() const noexcept { return _data; }

private:
  uint64_t _handle;
  size_t _size;
  void *_data;
};

/// How a kernel uses a resource argument, from the IR's usage analysis
/// (the luisa-resource-usage pass): what the command scheduler orders
/// commands by. READ_WRITE when the backend does not know.
enum class ResourceUsage : uint8_t { NONE = 0, READ = 1, WRITE = 2, READ_WRITE = 3 };

/// A kernel dispatch with its encoded arguments, in the kernel's parameter
/// order: resources by handle (buffers as a byte range), values as bytes in
/// the memory layout of docs/ir.md.
class ShaderDispatchCommand final : public Command {
public:
  struct Argument {
    enum class Tag : uint8_t { BUFFER, TEXTURE, UNIFORM, ACCEL, BINDLESS };
    Tag tag;
    uint64_t handle = invalid_resource_handle;
    /// BUFFER: byte offset and size of the view, element stride.
    /// UNIFORM: offset and size in uniform_data().
    size_t offset = 0;
    size_t size = 0;
    size_t stride = 0;
    /// Bound to a resource the kernel captures, not passed by the caller.
    bool captured = false;
    /// Resources: how the kernel uses it.
    ResourceUsage usage = ResourceUsage::READ_WRITE;
  };

  ShaderDispatchCommand(uint64_t shader, std::string kernel_name) noexcept
      : Command{Tag::SHADER_DISPATCH}, _shader{shader},
        _kernel_name{std::move(kernel_name)} {}

  void encode_buffer(uint64_t handle, size_t offset, size_t size,
                     size_t stride, bool captured = false) {
    _arguments.push_back(
        {Argument::Tag::BUFFER, handle, offset, size, stride, captured});
  }
  void encode_texture(uint64_t handle, bool captured = false) {
    _arguments.push_back({Argument::Tag::TEXTURE, handle, 0, 0, 0, captured});
  }
  void encode_accel(uint64_t handle, bool captured = false) {
    _arguments.push_back({Argument::Tag::ACCEL, handle, 0, 0, 0, captured,
                          ResourceUsage::READ});
  }
  void encode_uniform(const void *data, size_t size, size_t alignment);
  void encode_bindless(uint64_t handle, bool captured = false) {
    _arguments.push_back({Argument::Tag::BINDLESS, handle, 0, 0, 0, captured,
                          ResourceUsage::READ});
  }
  /// Backends replace an accel or bindless argument by the buffer that
  /// holds its device form (a flattened hierarchy, a packed heap).
  void bind_storage(size_t index, uint64_t buffer, size_t size, size_t stride) noexcept {
    Argument &arg = _arguments[index];
    arg.tag = Argument::Tag::BUFFER;
    arg.handle = buffer;
    arg.offset = 0;
    arg.size = size;
    arg.stride = stride;
    arg.usage = ResourceUsage::READ;
  }
  /// Backends record the buffer ranges a kernel reads through the addresses
  /// in a bindless array, so that the scheduler orders it after their writes.
  struct IndirectRead {
    uint64_t handle;
    size_t offset, size;
  };
  void add_indirect_read(uint64_t handle, size_t offset, size_t size) {
    _indirect_reads.push_back({handle, offset, size});
  }
  [[nodiscard]] const std::vector<IndirectRead> &indirect_reads() const noexcept {
    return _indirect_reads;
  }
  /// Records how the kernel uses the resource of argument `index`.
  void set_usage(size_t index, ResourceUsage usage) noexcept {
    if (index < _arguments.size())
      _arguments[index].usage = usage;
  }
  void set_dispatch_size(std::array<uint32_t, 3> size) noexcept {
    _dispatch_size = size;
  }

  [[nodiscard]] uint64_t shader() const noexcept { return _shader; }
  [[nodiscard]] const std::string &kernel_name() const noexcept {
    return _kernel_name;
  }
  [[nodiscard]] const std::vector<Argument> &arguments() const noexcept {
    return _arguments;
  }
  [[nodiscard]] const std::byte *uniform_data() const noexcept {
    return _uniforms.data();
  }
  [[nodiscard]] std::array<uint32_t, 3> dispatch_size() const noexcept {
    return _dispatch_size;
  }

private:
  uint64_t _shader;
  std::string _kernel_name;
  std::vector<Argument> _arguments;
  std::vector<IndirectRead> _indirect_reads;
  std::vector<std::byte> _uniforms;
  std::array<uint32_t, 3> _dispatch_size{1, 1, 1};
};

/// How a mesh or accel build treats what was built before: PREFER_UPDATE
/// refits the existing hierarchy to the new vertex positions or instance
/// transforms when the topology (triangle count, instance count and meshes)
/// is unchanged and builds anew otherwise; FORCE_BUILD always builds anew.
enum class AccelBuildRequest : uint8_t { PREFER_UPDATE, FORCE_BUILD };

/// Builds a mesh's bottom-level hierarchy from a vertex buffer (a float3 at
/// the start of every `vertex_stride` bytes) and a triangle buffer (three
/// uint32 vertex indices per triangle). The build snapshots the geometry:
/// later writes to the buffers change nothing until the mesh is built again.
class MeshBuildCommand final : public Command {
public:
  MeshBuildCommand(uint64_t mesh, AccelBuildRequest request,
                   uint64_t vertex_buffer, size_t vertex_offset,
                   size_t vertex_size, size_t vertex_stride,
                   uint64_t triangle_buffer, size_t triangle_offset,
                   size_t triangle_size) noexcept
      : Command{Tag::MESH_BUILD}, _mesh{mesh}, _request{request},
        _vertex_buffer{vertex_buffer}, _vertex_offset{vertex_offset},
        _vertex_size{vertex_size}, _vertex_stride{vertex_stride},
        _triangle_buffer{triangle_buffer}, _triangle_offset{triangle_offset},
        _triangle_size{triangle_size} {}
  [[nodiscard]] uint64_t mesh() const noexcept { return _mesh; }
  [[nodiscard]] AccelBuildRequest request() const noexcept { return _request; }
  [[nodiscard]] uint64_t vertex_buffer() const noexcept { return _vertex_buffer; }
  [[nodiscard]] size_t vertex_offset() const noexcept { return _vertex_offset; }
  [[nodiscard]] size_t vertex_size() const noexcept { return _vertex_size; }
  [[nodiscard]] size_t vertex_stride() const noexcept { return _vertex_stride; }
  [[nodiscard]] uint64_t triangle_buffer() const noexcept { return _triangle_buffer; }
  [[nodiscard]] size_t triangle_offset() const noexcept { return _triangle_offset; }
  [[nodiscard]] size_t triangle_size() const noexcept { return _triangle_size; }

private:
  uint64_t _mesh;
  AccelBuildRequest _request;
  uint64_t _vertex_buffer;
  size_t _vertex_offset, _vertex_size, _vertex_stride;
  uint64_t _triangle_buffer;
  size_t _triangle_offset, _triangle_size;
};

/// What an accel instance holds: a mesh (named by AccelInstance::mesh), or
/// one of the analytic shapes of accel.h's AnalyticShape, defined in object
/// space (SPHERE: |p| = 1; DISK: x^2 + y^2 <= 1, z = 0; CYLINDER: x^2 + y^2
/// = 1, 0 <= z <= 1, open). Each analytic value is AnalyticShape's plus one.
/// Backends reject any other value at the accel build.
enum class AccelInstanceKind : uint32_t { MESH = 0, SPHERE = 1, DISK = 2, CYLINDER = 3 };

/// One instance of an accel: a mesh or an analytic shape placed by an
/// affine object-to-world transform (row-major 3x4), seen by rays whose
/// mask shares a bit with `mask`. Rays stop at the first hit of an opaque
/// instance in `intersect_any`; a non-opaque one (glass, foliage cards)
/// does not occlude there, so shadow rays pass it, while `intersect`
/// reports it like any other. `mesh` is ignored (and should stay invalid)
/// unless `kind` is MESH.
struct AccelInstance {
  uint64_t mesh = invalid_resource_handle;
  std::array<float, 12> transform{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  uint32_t mask = 0xffu;
  bool opaque = true;
  AccelInstanceKind kind = AccelInstanceKind::MESH;
};

/// Builds an accel's top-level hierarchy over its instances (a snapshot:
/// the meshes must have been built, and building a mesh again needs the
/// accels that use it built again; analytic instances need no build of
/// their own).
class AccelBuildCommand final : public Command {
public:
  AccelBuildCommand(uint64_t accel, AccelBuildRequest request,
                    std::vector<AccelInstance> instances) noexcept
      : Command{Tag::ACCEL_BUILD}, _accel{accel}, _request{request},
        _instances{std::move(instances)} {}
  [[nodiscard]] uint64_t accel() const noexcept { return _accel; }
  [[nodiscard]] AccelBuildRequest request() const noexcept { return _request; }
  [[nodiscard]] const std::vector<AccelInstance> &instances() const noexcept {
    return _instances;
  }

private:
  uint64_t _accel;
  AccelBuildRequest _request;
  std::vector<AccelInstance> _instances;
};

/// How a bindless texture slot is sampled: nearest texel or linear
/// interpolation (bilinear for images, trilinear for volumes), and what
/// coordinates outside [0, 1] address.
struct Sampler {
  enum class Filter : uint8_t { POINT, LINEAR };
  enum class Address : uint8_t { REPEAT, CLAMP, MIRROR, ZERO };
  Filter filter = Filter::POINT;
  Address address = Address::CLAMP;
  [[nodiscard]] static constexpr Sampler point(Address address = Address::CLAMP) noexcept {
    return {Filter::POINT, address};
  }
  [[nodiscard]] static constexpr Sampler linear(Address address = Address::CLAMP) noexcept {
    return {Filter::LINEAR, address};
  }
  [[nodiscard]] bool operator==(const Sampler &) const noexcept = default;
};

/// How a bindless texture slot holds its texture: `mip_levels` levels (1:
/// the texture alone; 0: down to one texel), the levels after the first
/// generated by averaging 2x2 (2x2x2 for volumes) texels of the level
/// before; `srgb` decodes 8-bit sRGB colour channels to linear first
/// (alpha stays linear), so that filtering and mips are linear.
struct TextureOptions {
  uint32_t mip_levels = 1;
  bool srgb = false;
  [[nodiscard]] bool operator==(const TextureOptions &) const noexcept = default;
};

/// One slot change of a bindless array.
struct BindlessModification {
  enum class Kind : uint8_t { REMOVE, BUFFER, IMAGE, VOLUME };
  size_t slot = 0;
  Kind kind = Kind::REMOVE;
  uint64_t handle = invalid_resource_handle;
  /// Buffers: the view's byte range.
  size_t offset_bytes = 0;
  size_t size_bytes = 0;
  /// Images and volumes: their texel type (integer texels are sampled as
  /// floats), the sampler, the size in texels and the options.
  enum class Texel : uint8_t { FLOAT, INT, UINT };
  Texel texel = Texel::FLOAT;
  Sampler sampler;
  uint32_t extent[3] = {0, 0, 0};
  TextureOptions options;
  /// The textures of levels 1, 2, ... when the application provides them
  /// (empty: they are generated).
  std::vector<uint64_t> levels;
};

class BindlessArrayUpdateCommand final : public Command {
public:
  BindlessArrayUpdateCommand(uint64_t handle, std::vector<BindlessModification> modifications) noexcept
      : Command{Tag::BINDLESS_UPDATE}, _handle{handle}, _modifications{std::move(modifications)} {}
  [[nodiscard]] uint64_t handle() const noexcept { return _handle; }
  [[nodiscard]] const std::vector<BindlessModification> &modifications() const noexcept {
    return _modifications;
  }

private:
  uint64_t _handle;
  std::vector<BindlessModification> _modifications;
};

/// An ordered batch of commands; its callbacks run on the host after every
/// command of the list has completed.
class CommandList {
public:
  CommandList() noexcept = default;
  CommandList(CommandList &&) noexcept = default;
  CommandList &operator=(CommandList &&) noexcept = default;

  CommandList &operator<<(std::unique_ptr<Command> command) {
    _commands.push_back(std::move(command));
    return *this;
  }
  CommandList &add_callback(std::function<void()> callback) {
    _callbacks.push_back(std::move(callback));
    return *this;
  }
  /// Hands the list over (`stream << list.commit()`), leaving it empty.
  [[nodiscard]] CommandList commit() noexcept { return std::move(*this); }

  [[nodiscard]] bool empty() const noexcept {
    return _commands.empty() && _callbacks.empty();
  }
  [[nodiscard]] std::vector<std::unique_ptr<Command>> &commands() noexcept {
    return _commands;
  }
  [[nodiscard]] std::vector<std::function<void()>> &callbacks() noexcept {
    return _callbacks;
  }

private:
  std::vector<std::unique_ptr<Command>> _commands;
  std::vector<std::function<void()>> _callbacks;
};

} // namespace luisa::compute
