//===- opencl_device.cpp - devices, resources, streams and dispatches -----===//

#include "opencl_device.h"
#include "../common/messages.h"

#include "../common/bounds_record.h"

#include "luisa/codegen/opencl/ABI.h"
#include "luisa/runtime/context.h"
#include "luisa/runtime/error.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <utility>

namespace luisa::compute::opencl {

using backend::range_text;
using backend::size_text;
using backend::storage_matches;

//===----------------------------------------------------------------------===//
// Errors
//===----------------------------------------------------------------------===//

std::string error_name(cl_int code) {
  switch (code) {
  case 0: return "CL_SUCCESS";
  case -1: return "CL_DEVICE_NOT_FOUND";
  case -2: return "CL_DEVICE_NOT_AVAILABLE";
  case -3: return "CL_COMPILER_NOT_AVAILABLE";
  case -4: return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
  case -5: return "CL_OUT_OF_RESOURCES";
  case -6: return "CL_OUT_OF_HOST_MEMORY";
  case -7: return "CL_PROFILING_INFO_NOT_AVAILABLE";
  case -8: return "CL_MEM_COPY_OVERLAP";
  case -9: return "CL_IMAGE_FORMAT_MISMATCH";
  case -10: return "CL_IMAGE_FORMAT_NOT_SUPPORTED";
  case -11: return "CL_BUILD_PROGRAM_FAILURE";
  case -12: return "CL_MAP_FAILURE";
  case -13: return "CL_MISALIGNED_SUB_BUFFER_OFFSET";
  case -14: return "CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST";
  case -15: return "CL_COMPILE_PROGRAM_FAILURE";
  case -16: return "CL_LINKER_NOT_AVAILABLE";
  case -17: return "CL_LINK_PROGRAM_FAILURE";
  case -18: return "CL_DEVICE_PARTITION_FAILED";
  case -19: return "CL_KERNEL_ARG_INFO_NOT_AVAILABLE";
  case -30: return "CL_INVALID_VALUE";
  case -31: return "CL_INVALID_DEVICE_TYPE";
  case -32: return "CL_INVALID_PLATFORM";
  case -33: return "CL_INVALID_DEVICE";
  case -34: return "CL_INVALID_CONTEXT";
  case -35: return "CL_INVALID_QUEUE_PROPERTIES";
  case -36: return "CL_INVALID_COMMAND_QUEUE";
  case -37: return "CL_INVALID_HOST_PTR";
  case -38: return "CL_INVALID_MEM_OBJECT";
  case -39: return "CL_INVALID_IMAGE_FORMAT_DESCRIPTOR";
  case -40: return "CL_INVALID_IMAGE_SIZE";
  case -41: return "CL_INVALID_SAMPLER";
  case -42: return "CL_INVALID_BINARY";
  case -43: return "CL_INVALID_BUILD_OPTIONS";
  case -44: return "CL_INVALID_PROGRAM";
  case -45: return "CL_INVALID_PROGRAM_EXECUTABLE";
  case -46: return "CL_INVALID_KERNEL_NAME";
  case -47: return "CL_INVALID_KERNEL_DEFINITION";
  case -48: return "CL_INVALID_KERNEL";
  case -49: return "CL_INVALID_ARG_INDEX";
  case -50: return "CL_INVALID_ARG_VALUE";
  case -51: return "CL_INVALID_ARG_SIZE";
  case -52: return "CL_INVALID_KERNEL_ARGS";
  case -53: return "CL_INVALID_WORK_DIMENSION";
  case -54: return "CL_INVALID_WORK_GROUP_SIZE";
  case -55: return "CL_INVALID_WORK_ITEM_SIZE";
  case -56: return "CL_INVALID_GLOBAL_OFFSET";
  case -57: return "CL_INVALID_EVENT_WAIT_LIST";
  case -58: return "CL_INVALID_EVENT";
  case -59: return "CL_INVALID_OPERATION";
  case -60: return "CL_INVALID_GL_OBJECT";
  case -61: return "CL_INVALID_BUFFER_SIZE";
  case -62: return "CL_INVALID_MIP_LEVEL";
  case -63: return "CL_INVALID_GLOBAL_WORK_SIZE";
  case -64: return "CL_INVALID_PROPERTY";
  case -65: return "CL_INVALID_IMAGE_DESCRIPTOR";
  case -66: return "CL_INVALID_COMPILER_OPTIONS";
  case -67: return "CL_INVALID_LINKER_OPTIONS";
  case -68: return "CL_INVALID_DEVICE_PARTITION_COUNT";
  case -69: return "CL_INVALID_PIPE_SIZE";
  case -70: return "CL_INVALID_DEVICE_QUEUE";
  case -71: return "CL_INVALID_SPEC_ID";
  case -72: return "CL_MAX_SIZE_RESTRICTION_EXCEEDED";
  case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
  case -1121: return "CL_CONTEXT_TERMINATED_KHR";
  default: return "OpenCL error " + std::to_string(code);
  }
}

void check(cl_int code, const char *call, const std::string &what) {
  if (code == CL_SUCCESS)
    return;
  std::string message = what.empty() ? "" : what + ": ";
  message += std::string(call) + " failed with " + error_name(code) + " (" +
             std::to_string(code) + ")";
  throw RuntimeError(message);
}

namespace {

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\0' || std::isspace((unsigned char)s.back())))
    s.pop_back();
  size_t start = 0;
  while (start < s.size() && std::isspace((unsigned char)s[start]))
    ++start;
  return s.substr(start);
}

std::string platform_string(cl_platform_id platform, cl_platform_info param) {
  size_t size = 0;
  if (clGetPlatformInfo(platform, param, 0, nullptr, &size) != CL_SUCCESS)
    return "?";
  std::string value(size, '\0');
  clGetPlatformInfo(platform, param, size, value.data(), nullptr);
  return trimmed(value);
}

std::string device_string(cl_device_id device, cl_device_info param) {
  size_t size = 0;
  if (clGetDeviceInfo(device, param, 0, nullptr, &size) != CL_SUCCESS)
    return "?";
  std::string value(size, '\0');
  clGetDeviceInfo(device, param, size, value.data(), nullptr);
  return trimmed(value);
}

template <typename T>
T device_value(cl_device_id device, cl_device_info param) {
  T value{};
  clGetDeviceInfo(device, param, sizeof(T), &value, nullptr);
  return value;
}

std::string lowercase(std::string s) {
  for (char &c : s)
    c = char(std::tolower((unsigned char)c));
  return s;
}

std::string device_list(const std::vector<DeviceEntry> &devices) {
  std::string list;
  for (size_t i = 0; i < devices.size(); ++i)
    list += "\n  #" + std::to_string(i) + ": " + devices[i].name +
            ((devices[i].type & CL_DEVICE_TYPE_GPU) ? " (GPU)" : "");
  return list;
}

const char *kind_name(OclArgument::Kind kind) {
  switch (kind) {
  case OclArgument::Kind::Value:
    return "a value";
  case OclArgument::Kind::Buffer:
    return "a buffer";
  case OclArgument::Kind::Image:
    return "an image";
  case OclArgument::Kind::Volume:
    return "a volume";
  }
  return "an argument";
}

} // namespace

