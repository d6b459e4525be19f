# The runtime: the device interface, resources, commands and streams
# (LuisaRuntimeCore, no LLVM/MLIR), the backends, and LuisaRuntime, which
# links the backends that were built and lists them in Context.

add_library(LuisaRuntimeCore
  src/command.cpp
  src/command_scheduler.cpp
  src/event.cpp
  src/shader.cpp
  src/shader_cache.cpp
  src/stream.cpp
)
find_package(TBB REQUIRED CONFIG)
# Boost.ICL (headers) for the command scheduler, Boost.Context for the CPU
# backend's barriers.
find_package(Boost 1.74 REQUIRED COMPONENTS context CONFIG)
target_include_directories(LuisaRuntimeCore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(LuisaRuntimeCore
  PUBLIC LuisaCore
  PRIVATE Boost::headers luisa_compile_options)

# What every backend starts a shader from: parse, pipeline, usage (MLIR).
add_library(LuisaBackendCommon backends/common/prepared_shader.cpp)
target_include_directories(LuisaBackendCommon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/backends/common)
target_link_libraries(LuisaBackendCommon
  PUBLIC LuisaRuntimeCore LuisaIR LuisaPasses
  PRIVATE luisa_compile_options)

# The host-built two-level BVH that backends without Embree flatten into one
# buffer and traverse in a kernel (plain C++ and oneTBB, no MLIR). No fused
# multiply-adds: its traversal is the reference the kernels match bit for bit.
add_library(LuisaHostBvh backends/common/host_bvh.cpp)
target_include_directories(LuisaHostBvh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/backends/common)
target_compile_options(LuisaHostBvh PRIVATE $<$<CXX_COMPILER_ID:Clang,GNU>:-ffp-contract=off>)
target_link_libraries(LuisaHostBvh
  PUBLIC LuisaCore
  PRIVATE TBB::tbb luisa_compile_options)

# The device libraries written in the DSL, recorded at build time by
# tools/luisa-device-libraries (the runtime does not link the DSL).
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/device_libraries.inc
  COMMAND luisa-device-libraries ${CMAKE_CURRENT_BINARY_DIR}/device_libraries.inc
  DEPENDS luisa-device-libraries
  COMMENT "Recording the DSL device libraries")
add_library(LuisaDeviceLibraries
  backends/common/device_libraries.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/device_libraries.inc)
target_include_directories(LuisaDeviceLibraries PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(LuisaDeviceLibraries
  PUBLIC LuisaRuntimeCore
  PRIVATE luisa_compile_options)

# Meshes and accels for the backends that trace rays in the kernel (OpenCL,
# Vulkan): host builds; the traversal they link is a device library.
add_library(LuisaHostGeometry backends/common/host_geometry.cpp)
target_link_libraries(LuisaHostGeometry
  PUBLIC LuisaRuntimeCore LuisaHostBvh LuisaDeviceLibraries
  PRIVATE luisa_compile_options)

# Bindless arrays as packed heaps, on every backend; the heap access,
# sampling and packing code is a device library.
add_library(LuisaBindlessHeap backends/common/bindless_heap.cpp)
target_link_libraries(LuisaBindlessHeap
  PUBLIC LuisaRuntimeCore LuisaDeviceLibraries
  PRIVATE luisa_compile_options)

# Embree 3 traces the CPU backend's rays (robust mode).
find_package(embree 3 REQUIRED CONFIG)
add_library(LuisaBackendCPU
  backends/cpu/cpu_accel.cpp
  backends/cpu/cpu_compiler.cpp
  backends/cpu/cpu_device.cpp
  backends/cpu/cpu_kernel_runtime.cpp
)
target_link_libraries(LuisaBackendCPU
  PUBLIC LuisaRuntimeCore
  PRIVATE LuisaBackendCommon LuisaBindlessHeap LuisaCodegenCPU LuisaIR TBB::tbb Boost::context
          embree LuisaHostBvh luisa_compile_options)

add_library(LuisaRuntime src/context.cpp)
target_compile_definitions(LuisaRuntime PRIVATE LUISA_BACKEND_CPU)
target_link_libraries(LuisaRuntime
  PUBLIC LuisaRuntimeCore LuisaBackendCPU
  PRIVATE luisa_compile_options)

# The OpenCL backend: built when an OpenCL ICD loader and headers are found
# (and the OpenCL code generator is part of the build).
find_package(OpenCL QUIET)
if(OpenCL_FOUND AND TARGET LuisaCodegenOpenCL)
  add_library(LuisaBackendOpenCL
    backends/opencl/opencl_compiler.cpp
    backends/opencl/opencl_device.cpp
  )
  target_link_libraries(LuisaBackendOpenCL
    PUBLIC LuisaRuntimeCore OpenCL::OpenCL
    PRIVATE LuisaBackendCommon LuisaHostGeometry LuisaBindlessHeap LuisaCodegenOpenCL LuisaPasses LuisaIR
            luisa_compile_options)
  target_compile_definitions(LuisaRuntime PRIVATE LUISA_BACKEND_OPENCL)
  target_link_libraries(LuisaRuntime PUBLIC LuisaBackendOpenCL)
  message(STATUS "OpenCL backend: on (OpenCL ${OpenCL_VERSION_STRING})")
else()
  message(STATUS "OpenCL backend: off (no OpenCL found or no LuisaCodegenOpenCL)")
endif()

# The Vulkan backend: built when CMake finds Vulkan (loader and headers) and
# the SPIR-V code generator is part of the build. LUISA_VULKAN_WITHOUT_CODEGEN
# builds it without the code generator (create_shader then refuses every
# kernel), for working on the backend alone.
find_package(Vulkan QUIET)
option(LUISA_VULKAN_WITHOUT_CODEGEN
  "Build the Vulkan backend even without LuisaCodegenSpirv (kernels are refused)" OFF)
if(Vulkan_FOUND AND (TARGET LuisaCodegenSpirv OR LUISA_VULKAN_WITHOUT_CODEGEN))
  add_library(LuisaBackendVulkan backends/vulkan/vulkan_device.cpp)
  target_include_directories(LuisaBackendVulkan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/backends/vulkan)
  target_link_libraries(LuisaBackendVulkan
    PUBLIC LuisaRuntimeCore Vulkan::Vulkan
    PRIVATE luisa_compile_options)
  if(TARGET LuisaCodegenSpirv)
    target_sources(LuisaBackendVulkan PRIVATE backends/vulkan/vulkan_compiler.cpp)
    target_link_libraries(LuisaBackendVulkan
      PRIVATE LuisaBackendCommon LuisaHostGeometry LuisaBindlessHeap LuisaCodegenSpirv LuisaPasses
              LuisaIR)
    message(STATUS "Vulkan backend: on (Vulkan ${Vulkan_VERSION})")
  else()
    target_compile_definitions(LuisaBackendVulkan PRIVATE LUISA_VULKAN_NO_CODEGEN)
    message(STATUS "Vulkan backend: on, without the SPIR-V code generator (LUISA_VULKAN_WITHOUT_CODEGEN)")
  endif()
  target_compile_definitions(LuisaRuntime PRIVATE LUISA_BACKEND_VULKAN)
  target_link_libraries(LuisaRuntime PUBLIC LuisaBackendVulkan)
else()
  message(STATUS "Vulkan backend: off (no Vulkan found or no LuisaCodegenSpirv)")
endif()
