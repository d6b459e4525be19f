# Tests of the mesh readers (LuisaRenderMeshIO). The Mitsuba data files are
# read where the shared checkout has them, and skipped otherwise.
find_package(ZLIB REQUIRED)
add_executable(luisa-mesh-loader-tests MeshLoaderTest.cpp)
target_link_libraries(luisa-mesh-loader-tests PRIVATE
  LuisaRenderMeshIO ZLIB::ZLIB luisa_compile_options GTest::gtest_main)
target_compile_definitions(luisa-mesh-loader-tests PRIVATE
  LUISA_MITSUBA_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/mitsuba")
gtest_discover_tests(luisa-mesh-loader-tests PROPERTIES LABELS render)