void configure_pocl_cache() {
  const char *pocl = std::getenv("POCL_CACHE_DIR");
  if (pocl && *pocl)
    return;
  const char *luisa = std::getenv("LUISA_CACHE_DIR");
  if (luisa && *luisa)
    setenv("POCL_CACHE_DIR", (std::string(luisa) + "/pocl").c_str(), 1);
}

//===----------------------------------------------------------------------===//
// Device selection
//===----------------------------------------------------------------------===//

std::vector<DeviceEntry> enumerate_devices() {
  std::vector<DeviceEntry> entries;
  cl_uint platform_count = 0;
  cl_int status = clGetPlatformIDs(0, nullptr, &platform_count);
  if (status == -1001 /* CL_PLATFORM_NOT_FOUND_KHR */ || platform_count == 0)
    return entries;
  check(status, "clGetPlatformIDs", "enumerating OpenCL platforms");
  std::vector<cl_platform_id> platforms(platform_count);
  check(clGetPlatformIDs(platform_count, platforms.data(), nullptr),
        "clGetPlatformIDs", "enumerating OpenCL platforms");
  for (cl_platform_id platform : platforms) {
    cl_uint device_count = 0;
    if (clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 0, nullptr,
                       &device_count) != CL_SUCCESS ||
        device_count == 0)
      continue;
    std::vector<cl_device_id> devices(device_count);
    if (clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, device_count,
                       devices.data(), nullptr) != CL_SUCCESS)
      continue;
    std::string platform_name = platform_string(platform, CL_PLATFORM_NAME);
    for (cl_device_id device : devices)
      entries.push_back({platform, device,
                         device_value<cl_device_type>(device, CL_DEVICE_TYPE),
                         platform_name + " / " +
                             device_string(device, CL_DEVICE_NAME)});
  }
  return entries;
}

DeviceEntry select_device(const std::vector<DeviceEntry> &devices, const char *request,
                          const std::string &source) {
  if (devices.empty())
    throw RuntimeError("no OpenCL device found: no OpenCL platform reports a "
                       "device (is an ICD installed in /etc/OpenCL/vendors?)");
  std::string wanted = request ? trimmed(request) : "";
  if (wanted.empty()) {
    for (const DeviceEntry &entry : devices)
      if (entry.type & CL_DEVICE_TYPE_GPU)
        return entry;
    return devices.front();
  }
  bool is_index = std::all_of(wanted.begin(), wanted.end(), [](char c) {
    return std::isdigit((unsigned char)c);
  });
  if (is_index) {
    size_t index = wanted.size() > 9 ? SIZE_MAX : std::stoul(wanted);
    if (index < devices.size())
      return devices[index];
    throw RuntimeError(source + "=" + wanted +
                       " is not a device index: there are " +
                       std::to_string(devices.size()) +
                       " OpenCL devices:" + device_list(devices));
  }
  std::string needle = lowercase(wanted);
  for (const DeviceEntry &entry : devices)
    if (lowercase(entry.name).find(needle) != std::string::npos)
      return entry;
  throw RuntimeError(source + "='" + wanted +
                     "' matches no OpenCL device (give an index or a part of "
                     "\"platform / device\"); the devices are:" +
                     device_list(devices));
}

//===----------------------------------------------------------------------===//
// Resources
//===----------------------------------------------------------------------===//

OclBuffer::~OclBuffer() {
  if (memory)
    clReleaseMemObject(memory);
}

size_t OclTexture::size_bytes() const noexcept {
  return size_t(size[0]) * size[1] * size[2] * pixel_storage_size(storage);
}

OclTexture::~OclTexture() {
  if (memory)
    clReleaseMemObject(memory);
}

OclShader::~OclShader() {
  if (kernel)
    clReleaseKernel(kernel);
  if (program)
    clReleaseProgram(program);
}

//===----------------------------------------------------------------------===//
// Bounds-check records
//===----------------------------------------------------------------------===//

ErrorRecordPool::~ErrorRecordPool() { clear(); }

cl_mem ErrorRecordPool::acquire() {
  {
    std::lock_guard lock{_mutex};
    if (!_free.empty()) {
      cl_mem memory = _free.back();
      _free.pop_back();
      return memory;
    }
  }
  // Zeroed at creation, so that no fill command is needed.
  cl_uint zeros[luisa::opencl::kErrorRecordSize] = {};
  cl_int status = CL_SUCCESS;
  cl_mem memory = clCreateBuffer(_context, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR,
                                 sizeof(zeros), zeros, &status);
  check(status, "clCreateBuffer", "allocating a bounds-check record");
  return memory;
}

