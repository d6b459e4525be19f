find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(luisa-render-tests RenderTest.cpp)
target_link_libraries(luisa-render-tests PRIVATE LuisaRender luisa_compile_options GTest::gtest_main)
# The Cycles reference (renderer/reference/, run by blender at test time).
target_compile_definitions(luisa-render-tests PRIVATE
  LUISA_CYCLES_SCRIPT="${PROJECT_SOURCE_DIR}/renderer/reference/cycles_cornell_box.py")
gtest_discover_tests(luisa-render-tests PROPERTIES LABELS render
  SKIP_REGULAR_EXPRESSION "SKIPPED: backend"
  ENVIRONMENT "LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache")
