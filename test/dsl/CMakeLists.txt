# luisa-dsl-tests: every test/dsl/*.cpp, run by lit with FileCheck.
file(GLOB LUISA_DSL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(luisa-dsl-tests ${LUISA_DSL_TEST_SOURCES})
target_link_libraries(luisa-dsl-tests PRIVATE LuisaDSL luisa_compile_options)