void ErrorRecordPool::release(cl_mem memory, bool zero) {
  if (zero) {
    std::lock_guard lock{_mutex};
    // As many as were in flight at once, within reason.
    if (_free.size() < 1024) {
      _free.push_back(memory);
      return;
    }
  }
  clReleaseMemObject(memory);
}

void ErrorRecordPool::clear() {
  std::vector<cl_mem> memories;
  {
    std::lock_guard lock{_mutex};
    memories.swap(_free);
  }
  for (cl_mem memory : memories)
    clReleaseMemObject(memory);
}

//===----------------------------------------------------------------------===//
// Streams
//===----------------------------------------------------------------------===//

OclStream::OclStream(cl_context context, cl_device_id device,
                     const StreamOption &option)
    : _reorder{option.reorder}, _context{context} {
  cl_command_queue_properties supported = 0;
  clGetDeviceInfo(device, CL_DEVICE_QUEUE_PROPERTIES, sizeof(supported),
                  &supported, nullptr);
  cl_command_queue_properties properties =
      _reorder ? supported & CL_QUEUE_OUT_OF_ORDER_EXEC_MODE_ENABLE : 0;
  cl_int status = CL_SUCCESS;
  _command_queue = clCreateCommandQueue(context, device, properties, &status);
  check(status, "clCreateCommandQueue", "creating a stream");
  _worker = std::thread{[this] { run(); }};
}

OclStream::~OclStream() {
  {
    std::unique_lock lock{_mutex};
    _idle.wait(lock, [this] { return _lists.empty() && _running == 0; });
    _stop = true;
  }
  _work.notify_all();
  _worker.join();
  clFinish(_command_queue);
  set_tail({});
  clReleaseCommandQueue(_command_queue);
}

void OclStream::set_tail(std::vector<cl_event> events) {
  for (cl_event event : _tail)
    clReleaseEvent(event);
  _tail = std::move(events);
}

void OclStream::submit(std::vector<Enqueue> commands,
                       const CommandSchedule &schedule,
                       std::vector<std::function<void()>> callbacks) {
  Completion completion;
  std::exception_ptr failure;
  {
    std::lock_guard submit_lock{_submit_mutex};
    for (Enqueue &command : commands)
      for (auto &resource : command.keep_alive)
        completion.keep_alive.push_back(std::move(resource));
    for (size_t l = 0; l < schedule.layer_count() && !failure; ++l) {
      std::vector<cl_event> layer_events;
      for (uint32_t index : schedule.layer(l)) {
        Enqueue &command = commands[index];
        cl_event event = nullptr;
        try {
          event = command.run(_command_queue,
                              {cl_uint(_tail.size()), _tail.empty() ? nullptr : _tail.data()});
        } catch (...) {
          failure = std::current_exception();
          break;
        }
        clRetainEvent(event);
        layer_events.push_back(event);
        completion.events.push_back(
            {std::move(command.what), event, std::move(command.completed)});
      }
      // The next layer waits for this one, which waited for the one before.
      if (!layer_events.empty())
        set_tail(std::move(layer_events));
    }
    if (!failure && !callbacks.empty()) {
      // Commands submitted later wait until these callbacks have run.
      cl_int status = CL_SUCCESS;
      cl_event gate = clCreateUserEvent(_context, &status);
      if (status == CL_SUCCESS) {
        completion.callbacks = std::move(callbacks);
        completion.gate = gate;
        clRetainEvent(gate);
        set_tail({gate});
      } else {
        failure = std::make_exception_ptr(RuntimeError(
            "stream: clCreateUserEvent failed with " + error_name(status)));
      }
    }
    clFlush(_command_queue);
    if (!completion.events.empty() || !completion.callbacks.empty() ||
        !completion.keep_alive.empty()) {
      std::lock_guard lock{_mutex};
      _lists.push_back(std::move(completion));
    }
  }
  _work.notify_one();
  if (failure)
    std::rethrow_exception(failure);
}

cl_event OclStream::enqueue_marker() {
  std::lock_guard submit_lock{_submit_mutex};
  cl_event event = nullptr;
  // With an empty wait list a marker waits for everything enqueued before.
  check(clEnqueueMarkerWithWaitList(_command_queue, cl_uint(_tail.size()),
                                    _tail.empty() ? nullptr : _tail.data(), &event),
        "clEnqueueMarkerWithWaitList", "signalling an event");
  clFlush(_command_queue);
  return event;
}

void OclStream::wait_for(cl_event event) {
  {
    std::lock_guard submit_lock{_submit_mutex};
    clRetainEvent(event);
    _tail.push_back(event);
    // synchronize() waits for it too, like for a command; its failure is
    // the signalling stream's to report (no `what`).
    clRetainEvent(event);
    Completion completion;
    completion.events.push_back({std::string{}, event, nullptr});
    std::lock_guard lock{_mutex};
    _lists.push_back(std::move(completion));
  }
  _work.notify_one();
}

void OclStream::synchronize() {
  std::unique_lock lock{_mutex};
  _idle.wait(lock, [this] { return _lists.empty() && _running == 0; });
  if (_error)
    std::rethrow_exception(std::exchange(_error, nullptr));
}

void OclStream::complete(Completion &completion) {
  std::exception_ptr error;
  for (Pending &pending : completion.events) {
    cl_int status = CL_SUCCESS;
    clWaitForEvents(1, &pending.event);
    cl_int info = clGetEventInfo(pending.event, CL_EVENT_COMMAND_EXECUTION_STATUS,
                                 sizeof(status), &status, nullptr);
    if (info != CL_SUCCESS)
      status = info;
    if (status < 0 && !error && !pending.what.empty())
      error = std::make_exception_ptr(RuntimeError(
          pending.what + " failed on the device with " + error_name(status) +
          " (" + std::to_string(status) + ")"));
    clReleaseEvent(pending.event);
    if (status >= 0 && pending.completed) {
      try {
        pending.completed();
      } catch (...) {
        if (!error)
          error = std::current_exception();
      }
    }
  }
  completion.events.clear();
  completion.keep_alive.clear();
  for (auto &callback : completion.callbacks) {
    try {
      callback();
    } catch (...) {
      if (!error)
        error = std::current_exception();
    }
  }
  completion.callbacks.clear();
  if (completion.gate) {
    clSetUserEventStatus(completion.gate, CL_COMPLETE);
    clReleaseEvent(completion.gate);
    completion.gate = nullptr;
  }
  if (error) {
    std::lock_guard lock{_mutex};
    if (!_error)
      _error = error;
  }
}

