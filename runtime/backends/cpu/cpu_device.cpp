//===- cpu_device.cpp - resources, streams and dispatches -----------------===//

#include "cpu_device.h"
#include "../common/messages.h"

#include "luisa/runtime/error.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <span>
#include <cstring>
#include <new>

namespace luisa::compute::cpu {

using backend::range_text;
using backend::size_text;
using backend::storage_matches;

using luisa::cpu::ArgumentInfo;
namespace abi = luisa::cpu;

namespace {

constexpr std::align_val_t kAllocationAlignment{64};

std::byte *allocate_zeroed(size_t bytes) {
  if (bytes == 0)
    return nullptr;
  auto *data = static_cast<std::byte *>(
      ::operator new(bytes, kAllocationAlignment, std::nothrow));
  if (!data)
    throw RuntimeError("out of memory allocating " + std::to_string(bytes) +
                       " bytes on the cpu device");
  std::memset(data, 0, bytes);
  return data;
}

void free_aligned(std::byte *data) {
  if (data)
    ::operator delete(data, kAllocationAlignment);
}

const char *kind_name(ArgumentInfo::Kind kind) {
  switch (kind) {
  case ArgumentInfo::Kind::Value:
    return "a value";
  case ArgumentInfo::Kind::Buffer:
    return "a buffer";
  case ArgumentInfo::Kind::Image:
    return "an image";
  case ArgumentInfo::Kind::Volume:
    return "a volume";
  case ArgumentInfo::Kind::Bindless:
    return "a bindless array";
  case ArgumentInfo::Kind::Accel:
    return "an acceleration structure";
  }
  return "an argument";
}

} // namespace

CpuBuffer::~CpuBuffer() { free_aligned(data); }

size_t CpuTexture::size_bytes() const noexcept {
  return size_t(size[0]) * size[1] * size[2] * pixel_storage_size(storage);
}

CpuTexture::~CpuTexture() { free_aligned(data); }

//===----------------------------------------------------------------------===//
// Dispatch state
//===----------------------------------------------------------------------===//

void DispatchState::report(std::string message) {
  if (errors.fetch_add(1) == 0) {
    std::lock_guard lock{mutex};
    first_error = "kernel " + shader->display_name + ": " + message;
  }
}

std::string DispatchState::describe_argument(const void *descriptor) const {
  auto offset = static_cast<const std::byte *>(descriptor) - arguments;
  for (size_t i = 0; i < shader->info.arguments.size(); ++i)
    if (int64_t(shader->info.arguments[i].offset) == offset)
      return "argument #" + std::to_string(i) + " (" +
             (i < captured.size() && captured[i] ? "a captured resource, " : "") +
             kind_name(shader->info.arguments[i].kind) + ")";
  return "a resource";
}

//===----------------------------------------------------------------------===//
// Streams
//===----------------------------------------------------------------------===//

CpuStream::CpuStream(const StreamOption &option)
    : _reorder{option.reorder}, _worker{[this] { run(); }} {}

CpuStream::~CpuStream() {
  {
    std::unique_lock lock{_mutex};
    _idle.wait(lock, [this] { return _queue.empty() && _running == 0; });
    _stop = true;
  }
  _work.notify_all();
  _worker.join();
}

void CpuStream::enqueue(std::vector<std::function<void()>> jobs) {
  {
    std::lock_guard lock{_mutex};
    for (auto &job : jobs)
      _queue.push_back(std::move(job));
  }
  _work.notify_one();
}

void CpuStream::synchronize() {
  std::unique_lock lock{_mutex};
  _idle.wait(lock, [this] { return _queue.empty() && _running == 0; });
  if (_error)
    std::rethrow_exception(std::exchange(_error, nullptr));
}

void CpuStream::run() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock lock{_mutex};
      _work.wait(lock, [this] { return _stop || !_queue.empty(); });
      if (_queue.empty())
        return;
      job = std::move(_queue.front());
      _queue.pop_front();
      ++_running;
    }
    std::exception_ptr error;
    try {
      job();
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard lock{_mutex};
      --_running;
      if (error && !_error)
        _error = error;
    }
    _idle.notify_all();
  }
}

//===----------------------------------------------------------------------===//
// Device
//===----------------------------------------------------------------------===//

