//===- command.cpp - command encoding ----------------------------------------===//

#include "luisa/runtime/rhi/command.h"

#include <cstring>

namespace luisa::compute {

void ShaderDispatchCommand::encode_uniform(const void *data, size_t size,
                                           size_t alignment) {
  size_t offset = (_uniforms.size() + alignment - 1) / alignment * alignment;
  _uniforms.resize(offset + size);
  std::memcpy(_uniforms.data() + offset, data, size);
  _arguments.push_back({Argument::Tag::UNIFORM, invalid_resource_handle,
                        offset, size, 0});
}

} // namespace luisa::compute
