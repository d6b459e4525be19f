//===- event.h - ordering streams -------------------------------*- C++ -*-===//
//
//   Event event = device.create_event();
//   upload_stream << buffer.copy_from(host) << event.signal();
//   compute_stream << event.wait() << shader(buffer).dispatch(n);
//   event.synchronize(); // the host waits for the upload
//
// Streams of a device run concurrently; an event orders them. `wait()` on a
// stream holds back what that stream queues after it until the latest
// `signal()` queued before it (on any stream) has happened; a signal happens
// once everything its stream queued before it has completed, callbacks
// included. Waiting for an event that was never signalled does not wait.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/resource.h"

#include <memory>
#include <mutex>

namespace luisa::compute {

class Stream;

class Event final : public Resource {
public:
  struct Signal {
    const Event *event;
  };
  struct Wait {
    const Event *event;
  };

  Event() noexcept = default;
  Event(std::shared_ptr<DeviceInterface> device, uint64_t handle)
      : Resource{std::move(device), Tag::EVENT, handle},
        _state{std::make_unique<State>()} {}

  /// `stream << event.signal()`.
  [[nodiscard]] Signal signal() const noexcept { return {this}; }
  /// `stream << event.wait()`.
  [[nodiscard]] Wait wait() const noexcept { return {this}; }
  /// Blocks the host until every signal queued so far has happened.
  void synchronize() const;
  /// Whether every signal queued so far has happened.
  [[nodiscard]] bool is_completed() const;

private:
  friend class Stream;
  /// The timeline value of the latest signal; the mutex keeps a signal's
  /// value and its queueing together, so that a wait always refers to a
  /// signal the device has seen.
  struct State {
    std::mutex mutex;
    uint64_t last_signal = 0;
  };
  void signal_on(uint64_t stream) const;
  void wait_on(uint64_t stream) const;
  void check_valid() const;

  std::unique_ptr<State> _state;
};

} // namespace luisa::compute
