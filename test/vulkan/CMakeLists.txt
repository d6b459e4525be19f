# Vulkan-only tests that need the backend's internals: the GLSL oracle of the
# SPIR-V code generator (skipped at run time without a Vulkan device).
if(TARGET LuisaBackendVulkan)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  find_program(LUISA_GLSLANG_VALIDATOR glslangValidator REQUIRED)
  set(oracle_spv ${CMAKE_CURRENT_BINARY_DIR}/escape_time.spv)
  add_custom_command(OUTPUT ${oracle_spv}
    COMMAND ${LUISA_GLSLANG_VALIDATOR} -V --target-env vulkan1.2
            ${CMAKE_CURRENT_SOURCE_DIR}/escape_time.comp -o ${oracle_spv}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/escape_time.comp
    COMMENT "glslangValidator escape_time.comp")
  add_custom_target(luisa-glsl-oracle DEPENDS ${oracle_spv})
  add_executable(luisa-vulkan-oracle-tests GlslOracleTest.cpp)
  add_dependencies(luisa-vulkan-oracle-tests luisa-glsl-oracle)
  target_include_directories(luisa-vulkan-oracle-tests PRIVATE
    ${PROJECT_SOURCE_DIR}/runtime/backends/vulkan)
  target_compile_definitions(luisa-vulkan-oracle-tests PRIVATE
    LUISA_GLSL_ORACLE_SPV="${oracle_spv}")
  # The host reference rounds like the kernels: no contraction to FMA.
  target_compile_options(luisa-vulkan-oracle-tests PRIVATE -ffp-contract=off)
  target_link_libraries(luisa-vulkan-oracle-tests PRIVATE
    LuisaDSL LuisaRuntime LuisaBackendVulkan luisa_compile_options GTest::gtest_main)
  gtest_discover_tests(luisa-vulkan-oracle-tests PROPERTIES
    LABELS unit
    SKIP_REGULAR_EXPRESSION "SKIPPED: backend vulkan"
    ENVIRONMENT "LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache")
endif()