void OclStream::run() {
  for (;;) {
    Completion completion;
    {
      std::unique_lock lock{_mutex};
      _work.wait(lock, [this] { return _stop || !_lists.empty(); });
      if (_lists.empty())
        return;
      completion = std::move(_lists.front());
      _lists.pop_front();
      ++_running;
    }
    complete(completion);
    {
      std::lock_guard lock{_mutex};
      --_running;
    }
    _idle.notify_all();
  }
}

//===----------------------------------------------------------------------===//
// Device
//===----------------------------------------------------------------------===//

OclDevice::OclDevice(const DeviceEntry &entry)
    : _name{entry.name}, _platform{entry.platform}, _device{entry.device} {
  if (!device_value<cl_bool>(_device, CL_DEVICE_AVAILABLE))
    throw RuntimeError("the OpenCL device " + _name + " is not available");
  if (!device_value<cl_bool>(_device, CL_DEVICE_COMPILER_AVAILABLE))
    throw RuntimeError("the OpenCL device " + _name +
                       " has no compiler (clBuildProgram)");
  cl_context_properties properties[] = {
      CL_CONTEXT_PLATFORM, reinterpret_cast<cl_context_properties>(_platform),
      0};
  cl_int status = CL_SUCCESS;
  _context = clCreateContext(properties, 1, &_device, nullptr, nullptr, &status);
  check(status, "clCreateContext", "opening the OpenCL device " + _name);
  _fill_queue = clCreateCommandQueue(_context, _device, 0, &status);
  if (status != CL_SUCCESS) {
    clReleaseContext(_context);
    check(status, "clCreateCommandQueue", "opening the OpenCL device " + _name);
  }
  _error_records = std::make_shared<ErrorRecordPool>(_context);
  _driver_version = device_string(_device, CL_DRIVER_VERSION) + " / " +
                    device_string(_device, CL_DEVICE_VERSION);
  _disk_cache = std::make_unique<ShaderCache>(ShaderCache::default_directory() / "opencl");
  _max_work_group_size =
      device_value<size_t>(_device, CL_DEVICE_MAX_WORK_GROUP_SIZE);
  _local_memory_size = device_value<cl_ulong>(_device, CL_DEVICE_LOCAL_MEM_SIZE);
  cl_uint dimensions =
      device_value<cl_uint>(_device, CL_DEVICE_MAX_WORK_ITEM_DIMENSIONS);
  std::vector<size_t> sizes(std::max<cl_uint>(dimensions, 3), 1);
  clGetDeviceInfo(_device, CL_DEVICE_MAX_WORK_ITEM_SIZES,
                  sizeof(size_t) * dimensions, sizes.data(), nullptr);
  for (int d = 0; d < 3; ++d)
    _max_work_item_sizes[d] = d < int(dimensions) ? sizes[d] : 1;
}

OclDevice::~OclDevice() noexcept {
  // Streams first (they drain their queues), then what they may have used.
  _streams.clear();
  _shaders.clear();
  _buffers.clear();
  _textures.clear();
  _events.clear();
  if (_error_records)
    _error_records->clear();
  for (auto &[key, program] : _program_cache)
    clReleaseProgram(program);
  _program_cache.clear();
  if (_fill_queue)
    clReleaseCommandQueue(_fill_queue);
  if (_context)
    clReleaseContext(_context);
}

cl_mem OclDevice::allocate(size_t bytes, const char *what) {
  size_t allocated = std::max<size_t>(bytes, 16);
  cl_int status = CL_SUCCESS;
  cl_mem memory =
      clCreateBuffer(_context, CL_MEM_READ_WRITE, allocated, nullptr, &status);
  if (status != CL_SUCCESS)
    check(status, "clCreateBuffer",
          std::string("allocating ") + what + " of " + std::to_string(bytes) +
              " bytes on " + _name);
  // Zeroed, as on the other backends.
  std::lock_guard lock{_fill_mutex};
  const cl_uchar zero = 0;
  status = clEnqueueFillBuffer(_fill_queue, memory, &zero, 1, 0, allocated, 0,
                               nullptr, nullptr);
  if (status == CL_SUCCESS)
    status = clFinish(_fill_queue);
  if (status != CL_SUCCESS) {
    clReleaseMemObject(memory);
    check(status, "clEnqueueFillBuffer",
          std::string("zeroing ") + what + " of " + std::to_string(bytes) +
              " bytes on " + _name);
  }
  return memory;
}

BufferCreationInfo OclDevice::create_buffer(size_t element_stride,
                                            size_t element_count) {
  auto buffer = std::make_shared<OclBuffer>();
  buffer->size_bytes = backend::buffer_bytes(element_stride, element_count);
  buffer->element_stride = element_stride;
  buffer->memory = allocate(buffer->size_bytes, "a buffer");
  uint64_t handle = next_handle();
  BufferCreationInfo info{handle, buffer->memory, element_stride,
                          buffer->size_bytes};
  _buffers.insert(handle, std::move(buffer));
  return info;
}

void OclDevice::destroy_buffer(uint64_t handle) noexcept {
  // Released here, outside the table's lock.
  _buffers.take(handle);
}

ResourceCreationInfo OclDevice::create_texture(PixelStorage storage,
                                               uint32_t dimension,
                                               uint32_t width, uint32_t height,
                                               uint32_t depth) {
  backend::check_texture_request(dimension, width, height, depth);
  auto texture = std::make_shared<OclTexture>();
  texture->storage = storage;
  texture->dimension = dimension;
  texture->size[0] = width;
  texture->size[1] = height;
  texture->size[2] = depth;
  texture->memory =
      allocate(texture->size_bytes(), dimension == 2 ? "an image" : "a volume");
  uint64_t handle = next_handle();
  ResourceCreationInfo info{handle, texture->memory};
  _textures.insert(handle, std::move(texture));
  return info;
}

