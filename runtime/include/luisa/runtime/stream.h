//===- stream.h - ordered command submission --------------------*- C++ -*-===//
//
//   stream << buffer.copy_from(host) << shader(buffer).dispatch(n)
//          << [&] { std::puts("done"); } << synchronize();
//
// Commands written in one expression form one command list, dispatched at
// the end of the expression (or at a callback, an event or synchronize()).
// Command lists of a stream run in order; the commands of one list run in
// dependency layers (rhi/command_scheduler.h): independent commands
// concurrently, dependent ones in order. Streams run concurrently; events
// (event.h) order them. Errors a running command raises are rethrown by the
// stream's next synchronize().
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/event.h"
#include "luisa/runtime/resource.h"

#include <exception>
#include <functional>
#include <memory>

namespace luisa::compute {

struct SynchronizeToken {};
[[nodiscard]] constexpr SynchronizeToken synchronize() noexcept { return {}; }

class Stream final : public Resource {
public:
  /// Collects the commands of one `<<` expression.
  class Delegate {
  public:
    explicit Delegate(Stream *stream) noexcept : _stream{stream} {}
    Delegate(Delegate &&other) noexcept
        : _stream{std::exchange(other._stream, nullptr)},
          _list{std::move(other._list)} {}
    Delegate(const Delegate &) = delete;
    Delegate &operator=(const Delegate &) = delete;
    Delegate &operator=(Delegate &&) = delete;
    // Dispatches what is left; a rejected command throws from here unless
    // another exception is already in flight.
    ~Delegate() noexcept(false) {
      if (_stream && !_list.empty()) {
        if (std::uncaught_exceptions() > 0) {
          try {
            commit();
          } catch (...) {
          }
        } else {
          commit();
        }
      }
    }

    Delegate &&operator<<(std::unique_ptr<Command> command) && {
      _list << std::move(command);
      return std::move(*this);
    }
    /// A host callback: runs after the commands before it have completed.
    Delegate &&operator<<(std::function<void()> callback) && {
      _list.add_callback(std::move(callback));
      commit();
      return std::move(*this);
    }
    Delegate &&operator<<(Event::Signal signal) && {
      commit();
      _stream->signal(*signal.event);
      return std::move(*this);
    }
    Delegate &&operator<<(Event::Wait wait) && {
      commit();
      _stream->wait(*wait.event);
      return std::move(*this);
    }
    Stream &operator<<(SynchronizeToken) && {
      commit();
      _stream->synchronize();
      return *std::exchange(_stream, nullptr);
    }

  private:
    void commit() {
      CommandList list = std::move(_list);
      _list = CommandList{};
      _stream->dispatch(std::move(list));
    }

    Stream *_stream;
    CommandList _list;
  };

  Stream() noexcept = default;
  Stream(std::shared_ptr<DeviceInterface> device, uint64_t handle) noexcept
      : Resource{std::move(device), Tag::STREAM, handle} {}

  Delegate operator<<(std::unique_ptr<Command> command) {
    return std::move(Delegate{this} << std::move(command));
  }
  Delegate operator<<(std::function<void()> callback) {
    return std::move(Delegate{this} << std::move(callback));
  }
  Stream &operator<<(Event::Signal signal) {
    this->signal(*signal.event);
    return *this;
  }
  Stream &operator<<(Event::Wait wait) {
    this->wait(*wait.event);
    return *this;
  }
  Stream &operator<<(CommandList &&list) {
    dispatch(std::move(list));
    return *this;
  }
  Stream &operator<<(SynchronizeToken) {
    synchronize();
    return *this;
  }

  /// Queues a command list; throws RuntimeError if a command is invalid.
  void dispatch(CommandList &&list);
  /// Waits for the queued commands; rethrows the first error they raised.
  void synchronize();
  /// Queues a signal of the event (see event.h).
  void signal(const Event &event);
  /// Queues a wait for the event's latest signal.
  void wait(const Event &event);
};

} // namespace luisa::compute