BufferCreationInfo CpuDevice::create_buffer(size_t element_stride,
                                            size_t element_count) {
  auto buffer = std::make_shared<CpuBuffer>();
  buffer->size_bytes = backend::buffer_bytes(element_stride, element_count);
  buffer->element_stride = element_stride;
  buffer->data = allocate_zeroed(buffer->size_bytes);
  uint64_t handle = next_handle();
  BufferCreationInfo info{handle, buffer->data, element_stride,
                          buffer->size_bytes};
  _buffers.insert(handle, std::move(buffer));
  return info;
}

void CpuDevice::destroy_buffer(uint64_t handle) noexcept {
  _buffers.take(handle);
}

ResourceCreationInfo CpuDevice::create_texture(PixelStorage storage,
                                               uint32_t dimension,
                                               uint32_t width, uint32_t height,
                                               uint32_t depth) {
  backend::check_texture_request(dimension, width, height, depth);
  auto texture = std::make_shared<CpuTexture>();
  texture->storage = storage;
  texture->dimension = dimension;
  texture->size[0] = width;
  texture->size[1] = height;
  texture->size[2] = depth;
  texture->data = allocate_zeroed(texture->size_bytes());
  uint64_t handle = next_handle();
  ResourceCreationInfo info{handle, texture->data};
  _textures.insert(handle, std::move(texture));
  return info;
}

void CpuDevice::destroy_texture(uint64_t handle) noexcept {
  _textures.take(handle);
}

ResourceCreationInfo CpuDevice::create_stream(const StreamOption &option) {
  auto stream = std::make_shared<CpuStream>(option);
  uint64_t handle = next_handle();
  _streams.insert(handle, std::move(stream));
  return {handle, nullptr};
}

void CpuDevice::destroy_stream(uint64_t handle) noexcept {
  // Joined here, outside the table's lock: the worker may still finish its
  // queue.
  _streams.take(handle).reset();
}

void CpuDevice::destroy_shader(uint64_t handle) noexcept {
  _shaders.take(handle);
}

namespace {

/// Runs independent jobs in parallel; each runs even when another fails, and
/// the first failure is rethrown after all have finished.
void run_concurrently(std::vector<std::function<void()>> &jobs) {
  std::mutex mutex;
  std::exception_ptr first_error;
  tbb::parallel_for(size_t{0}, jobs.size(), [&](size_t i) {
    try {
      jobs[i]();
    } catch (...) {
      std::lock_guard lock{mutex};
      if (!first_error)
        first_error = std::current_exception();
    }
  });
  if (first_error)
    std::rethrow_exception(first_error);
}

} // namespace

void CpuDevice::dispatch(uint64_t stream_handle, CommandList &&list) {
  if (_bindless->active())
    _bindless->rewrite(list);
  std::shared_ptr<CpuStream> stream = _streams.find(stream_handle);
  if (!stream)
    throw RuntimeError("dispatch to a stream that was destroyed");
  std::vector<std::function<void()>> commands;
  commands.reserve(list.commands().size());
  CommandScheduler scheduler{stream->reorder()};
  for (auto &command : list.commands()) {
    commands.push_back(prepare(*command));
    scheduler.add(*command);
  }
  CommandSchedule schedule = scheduler.finish();
  _scheduled_commands += schedule.command_count();
  _scheduled_layers += schedule.layer_count();
  std::vector<std::function<void()>> jobs;
  jobs.reserve(schedule.layer_count() + list.callbacks().size());
  for (size_t l = 0; l < schedule.layer_count(); ++l) {
    std::span<const uint32_t> layer = schedule.layer(l);
    if (layer.size() == 1) {
      jobs.push_back(std::move(commands[layer[0]]));
      continue;
    }
    std::vector<std::function<void()>> group;
    group.reserve(layer.size());
    for (uint32_t index : layer)
      group.push_back(std::move(commands[index]));
    jobs.push_back([group = std::move(group)]() mutable { run_concurrently(group); });
  }
  for (auto &callback : list.callbacks())
    jobs.push_back(std::move(callback));
  stream->enqueue(std::move(jobs));
}

//===----------------------------------------------------------------------===//
// Events
//===----------------------------------------------------------------------===//

void CpuEvent::signal(uint64_t target) {
  {
    std::lock_guard lock{mutex};
    value = std::max(value, target);
  }
  reached.notify_all();
}

void CpuEvent::wait(uint64_t target) {
  std::unique_lock lock{mutex};
  reached.wait(lock, [&] { return value >= target; });
}

ResourceCreationInfo CpuDevice::create_event() {
  uint64_t handle = next_handle();
  _events.insert(handle, std::make_shared<CpuEvent>());
  return {handle, nullptr};
}

