//===- stream.cpp - streams ------------------------------------------------===//

#include "luisa/runtime/stream.h"

#include "luisa/runtime/error.h"

namespace luisa::compute {

void Stream::dispatch(CommandList &&list) {
  if (!valid())
    throw RuntimeError("using a stream that was moved from or never created");
  if (!list.empty())
    device()->dispatch(handle(), std::move(list));
}

void Stream::synchronize() {
  if (!valid())
    throw RuntimeError("using a stream that was moved from or never created");
  device()->synchronize_stream(handle());
}

void Stream::signal(const Event &event) {
  if (!valid())
    throw RuntimeError("using a stream that was moved from or never created");
  if (event.device() != device())
    throw RuntimeError("signalling an event of another device");
  event.signal_on(handle());
}

void Stream::wait(const Event &event) {
  if (!valid())
    throw RuntimeError("using a stream that was moved from or never created");
  if (event.device() != device())
    throw RuntimeError("waiting for an event of another device");
  event.wait_on(handle());
}

} // namespace luisa::compute