void OclDevice::destroy_texture(uint64_t handle) noexcept {
  // Released here, outside the table's lock.
  _textures.take(handle);
}

ResourceCreationInfo OclDevice::create_stream(const StreamOption &option) {
  auto stream = std::make_shared<OclStream>(_context, _device, option);
  uint64_t handle = next_handle();
  _streams.insert(handle, std::move(stream));
  return {handle, nullptr};
}

void OclDevice::destroy_stream(uint64_t handle) noexcept {
  // Released here, outside the table's lock (a stream drains its queue).
  _streams.take(handle);
}

void OclDevice::destroy_shader(uint64_t handle) noexcept {
  // Released here, outside the table's lock.
  _shaders.take(handle);
}

std::vector<ResourceUsage> OclDevice::shader_argument_usage(uint64_t handle) const {
  std::shared_ptr<OclShader> shader = _shaders.find(handle);
  return shader ? shader->usage : std::vector<ResourceUsage>{};
}

void OclDevice::dispatch(uint64_t stream_handle, CommandList &&list) {
  if (_bindless->active())
    _bindless->rewrite(list);
  if (backend::HostGeometry::involved(list))
    _geometry->dispatch(stream_handle, std::move(list));
  else
    dispatch_now(stream_handle, std::move(list));
}

void OclDevice::dispatch_now(uint64_t stream_handle, CommandList &&list) {
  std::shared_ptr<OclStream> stream = _streams.find(stream_handle);
  if (!stream)
    throw RuntimeError("dispatch to a stream that was destroyed");
  // Every command is validated before anything of the list is enqueued.
  std::vector<OclStream::Enqueue> commands;
  commands.reserve(list.commands().size());
  CommandScheduler scheduler{stream->reorder()};
  for (auto &command : list.commands()) {
    commands.push_back(prepare(*command));
    scheduler.add(*command);
  }
  CommandSchedule schedule = scheduler.finish();
  _scheduled_commands += schedule.command_count();
  _scheduled_layers += schedule.layer_count();
  stream->submit(std::move(commands), schedule, std::move(list.callbacks()));
}

//===----------------------------------------------------------------------===//
// Events
//===----------------------------------------------------------------------===//

void OclEvent::refresh() {
  for (auto it = signals.begin(); it != signals.end();) {
    cl_int status = CL_QUEUED;
    clGetEventInfo(it->second, CL_EVENT_COMMAND_EXECUTION_STATUS, sizeof(status),
                   &status, nullptr);
    // A failed command completes its marker with an error; the failure
    // itself is the stream's to report.
    if (status != CL_COMPLETE && status >= 0) {
      ++it;
      continue;
    }
    completed = std::max(completed, it->first);
    clReleaseEvent(it->second);
    it = signals.erase(it);
  }
}

OclEvent::~OclEvent() {
  for (auto &[value, marker] : signals)
    clReleaseEvent(marker);
}

ResourceCreationInfo OclDevice::create_event() {
  uint64_t handle = next_handle();
  _events.insert(handle, std::make_shared<OclEvent>());
  return {handle, nullptr};
}

void OclDevice::destroy_event(uint64_t handle) noexcept {
  _events.take(handle);
}

void OclDevice::signal_event(uint64_t event_handle, uint64_t stream_handle,
                             uint64_t value) {
  std::shared_ptr<OclStream> stream = _streams.find(stream_handle);
  std::shared_ptr<OclEvent> event = _events.find(event_handle);
  if (!stream || !event)
    throw RuntimeError(std::string("signalling ") +
                       (event ? "on a stream" : "an event") + " that was destroyed");
  cl_event marker = stream->enqueue_marker();
  std::lock_guard lock{event->mutex};
  auto [it, inserted] = event->signals.emplace(value, marker);
  if (!inserted) {
    clReleaseEvent(it->second);
    it->second = marker;
  }
}

void OclDevice::wait_event(uint64_t event_handle, uint64_t stream_handle,
                           uint64_t value) {
  std::shared_ptr<OclStream> stream = _streams.find(stream_handle);
  std::shared_ptr<OclEvent> event = _events.find(event_handle);
  if (!stream || !event)
    throw RuntimeError(std::string("waiting for ") +
                       (event ? "an event on a stream" : "an event") +
                       " that was destroyed");
  std::lock_guard lock{event->mutex};
  event->refresh();
  if (event->completed >= value)
    return;
  auto it = event->signals.lower_bound(value);
  if (it == event->signals.end())
    throw RuntimeError("waiting for an event value " + std::to_string(value) +
                       " that was never signalled");
  stream->wait_for(it->second);
}

void OclDevice::synchronize_event(uint64_t event_handle, uint64_t value) {
  std::shared_ptr<OclEvent> event = _events.find(event_handle);
  if (!event)
    throw RuntimeError("synchronizing an event that was destroyed");
  cl_event marker = nullptr;
  {
    std::lock_guard lock{event->mutex};
    event->refresh();
    if (event->completed >= value)
      return;
    auto it = event->signals.lower_bound(value);
    if (it == event->signals.end())
      throw RuntimeError("synchronizing an event value " + std::to_string(value) +
                         " that was never signalled");
    marker = it->second;
    clRetainEvent(marker);
  }
  clWaitForEvents(1, &marker);
  clReleaseEvent(marker);
  std::lock_guard lock{event->mutex};
  event->refresh();
}

bool OclDevice::is_event_completed(uint64_t event_handle, uint64_t value) {
  std::shared_ptr<OclEvent> event = _events.find(event_handle);
  if (!event)
    throw RuntimeError("querying an event that was destroyed");
  std::lock_guard lock{event->mutex};
  event->refresh();
  return event->completed >= value;
}

