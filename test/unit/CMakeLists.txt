find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(luisa-ir-unittests
  IRLayoutTest.cpp
  IRBuilderTest.cpp
)
target_link_libraries(luisa-ir-unittests PRIVATE LuisaIR luisa_compile_options GTest::gtest_main)
gtest_discover_tests(luisa-ir-unittests PROPERTIES LABELS unit)

add_executable(luisa-dsl-unittests DSLRecordingTest.cpp)
target_link_libraries(luisa-dsl-unittests PRIVATE LuisaDSL luisa_compile_options GTest::gtest_main)
gtest_discover_tests(luisa-dsl-unittests PROPERTIES LABELS unit)

# One process of the shared-cache test (ShaderCacheProcessTest.cpp).
add_executable(luisa-cache-worker cache_worker.cpp)
target_link_libraries(luisa-cache-worker PRIVATE LuisaDSL LuisaRuntime luisa_compile_options)

add_executable(luisa-runtime-unittests
  RuntimeTest.cpp
  ShaderCacheTest.cpp
  ShaderCacheProcessTest.cpp
  CommandSchedulerTest.cpp
  BoundsCheckTest.cpp
  BackendSuiteTest.cpp
)
target_link_libraries(luisa-runtime-unittests PRIVATE
  LuisaDSL LuisaRuntime luisa_compile_options GTest::gtest_main)
target_compile_definitions(luisa-runtime-unittests PRIVATE
  LUISA_CACHE_WORKER="$<TARGET_FILE:luisa-cache-worker>")
add_dependencies(luisa-runtime-unittests luisa-cache-worker)
gtest_discover_tests(luisa-runtime-unittests PROPERTIES LABELS unit
  ENVIRONMENT "LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache")

# The OpenCL backend, when the build has it (skipped at run time when the
# machine has no OpenCL device).
if(TARGET LuisaBackendOpenCL)
  add_executable(luisa-opencl-unittests OpenCLRuntimeTest.cpp)
  target_include_directories(luisa-opencl-unittests PRIVATE
    ${PROJECT_SOURCE_DIR}/runtime/backends/opencl)
  target_link_libraries(luisa-opencl-unittests PRIVATE
    LuisaDSL LuisaRuntime LuisaBackendOpenCL luisa_compile_options GTest::gtest_main)
  gtest_discover_tests(luisa-opencl-unittests PROPERTIES
    LABELS unit
    SKIP_REGULAR_EXPRESSION "SKIPPED: backend opencl"
    # One variable only (a list would split the PROPERTIES pairs); PoCL's cache
    # follows it (LUISA_CACHE_DIR/pocl).
    ENVIRONMENT "LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache")
endif()

# The Vulkan backend, when the build has it (skipped at run time when the
# machine has no Vulkan device).
if(TARGET LuisaBackendVulkan)
  add_executable(luisa-vulkan-unittests VulkanRuntimeTest.cpp)
  target_link_libraries(luisa-vulkan-unittests PRIVATE
    LuisaDSL LuisaRuntime LuisaBackendVulkan luisa_compile_options GTest::gtest_main)
  gtest_discover_tests(luisa-vulkan-unittests PROPERTIES
    LABELS unit
    SKIP_REGULAR_EXPRESSION "SKIPPED: backend vulkan"
    # One variable only (a list would split the PROPERTIES pairs); the
    # backend puts Mesa's shader cache under it (LUISA_CACHE_DIR/mesa).
    ENVIRONMENT "LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache")
endif()

# The host BVH builder and its reference traversal.
add_executable(luisa-bvh-unittests HostBvhTest.cpp)
target_link_libraries(luisa-bvh-unittests PRIVATE
  LuisaHostBvh luisa_compile_options GTest::gtest_main GTest::gmock)
gtest_discover_tests(luisa-bvh-unittests PROPERTIES LABELS unit)
