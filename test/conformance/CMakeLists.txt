find_package(GTest REQUIRED)

# The cross-backend conformance suite: one executable, one ctest entry per
# backend. A backend this build lacks is reported as skipped (not passed).
add_executable(luisa-conformance
  main.cpp
  aggregates.cpp
  atomics.cpp
  barriers.cpp
  bindless.cpp
  control_flow.cpp
  float.cpp
  functions.cpp
  images.cpp
  integer.cpp
  math.cpp
  matrices.cpp
  raytracing.cpp
  scheduling.cpp
  threads.cpp
  vectors.cpp
)
target_link_libraries(luisa-conformance PRIVATE
  LuisaDSL LuisaRuntime luisa_compile_options GTest::gtest GTest::gmock)
# The host references must round like the kernels: no contraction to FMA.
target_compile_options(luisa-conformance PRIVATE -ffp-contract=off)

foreach(backend cpu opencl vulkan)
  add_test(NAME conformance.${backend}
    COMMAND luisa-conformance --backend=${backend})
  set_tests_properties(conformance.${backend} PROPERTIES
    LABELS conformance
    SKIP_REGULAR_EXPRESSION "SKIPPED: backend"
    ENVIRONMENT "LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache")
endforeach()
# PoCL would otherwise write its kernel cache under ~/.cache/pocl.
# and Luisa's shader cache under ~/.cache/luisa: both go under the build.
set_tests_properties(conformance.opencl PROPERTIES
  ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache;LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache")
# Mesa's shader cache (lavapipe) under the build too; XDG_RUNTIME_DIR set
# silences Mesa's warning about it.
set_tests_properties(conformance.vulkan PROPERTIES
  ENVIRONMENT "LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache;MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache/mesa;XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}")
# The suite on vulkan again under the Khronos validation layer (package
# vulkan-validationlayers): any validation error fails it.
add_test(NAME conformance.vulkan.validation COMMAND luisa-conformance --backend=vulkan)
set_tests_properties(conformance.vulkan.validation PROPERTIES
  LABELS conformance
  SKIP_REGULAR_EXPRESSION "SKIPPED: backend;is not installed"
  FAIL_REGULAR_EXPRESSION "Validation Error"
  ENVIRONMENT "LUISA_VULKAN_VALIDATION=1;LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache;XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}")

# Bindless arrays on vulkan as on OpenCL 1.2 (buffer slots copied into the
# heap) where a device lacks bufferDeviceAddress: pretended here, so that
# both paths stay tested on one machine.
add_test(NAME conformance.vulkan.bindless-heap
  COMMAND luisa-conformance --backend=vulkan --gtest_filter=*Bindless*:*Sampl*:*Mip*)
set_tests_properties(conformance.vulkan.bindless-heap PROPERTIES
  LABELS conformance
  SKIP_REGULAR_EXPRESSION "SKIPPED: backend"
  ENVIRONMENT "LUISA_VULKAN_DISABLE_FEATURES=buffer_device_address;LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache;MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache/mesa;XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}")

# The differential test of the IR passes (docs/passes.md): the whole suite
# passes with the default pipeline (the entries above), with no pass, with
# the fast-compile pipeline and with the default pipeline minus each pass in
# turn. LUISA_PIPELINE overrides every shader's ShaderOption::pipeline.
set(LUISA_PIPELINE_VARIANTS
  "none:none"
  "fast-compile:fast-compile"
  "no-devirtualize:luisa-narrow-scopes,luisa-licm,luisa-unroll,canonicalize,cse,luisa-licm"
  "no-narrow-scopes:luisa-devirtualize,luisa-licm,luisa-unroll,canonicalize,cse,luisa-devirtualize,luisa-licm"
  "no-licm:luisa-devirtualize,luisa-narrow-scopes,luisa-unroll,canonicalize,cse,luisa-devirtualize"
  "no-unroll:luisa-devirtualize,luisa-narrow-scopes,luisa-licm,canonicalize,cse,luisa-devirtualize,luisa-licm"
  "no-cleanup:luisa-devirtualize,luisa-narrow-scopes,luisa-licm,luisa-unroll,luisa-devirtualize,luisa-licm"
  "unroll-by-4:luisa-devirtualize,luisa-narrow-scopes,luisa-licm,luisa-unroll{factor=4},canonicalize,cse,luisa-devirtualize,luisa-licm")
foreach(backend cpu opencl vulkan)
  foreach(variant ${LUISA_PIPELINE_VARIANTS})
    string(FIND "${variant}" ":" colon)
    string(SUBSTRING "${variant}" 0 ${colon} label)
    math(EXPR start "${colon} + 1")
    string(SUBSTRING "${variant}" ${start} -1 pipeline)
    add_test(NAME conformance.${backend}.pipeline.${label}
      COMMAND luisa-conformance --backend=${backend})
    set_tests_properties(conformance.${backend}.pipeline.${label} PROPERTIES
      LABELS "conformance;passes"
      SKIP_REGULAR_EXPRESSION "SKIPPED: backend"
      ENVIRONMENT "LUISA_PIPELINE=${pipeline};POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache;LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache;XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}")
  endforeach()
endforeach()
