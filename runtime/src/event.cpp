//===- event.cpp - events ---------------------------------------------------===//

#include "luisa/runtime/event.h"

#include "luisa/runtime/error.h"

namespace luisa::compute {

void Event::check_valid() const {
  if (!valid())
    throw RuntimeError("using an event that was moved from or never created");
}

void Event::signal_on(uint64_t stream) const {
  check_valid();
  std::lock_guard lock{_state->mutex};
  device()->signal_event(handle(), stream, _state->last_signal + 1);
  ++_state->last_signal;
}

void Event::wait_on(uint64_t stream) const {
  check_valid();
  std::lock_guard lock{_state->mutex};
  if (_state->last_signal != 0)
    device()->wait_event(handle(), stream, _state->last_signal);
}

void Event::synchronize() const {
  check_valid();
  uint64_t value;
  {
    std::lock_guard lock{_state->mutex};
    value = _state->last_signal;
  }
  if (value != 0)
    device()->synchronize_event(handle(), value);
}

bool Event::is_completed() const {
  check_valid();
  uint64_t value;
  {
    std::lock_guard lock{_state->mutex};
    value = _state->last_signal;
  }
  return value == 0 || device()->is_event_completed(handle(), value);
}

} // namespace luisa::compute