void CpuDevice::destroy_event(uint64_t handle) noexcept {
  _events.take(handle);
}

void CpuDevice::signal_event(uint64_t event_handle, uint64_t stream_handle,
                             uint64_t value) {
  std::shared_ptr<CpuStream> stream = _streams.find(stream_handle);
  std::shared_ptr<CpuEvent> event = _events.find(event_handle);
  if (!stream || !event)
    throw RuntimeError(std::string("signalling ") +
                       (event ? "on a stream" : "an event") + " that was destroyed");
  stream->enqueue({[event, value] { event->signal(value); }});
}

void CpuDevice::wait_event(uint64_t event_handle, uint64_t stream_handle,
                           uint64_t value) {
  std::shared_ptr<CpuStream> stream = _streams.find(stream_handle);
  std::shared_ptr<CpuEvent> event = _events.find(event_handle);
  if (!stream || !event)
    throw RuntimeError(std::string("waiting for ") +
                       (event ? "an event on a stream" : "an event") +
                       " that was destroyed");
  // The stream's worker blocks: what the stream queues after waits with it.
  stream->enqueue({[event, value] { event->wait(value); }});
}

void CpuDevice::synchronize_event(uint64_t event_handle, uint64_t value) {
  std::shared_ptr<CpuEvent> event = _events.find(event_handle);
  if (!event)
    throw RuntimeError("synchronizing an event that was destroyed");
  event->wait(value);
}

bool CpuDevice::is_event_completed(uint64_t event_handle, uint64_t value) {
  std::shared_ptr<CpuEvent> event = _events.find(event_handle);
  if (!event)
    throw RuntimeError("querying an event that was destroyed");
  std::lock_guard lock{event->mutex};
  return event->value >= value;
}

void CpuDevice::synchronize_stream(uint64_t stream_handle) {
  std::shared_ptr<CpuStream> stream = _streams.find(stream_handle);
  if (!stream)
    throw RuntimeError("synchronizing a stream that was destroyed");
  stream->synchronize();
}

std::function<void()> CpuDevice::prepare(Command &command) {
  auto buffer_or_throw = [&](uint64_t handle, const char *what) {
    return backend::find_or_throw(_buffers, handle, what, "buffer");
  };
  auto check_range = [](const CpuBuffer &buffer, size_t offset, size_t size, const char *what) {
    backend::check_copy_range(buffer.size_bytes, offset, size, what);
  };
  auto check_texture_bytes = [](const CpuTexture &texture, size_t size, const char *what) {
    backend::check_texture_bytes(texture.size_bytes(), size, what);
  };
  auto texture_or_throw = [&](uint64_t handle, const char *what) {
    return backend::find_or_throw(_textures, handle, what, "image");
  };

  switch (command.tag()) {
  case Command::Tag::BUFFER_UPLOAD: {
    auto &c = static_cast<BufferUploadCommand &>(command);
    auto buffer = buffer_or_throw(c.handle(), "buffer upload");
    check_range(*buffer, c.offset(), c.size(), "buffer upload");
    if (c.size() && !c.data())
      throw RuntimeError("buffer upload from a null host pointer");
    return [buffer, offset = c.offset(), size = c.size(), data = c.data()] {
      if (size)
        std::memcpy(buffer->data + offset, data, size);
    };
  }
  case Command::Tag::BUFFER_DOWNLOAD: {
    auto &c = static_cast<BufferDownloadCommand &>(command);
    auto buffer = buffer_or_throw(c.handle(), "buffer download");
    check_range(*buffer, c.offset(), c.size(), "buffer download");
    if (c.size() && !c.data())
      throw RuntimeError("buffer download to a null host pointer");
    return [buffer, offset = c.offset(), size = c.size(), data = c.data()] {
      if (size)
        std::memcpy(data, buffer->data + offset, size);
    };
  }
  case Command::Tag::BUFFER_COPY: {
    auto &c = static_cast<BufferCopyCommand &>(command);
    auto src = buffer_or_throw(c.src_handle(), "buffer copy (source)");
    auto dst = buffer_or_throw(c.dst_handle(), "buffer copy (destination)");
    check_range(*src, c.src_offset(), c.size(), "buffer copy (source)");
    check_range(*dst, c.dst_offset(), c.size(), "buffer copy (destination)");
    return [src, dst, so = c.src_offset(), dso = c.dst_offset(),
            size = c.size()] {
      if (size)
        std::memmove(dst->data + dso, src->data + so, size);
    };
  }
  case Command::Tag::TEXTURE_UPLOAD: {
    auto &c = static_cast<TextureUploadCommand &>(command);
    auto texture = texture_or_throw(c.handle(), "image upload");
    if (!c.data())
      throw RuntimeError("image upload from a null host pointer");
    check_texture_bytes(*texture, c.size(), "image upload");
    return [texture, data = c.data()] {
      std::memcpy(texture->data, data, texture->size_bytes());
    };
  }
  case Command::Tag::TEXTURE_DOWNLOAD: {
    auto &c = static_cast<TextureDownloadCommand &>(command);
    auto texture = texture_or_throw(c.handle(), "image download");
    if (!c.data())
      throw RuntimeError("image download to a null host pointer");
    check_texture_bytes(*texture, c.size(), "image download");
    return [texture, data = c.data()] {
      std::memcpy(data, texture->data, texture->size_bytes());
    };
  }
  case Command::Tag::SHADER_DISPATCH:
    return prepare_dispatch(static_cast<ShaderDispatchCommand &>(command));
  case Command::Tag::MESH_BUILD:
    return prepare_mesh_build(static_cast<const MeshBuildCommand &>(command));
  case Command::Tag::ACCEL_BUILD:
    return prepare_accel_build(static_cast<const AccelBuildCommand &>(command));
  case Command::Tag::BINDLESS_UPDATE:
    // BindlessHeaps::rewrite takes them out of every list.
    throw RuntimeError("a bindless array update reached the device queue");
  }
  throw RuntimeError("unknown command");
}