void OclDevice::synchronize_stream(uint64_t stream_handle) {
  std::shared_ptr<OclStream> stream = _streams.find(stream_handle);
  if (!stream)
    throw RuntimeError("synchronizing a stream that was destroyed");
  stream->synchronize();
}

namespace {

/// An event-producing marker, for commands that move no bytes.
cl_event enqueue_marker(cl_command_queue queue, WaitList wait,
                        const std::string &what) {
  cl_event event = nullptr;
  check(clEnqueueMarkerWithWaitList(queue, wait.count, wait.events, &event),
        "clEnqueueMarkerWithWaitList", what);
  return event;
}

} // namespace

OclStream::Enqueue OclDevice::prepare(Command &command) {
  auto buffer_or_throw = [&](uint64_t handle, const char *what) {
    return backend::find_or_throw(_buffers, handle, what, "buffer");
  };
  auto check_range = [](const OclBuffer &buffer, size_t offset, size_t size, const char *what) {
    backend::check_copy_range(buffer.size_bytes, offset, size, what);
  };
  auto check_texture_bytes = [](const OclTexture &texture, size_t size, const char *what) {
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
    std::string what = "buffer upload of bytes " + range_text(c.offset(), c.size());
    cl_mem memory = buffer->memory;
    return {what,
            [memory, offset = c.offset(), size = c.size(), data = c.data(),
             what](cl_command_queue queue, WaitList wait) {
              if (size == 0)
                return enqueue_marker(queue, wait, what);
              cl_event event = nullptr;
              check(clEnqueueWriteBuffer(queue, memory, CL_FALSE, offset, size,
                                         data, wait.count, wait.events, &event),
                    "clEnqueueWriteBuffer", what);
              return event;
            },
            {buffer}, nullptr};
  }
  case Command::Tag::BUFFER_DOWNLOAD: {
    auto &c = static_cast<BufferDownloadCommand &>(command);
    auto buffer = buffer_or_throw(c.handle(), "buffer download");
    check_range(*buffer, c.offset(), c.size(), "buffer download");
    if (c.size() && !c.data())
      throw RuntimeError("buffer download to a null host pointer");
    std::string what =
        "buffer download of bytes " + range_text(c.offset(), c.size());
    cl_mem memory = buffer->memory;
    return {what,
            [memory, offset = c.offset(), size = c.size(), data = c.data(),
             what](cl_command_queue queue, WaitList wait) {
              if (size == 0)
                return enqueue_marker(queue, wait, what);
              cl_event event = nullptr;
              check(clEnqueueReadBuffer(queue, memory, CL_FALSE, offset, size,
                                        data, wait.count, wait.events, &event),
                    "clEnqueueReadBuffer", what);
              return event;
            },
            {buffer}, nullptr};
  }
  case Command::Tag::BUFFER_COPY: {
    auto &c = static_cast<BufferCopyCommand &>(command);
    auto src = buffer_or_throw(c.src_handle(), "buffer copy (source)");
    auto dst = buffer_or_throw(c.dst_handle(), "buffer copy (destination)");
    check_range(*src, c.src_offset(), c.size(), "buffer copy (source)");
    check_range(*dst, c.dst_offset(), c.size(), "buffer copy (destination)");
    std::string what = "buffer copy of " + std::to_string(c.size()) + " bytes";
    size_t so = c.src_offset(), dso = c.dst_offset(), size = c.size();
    bool overlap = src == dst && so < dso + size && dso < so + size;
    // Overlapping ranges of one buffer go through a temporary (OpenCL
    // rejects them with CL_MEM_COPY_OVERLAP); the other backends memmove.
    cl_mem temporary = nullptr;
    if (overlap && so != dso && size)
      temporary = allocate(size, "a temporary copy buffer");
    std::shared_ptr<void> temporary_owner(
        temporary, [](void *m) { if (m) clReleaseMemObject(cl_mem(m)); });
    return {what,
            [s = src->memory, d = dst->memory, so, dso, size, temporary,
             what](cl_command_queue queue, WaitList wait) {
              if (size == 0 || (s == d && so == dso))
                return enqueue_marker(queue, wait, what);
              cl_event event = nullptr;
              if (temporary) {
                // Queues may run out of order: the second copy waits for
                // the first.
                cl_event staged = nullptr;
                check(clEnqueueCopyBuffer(queue, s, temporary, so, 0, size,
                                          wait.count, wait.events, &staged),
                      "clEnqueueCopyBuffer", what);
                cl_int status = clEnqueueCopyBuffer(queue, temporary, d, 0, dso,
                                                    size, 1, &staged, &event);
                clReleaseEvent(staged);
                check(status, "clEnqueueCopyBuffer", what);
                return event;
              }
              check(clEnqueueCopyBuffer(queue, s, d, so, dso, size,
                                        wait.count, wait.events, &event),
                    "clEnqueueCopyBuffer", what);
              return event;
            },
            {src, dst, temporary_owner}, nullptr};
  }
  case Command::Tag::TEXTURE_UPLOAD: {
    auto &c = static_cast<TextureUploadCommand &>(command);
    auto texture = texture_or_throw(c.handle(), "image upload");
    if (!c.data())
      throw RuntimeError("image upload from a null host pointer");
    check_texture_bytes(*texture, c.size(), "image upload");
    std::string what = "image upload";
    return {what,
            [memory = texture->memory, size = texture->size_bytes(),
             data = c.data(), what](cl_command_queue queue, WaitList wait) {
              cl_event event = nullptr;
              check(clEnqueueWriteBuffer(queue, memory, CL_FALSE, 0, size, data,
                                         wait.count, wait.events, &event),
                    "clEnqueueWriteBuffer", what);
              return event;
            },
            {texture}, nullptr};
  }
  case Command::Tag::TEXTURE_DOWNLOAD: {
    auto &c = static_cast<TextureDownloadCommand &>(command);
    auto texture = texture_or_throw(c.handle(), "image download");
    if (!c.data())
      throw RuntimeError("image download to a null host pointer");
    check_texture_bytes(*texture, c.size(), "image download");
    std::string what = "image download";
    return {what,
            [memory = texture->memory, size = texture->size_bytes(),
             data = c.data(), what](cl_command_queue queue, WaitList wait) {
              cl_event event = nullptr;
              check(clEnqueueReadBuffer(queue, memory, CL_FALSE, 0, size, data,
                                        wait.count, wait.events, &event),
                    "clEnqueueReadBuffer", what);
              return event;
            },
            {texture}, nullptr};
  }
  case Command::Tag::MESH_BUILD:
  case Command::Tag::ACCEL_BUILD:
    // HostGeometry::dispatch takes them out of every list.
    throw RuntimeError("a mesh or accel build reached the device queue");
  case Command::Tag::BINDLESS_UPDATE:
    // BindlessHeaps::rewrite takes them out of every list.
    throw RuntimeError("a bindless array update reached the device queue");
  case Command::Tag::SHADER_DISPATCH:
    return prepare_dispatch(static_cast<ShaderDispatchCommand &>(command));
  }
  throw RuntimeError("unknown command");
}

