//===- shader.cpp - dispatch checks on the host --------------------------===//

#include "luisa/runtime/shader.h"

namespace luisa::compute::detail {

void throw_invalid_argument(const std::string &kernel, size_t index,
                            const char *what) {
  throw RuntimeError("kernel @" + kernel + ": argument #" +
                     std::to_string(index) + " is " + what);
}

void encode_captures(ShaderDispatchCommand &command,
                     const std::vector<CapturedResource> &captures) {
  for (const CapturedResource &capture : captures) {
    if (capture.tag == CapturedResource::Tag::BUFFER)
      command.encode_buffer(capture.handle, capture.offset_bytes,
                            capture.size_bytes, capture.stride, true);
    else if (capture.tag == CapturedResource::Tag::ACCEL)
      command.encode_accel(capture.handle, true);
    else if (capture.tag == CapturedResource::Tag::BINDLESS)
      command.encode_bindless(capture.handle, true);
    else
      command.encode_texture(capture.handle, true);
  }
}

void check_dispatch_size(const std::string &kernel,
                         std::array<uint32_t, 3> size) {
  if (size[0] == 0 || size[1] == 0 || size[2] == 0)
    throw RuntimeError("kernel @" + kernel + ": dispatch size (" +
                       std::to_string(size[0]) + ", " + std::to_string(size[1]) +
                       ", " + std::to_string(size[2]) +
                       ") has no threads");
}

} // namespace luisa::compute::detail