namespace {

/// The argument buffer of one dispatch, aligned for every descriptor.
struct ArgumentBuffer {
  explicit ArgumentBuffer(size_t size)
      : data{static_cast<std::byte *>(::operator new(
            std::max<size_t>(size, 16), std::align_val_t{16}))} {
    std::memset(data, 0, std::max<size_t>(size, 16));
  }
  ~ArgumentBuffer() { ::operator delete(data, std::align_val_t{16}); }
  ArgumentBuffer(const ArgumentBuffer &) = delete;
  ArgumentBuffer &operator=(const ArgumentBuffer &) = delete;
  std::byte *data;
};

} // namespace

std::function<void()>
CpuDevice::prepare_dispatch(ShaderDispatchCommand &command) {
  std::shared_ptr<CpuShader> shader = _shaders.find(command.shader());
  if (!shader)
    throw RuntimeError("kernel @" + command.kernel_name() +
                       ": the shader was destroyed");
  const luisa::cpu::KernelInfo &info = shader->info;
  const auto &arguments = command.arguments();
  auto fail = [&](size_t index, const std::string &message) -> RuntimeError {
    bool captured = index < arguments.size() && arguments[index].captured;
    return RuntimeError("kernel " + shader->display_name + ": argument #" +
                        std::to_string(index) +
                        (captured ? " (a captured resource) " : " ") + message);
  };
  if (arguments.size() != info.arguments.size())
    throw RuntimeError("kernel " + shader->display_name + " takes " +
                       std::to_string(info.arguments.size()) +
                       " arguments, the dispatch passes " +
                       std::to_string(arguments.size()));

  auto buffer = std::make_shared<ArgumentBuffer>(info.argumentBufferSize);
  std::vector<std::shared_ptr<void>> keep_alive;
  struct AccelArgument {
    size_t index;
    uint64_t offset;
    std::shared_ptr<CpuAccel> accel;
  };
  std::vector<AccelArgument> accels;
  for (size_t i = 0; i < arguments.size(); ++i) {
    const ShaderDispatchCommand::Argument &arg = arguments[i];
    const ArgumentInfo &expected = info.arguments[i];
    std::byte *slot = buffer->data + expected.offset;
    switch (expected.kind) {
    case ArgumentInfo::Kind::Value: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::UNIFORM)
        throw fail(i, "must be a value");
      if (arg.size != expected.size)
        throw fail(i, "has " + std::to_string(arg.size) +
                          " bytes, the kernel expects " +
                          std::to_string(expected.size));
      std::memcpy(slot, command.uniform_data() + arg.offset, arg.size);
      break;
    }
    case ArgumentInfo::Kind::Buffer: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::BUFFER)
        throw fail(i, "must be a buffer");
      std::shared_ptr<CpuBuffer> b = _buffers.find(arg.handle);
      auto failure = [&](const std::string &m) { return fail(i, m); };
      backend::check_buffer_view(arg, b ? &b->size_bytes : nullptr, expected.elementStride,
                                 failure);
      backend::check_whole_elements(arg, failure);
      abi::BufferDescriptor descriptor{b->data + arg.offset, arg.size / arg.stride};
      std::memcpy(slot, &descriptor, sizeof(descriptor));
      keep_alive.push_back(std::move(b));
      break;
    }
    case ArgumentInfo::Kind::Image:
    case ArgumentInfo::Kind::Volume: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::TEXTURE)
        throw fail(i, std::string("must be ") + kind_name(expected.kind));
      std::shared_ptr<CpuTexture> t = _textures.find(arg.handle);
      if (!t)
        throw fail(i, "is an image that was destroyed");
      uint32_t dimension = expected.kind == ArgumentInfo::Kind::Image ? 2 : 3;
      if (t->dimension != dimension)
        throw fail(i, std::string("must be ") + kind_name(expected.kind));
      if (!storage_matches(t->storage, expected.pixelKind))
        throw fail(i, "has a pixel storage the kernel's texel type cannot use");
      abi::ImageDescriptor descriptor{};
      descriptor.data = t->data;
      std::copy(std::begin(t->size), std::end(t->size), descriptor.size);
      descriptor.storage = static_cast<abi::PixelStorage>(t->storage);
      descriptor.kind = static_cast<abi::PixelKind>(expected.pixelKind);
      std::memcpy(slot, &descriptor, sizeof(descriptor));
      keep_alive.push_back(std::move(t));
      break;
    }
    case ArgumentInfo::Kind::Accel: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::ACCEL)
        throw fail(i, "must be an accel");
      std::shared_ptr<CpuAccel> accel = _accels.find(arg.handle);
      if (!accel)
        throw fail(i, "is an accel that was destroyed");
      // Filled when the dispatch runs: a build earlier in the list may
      // replace the scene.
      accels.push_back({i, expected.offset, accel});
      keep_alive.push_back(std::move(accel));
      break;
    }
    default:
      throw fail(i, std::string("is ") + kind_name(expected.kind) +
                        ", which the cpu backend does not support yet");
    }
  }

  std::array<uint32_t, 3> size = command.dispatch_size();
  abi::LaunchConfig launch{};
  uint64_t blocks = 1;
  for (int d = 0; d < 3; ++d) {
    launch.dispatch_size[d] = size[d];
    launch.block_size[d] = info.blockSize[d];
    launch.grid_size[d] = (size[d] + info.blockSize[d] - 1) / info.blockSize[d];
    blocks *= launch.grid_size[d];
  }
  if (blocks > UINT32_MAX)
    throw RuntimeError("kernel " + shader->display_name + ": a dispatch of " +
                       std::to_string(blocks) + " blocks is too large");

  std::vector<bool> captured;
  for (const ShaderDispatchCommand::Argument &arg : arguments)
    captured.push_back(arg.captured);
  return [shader, buffer, keep_alive = std::move(keep_alive), launch, blocks,
          captured = std::move(captured), accels = std::move(accels)]() mutable {
    for (const AccelArgument &arg : accels) {
      if (!arg.accel->scene)
        throw RuntimeError("kernel " + shader->display_name + ": argument #" +
                           std::to_string(arg.index) + " is an accel that was never built");
      abi::AccelDescriptor descriptor = arg.accel->descriptor();
      std::memcpy(buffer->data + arg.offset, &descriptor, sizeof(descriptor));
    }
    DispatchState state;
    state.shader = shader.get();
    state.arguments = buffer->data;
    state.captured = captured;
    launch.dispatch = &state;
    const void *arguments = buffer->data;
    auto range = tbb::blocked_range<uint32_t>(0, uint32_t(blocks));
    if (shader->thread_entry) {
      tbb::parallel_for(range, [&](const tbb::blocked_range<uint32_t> &r) {
        run_blocks_with_barriers(*shader, arguments, launch, r.begin(),
                                 r.end());
      });
    } else {
      tbb::parallel_for(range, [&](const tbb::blocked_range<uint32_t> &r) {
        shader->block_entry(arguments, &launch, r.begin(), r.end());
      });
    }
    if (uint64_t errors = state.errors.load()) {
      std::string message = state.first_error;
      if (errors > 1)
        message += " (and " + std::to_string(errors - 1) + " more)";
      throw RuntimeError(message);
    }
  };
}

std::shared_ptr<DeviceInterface> create_device(const Context &) {
  return std::make_shared<CpuDevice>();
}

} // namespace luisa::compute::cpu