namespace {

/// One clSetKernelArg call, with its bytes.
struct KernelArgument {
  cl_uint index;
  std::vector<std::byte> bytes;
};

template <typename T>
KernelArgument kernel_argument(unsigned index, const T &value) {
  KernelArgument argument{index, std::vector<std::byte>(sizeof(T))};
  std::memcpy(argument.bytes.data(), &value, sizeof(T));
  return argument;
}

using Record = std::array<cl_uint, luisa::opencl::kErrorRecordSize>;

/// The bounds-check record of one dispatch: the cl_mem its kernel writes
/// (luisa_errors), the host copy it is read back into right after the
/// kernel, and that read's event. Back to the pool if it stayed zero.
struct DispatchRecord {
  std::shared_ptr<ErrorRecordPool> pool;
  cl_mem memory = nullptr;
  Record host{};
  cl_event read = nullptr;
  cl_int read_status = CL_SUCCESS;
  /// Whether `memory` is known to hold zeros: until the kernel is enqueued,
  /// and again once the record read back is all zero.
  bool zero = true;

  explicit DispatchRecord(std::shared_ptr<ErrorRecordPool> p)
      : pool{std::move(p)}, memory{pool->acquire()} {}
  DispatchRecord(const DispatchRecord &) = delete;
  DispatchRecord &operator=(const DispatchRecord &) = delete;
  ~DispatchRecord() {
    if (read) {
      // `host` is the read's destination: it must land first.
      clWaitForEvents(1, &read);
      clReleaseEvent(read);
    }
    pool->release(memory, zero);
  }
};

/// The first error of a record, in the cpu backend's words.
std::string describe_record(const OclShader &shader,
                            const std::vector<bool> &captured,
                            const Record &r) {
  return backend::describe_bounds_error(
      r.data(),
      [&](uint32_t argument) -> std::string {
        if (argument >= shader.arguments.size())
          return {};
        return "argument #" + std::to_string(argument) + " (" +
               (argument < captured.size() && captured[argument] ? "a captured resource, " : "") +
               kind_name(shader.arguments[argument].kind) + ")";
      },
      shader.sites);
}

} // namespace

