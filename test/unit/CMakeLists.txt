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

add_executable(luisa-runtime-unittests RuntimeTest.cpp)
target_link_libraries(luisa-runtime-unittests PRIVATE
  LuisaDSL LuisaRuntime luisa_compile_options GTest::gtest_main)
gtest_discover_tests(luisa-runtime-unittests PROPERTIES LABELS unit)
