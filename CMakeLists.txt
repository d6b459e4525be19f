cmake_minimum_required(VERSION 3.25)
project(Luisa LANGUAGES C CXX VERSION 0.1.0)

# LLVM's TableGen.cmake writes depfiles relative to the top build directory,
# as under the old policy; the new one would prefix the subdirectory again
# and make every tablegen output look stale on every build.
cmake_policy(SET CMP0116 OLD)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LUISA_ENABLE_ASSERTIONS "Keep assert() in Luisa's own code in optimized builds" ON)
option(LUISA_BUILD_TESTS "Build the unit tests and configure the lit suites" ON)
option(LUISA_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(LUISA_BUILD_BENCHMARKS "Build the benchmarks in bench/ (never run by the tests)" ON)
option(LUISA_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)

# ---- LLVM / MLIR 19 -----------------------------------------------------------------
# Debian's LLVMConfigVersion rejects a bare "19": ask for 19.1.
find_package(LLVM 19.1 REQUIRED CONFIG HINTS /usr/lib/llvm-19/lib/cmake/llvm)
find_package(MLIR REQUIRED CONFIG HINTS /usr/lib/llvm-19/lib/cmake/mlir)
message(STATUS "Using LLVM ${LLVM_PACKAGE_VERSION} from ${LLVM_DIR}")
message(STATUS "Using MLIR from ${MLIR_DIR}")

list(APPEND CMAKE_MODULE_PATH "${MLIR_CMAKE_DIR}" "${LLVM_CMAKE_DIR}"
     "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
# TableGen + AddMLIR give mlir_tablegen(); HandleLLVMOptions is deliberately not
# included: it would impose LLVM's -fno-exceptions on the runtime and the DSL.
include(TableGen)
include(AddLLVM)
include(AddMLIR)
include(LuisaCompilerOptions)

set(LUISA_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
set(LUISA_BINARY_DIR "${CMAKE_CURRENT_BINARY_DIR}")
set(LUISA_TOOLS_DIR "${CMAKE_CURRENT_BINARY_DIR}/bin")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${LUISA_TOOLS_DIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/lib")

# MLIR and LLVM headers are included as system headers so that our warning flags
# apply to our code only.
add_library(luisa_mlir_headers INTERFACE)
target_include_directories(luisa_mlir_headers SYSTEM INTERFACE
  ${LLVM_INCLUDE_DIRS} ${MLIR_INCLUDE_DIRS})
target_compile_definitions(luisa_mlir_headers INTERFACE ${LLVM_DEFINITIONS})

if(LUISA_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "LUISA_BUILD_FUZZERS needs clang (libFuzzer)")
  endif()
  # Instrument all of Luisa's own code for coverage and with AddressSanitizer.
  add_compile_options(-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address)
endif()

add_subdirectory(core)
add_subdirectory(ir)
add_subdirectory(passes)
add_subdirectory(codegen)
add_subdirectory(runtime)
add_subdirectory(frontend-cpp)
add_subdirectory(renderer)
add_subdirectory(tools)
add_subdirectory(examples)
if(LUISA_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(LUISA_BUILD_FUZZERS)
  add_subdirectory(test/fuzz)
endif()

if(LUISA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