OclStream::Enqueue OclDevice::prepare_dispatch(ShaderDispatchCommand &command) {
  std::shared_ptr<OclShader> shader = _shaders.find(command.shader());
  if (!shader)
    throw RuntimeError("kernel @" + command.kernel_name() +
                       ": the shader was destroyed");
  const auto &arguments = command.arguments();
  auto fail = [&](size_t index, const std::string &message) -> RuntimeError {
    bool captured = index < arguments.size() && arguments[index].captured;
    return RuntimeError("kernel " + shader->display_name + ": argument #" +
                        std::to_string(index) +
                        (captured ? " (a captured resource) " : " ") + message);
  };
  if (arguments.size() != shader->arguments.size())
    throw RuntimeError("kernel " + shader->display_name + " takes " +
                       std::to_string(shader->arguments.size()) +
                       " arguments, the dispatch passes " +
                       std::to_string(arguments.size()));

  std::vector<KernelArgument> parameters;
  std::vector<std::shared_ptr<void>> keep_alive{shader};
  for (size_t i = 0; i < arguments.size(); ++i) {
    const ShaderDispatchCommand::Argument &arg = arguments[i];
    const OclArgument &expected = shader->arguments[i];
    unsigned first = expected.first_parameter;
    switch (expected.kind) {
    case OclArgument::Kind::Value: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::UNIFORM)
        throw fail(i, "must be a value");
      if (arg.size != expected.size)
        throw fail(i, "has " + std::to_string(arg.size) +
                          " bytes, the kernel expects " +
                          std::to_string(expected.size));
      KernelArgument value{first, std::vector<std::byte>(arg.size)};
      if (arg.size)
        std::memcpy(value.bytes.data(), command.uniform_data() + arg.offset,
                    arg.size);
      parameters.push_back(std::move(value));
      break;
    }
    case OclArgument::Kind::Buffer: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::BUFFER)
        throw fail(i, "must be a buffer");
      std::shared_ptr<OclBuffer> b = _buffers.find(arg.handle);
      auto failure = [&](const std::string &m) { return fail(i, m); };
      backend::check_buffer_view(arg, b ? &b->size_bytes : nullptr, expected.element_stride,
                                 failure);
      auto [offset, count] = backend::element_view(arg, "OpenCL", failure);
      parameters.push_back(kernel_argument(first, b->memory));
      parameters.push_back(kernel_argument(first + 1, cl_uint(offset)));
      parameters.push_back(kernel_argument(first + 2, cl_uint(count)));
      keep_alive.push_back(std::move(b));
      break;
    }
    case OclArgument::Kind::Image:
    case OclArgument::Kind::Volume: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::TEXTURE)
        throw fail(i, std::string("must be ") + kind_name(expected.kind));
      std::shared_ptr<OclTexture> t = _textures.find(arg.handle);
      if (!t)
        throw fail(i, "is an image that was destroyed");
      uint32_t dimension = expected.kind == OclArgument::Kind::Image ? 2 : 3;
      if (t->dimension != dimension)
        throw fail(i, std::string("must be ") + kind_name(expected.kind));
      if (!storage_matches(t->storage, expected.pixel_kind))
        throw fail(i, "has a pixel storage the kernel's texel type cannot use");
      cl_uint4 desc{};
      desc.s[0] = t->size[0];
      desc.s[1] = t->size[1];
      desc.s[2] = t->size[2];
      desc.s[3] = cl_uint(t->storage);
      parameters.push_back(kernel_argument(first, t->memory));
      parameters.push_back(kernel_argument(first + 1, desc));
      keep_alive.push_back(std::move(t));
      break;
    }
    }
  }

  std::array<uint32_t, 3> size = command.dispatch_size();
  std::array<uint32_t, 3> block = shader->block_size;
  if (size[0] == 0 || size[1] == 0 || size[2] == 0)
    throw RuntimeError("kernel " + shader->display_name + ": dispatch size " +
                       size_text(size) + " has no threads");
  std::array<size_t, 3> global{}, local{};
  bool whole_blocks = true;
  for (int d = 0; d < 3; ++d) {
    local[d] = block[d];
    global[d] = (size_t(size[d]) + block[d] - 1) / block[d] * block[d];
    whole_blocks = whole_blocks && size[d] % block[d] == 0;
  }
  if (shader->uses_barrier && !whole_blocks)
    throw RuntimeError(
        "kernel " + shader->display_name + ": dispatch size " +
        size_text(size) + " is not a multiple of the block size " +
        size_text(block) +
        "; a kernel with barriers must be dispatched over whole blocks on the "
        "opencl backend (OpenCL 1.2 has no non-uniform work-groups)");
  cl_uint4 dispatch_size{};
  for (int d = 0; d < 3; ++d)
    dispatch_size.s[d] = size[d];
  parameters.push_back(
      kernel_argument(shader->dispatch_size_parameter, dispatch_size));

  std::string what = "kernel " + shader->display_name + " dispatched over " +
                     size_text(size);
  // With bounds checks the kernel records its accesses out of range in a
  // small buffer, read back right after it; the stream's worker turns a
  // non-zero record into the error the next synchronize() throws.
  std::shared_ptr<DispatchRecord> record;
  std::function<void()> completed;
  if (shader->errors_parameter) {
    record = std::make_shared<DispatchRecord>(_error_records);
    parameters.push_back(kernel_argument(*shader->errors_parameter, record->memory));
    keep_alive.push_back(record);
    std::vector<bool> captured;
    for (const ShaderDispatchCommand::Argument &arg : arguments)
      captured.push_back(arg.captured);
    completed = [record, shader, captured = std::move(captured), what] {
      namespace abi = luisa::opencl;
      if (record->read_status != CL_SUCCESS)
        check(record->read_status, "clEnqueueReadBuffer",
              what + ": reading back its bounds-check record");
      cl_int status = CL_SUCCESS;
      clWaitForEvents(1, &record->read);
      cl_int info = clGetEventInfo(record->read, CL_EVENT_COMMAND_EXECUTION_STATUS,
                                   sizeof(status), &status, nullptr);
      clReleaseEvent(record->read);
      record->read = nullptr;
      if (info != CL_SUCCESS || status < 0)
        throw RuntimeError(what + ": reading back its bounds-check record failed with " +
                           error_name(info != CL_SUCCESS ? info : status));
      const Record &r = record->host;
      record->zero = std::all_of(r.begin(), r.end(), [](cl_uint v) { return v == 0; });
      uint64_t count = backend::bounds_error_count(r.data());
      if (count == 0 && r[abi::kErrorClaimed] == 0)
        return;
      std::string message = "kernel " + shader->display_name + ": " +
                            describe_record(*shader, captured, r);
      if (count > 1)
        message += " (and " + std::to_string(count - 1) + " more)";
      throw RuntimeError(message);
    };
  }
  OclShader *raw = shader.get();
  DispatchRecord *raw_record = record.get();
  return {what,
          [raw, raw_record, parameters = std::move(parameters), global, local,
           what](cl_command_queue queue, WaitList wait) {
            std::lock_guard lock{raw->mutex};
            for (const KernelArgument &p : parameters)
              check(clSetKernelArg(raw->kernel, p.index, p.bytes.size(),
                                   p.bytes.data()),
                    "clSetKernelArg", what + ": parameter #" +
                                          std::to_string(p.index));
            cl_event event = nullptr;
            if (raw_record)
              raw_record->zero = false;
            check(clEnqueueNDRangeKernel(queue, raw->kernel, 3, nullptr,
                                         global.data(), local.data(),
                                         wait.count, wait.events, &event),
                  "clEnqueueNDRangeKernel", what);
            if (raw_record)
              // After the kernel; a failure to enqueue it is reported once
              // the kernel has completed.
              raw_record->read_status = clEnqueueReadBuffer(
                  queue, raw_record->memory, CL_FALSE, 0, sizeof(Record),
                  raw_record->host.data(), 1, &event, &raw_record->read);
            return event;
          },
          std::move(keep_alive), std::move(completed)};
}

std::shared_ptr<DeviceInterface> create_device(const Context &context) {
  configure_pocl_cache();
  std::vector<DeviceEntry> devices = enumerate_devices();
  // The Context option wins over the environment variable.
  std::optional<std::string> option = context.option("opencl.device");
  DeviceEntry entry =
      option ? select_device(devices, option->c_str(), "the Context option opencl.device")
             : select_device(devices, std::getenv("LUISA_OPENCL_DEVICE"),
                             "LUISA_OPENCL_DEVICE");
  return std::make_shared<OclDevice>(entry);
}

} // namespace luisa::compute::opencl
