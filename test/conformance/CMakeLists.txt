find_package(GTest REQUIRED)

# The cross-backend conformance suite: one executable, one ctest entry per
# backend. A backend this build lacks is reported as skipped (not passed).
add_executable(luisa-conformance
  main.cpp
  aggregates.cpp
  atomics.cpp
  barriers.cpp
  control_flow.cpp
  float.cpp
  functions.cpp
  images.cpp
  integer.cpp
  math.cpp
  matrices.cpp
  threads.cpp
  vectors.cpp
)
target_link_libraries(luisa-conformance PRIVATE
  LuisaDSL LuisaRuntime luisa_compile_options GTest::gtest)
# The host references must round like the kernels: no contraction to FMA.
target_compile_options(luisa-conformance PRIVATE -ffp-contract=off)

foreach(backend cpu opencl vulkan)
  add_test(NAME conformance.${backend}
    COMMAND luisa-conformance --backend=${backend})
  set_tests_properties(conformance.${backend} PROPERTIES
    LABELS conformance
    SKIP_REGULAR_EXPRESSION "SKIPPED: backend")
endforeach()
