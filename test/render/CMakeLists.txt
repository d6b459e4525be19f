# The renderer's tests (docs/testing.md, "Renderer"): GoogleTest suites per
# plugin kind, and the Z-test harness run on every scene of the shared data.
find_package(GTest REQUIRED)
include(GoogleTest)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

add_subdirectory(loaders)

add_library(luisa-render-test-support STATIC support/statistics.cpp support/render_support.cpp)
target_include_directories(luisa-render-test-support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(luisa-render-test-support PUBLIC LUISA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(luisa-render-test-support PUBLIC LuisaRender PRIVATE luisa_compile_options)

# The unit tests, one folder per plugin kind as in renderer/src.
add_executable(luisa-render-tests
  base/SceneFileTest.cpp
  cameras/CameraTest.cpp
  films/FilterTest.cpp
  integrators/AovTest.cpp
  integrators/PathTest.cpp
  samplers/SamplerTest.cpp
  textures/TextureTest.cpp
  shapes/AnalyticShapeTest.cpp)
target_link_libraries(luisa-render-tests PRIVATE luisa-render-test-support luisa_compile_options
  GTest::gtest_main)
gtest_discover_tests(luisa-render-tests PROPERTIES LABELS render
  SKIP_REGULAR_EXPRESSION "SKIPPED: "
  ENVIRONMENT "LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache;POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache;MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/mesa-cache;XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}")

set(LUISA_SHARED_DATA ${PROJECT_SOURCE_DIR}/../shared/data CACHE PATH
    "The shared test data (Mitsuba's scenes and references); tests skip without it")

# The Z-test harness (SceneZTest.cpp): one ctest entry per scene file of the
# shared data, skipped (exit 77, with the reason) while a plugin it needs is
# missing or no reference can be had.
add_executable(luisa-scene-ztest SceneZTest.cpp)
target_link_libraries(luisa-scene-ztest PRIVATE luisa-render-test-support luisa_compile_options)

set(LUISA_MITSUBA_VENV ${CMAKE_BINARY_DIR}/mitsuba-venv)
add_test(NAME render.mitsuba-venv
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/mitsuba-venv.sh ${LUISA_MITSUBA_VENV})
set_tests_properties(render.mitsuba-venv PROPERTIES LABELS render FIXTURES_SETUP mitsuba)

set(LUISA_ZTEST_ENVIRONMENT
  "LUISA_CACHE_DIR=${CMAKE_BINARY_DIR}/luisa-cache"
  "DRJIT_LIBLLVM_PATH=/usr/lib/llvm-19/lib/libLLVM.so.1")
if(EXISTS ${LUISA_SHARED_DATA}/mitsuba)
  file(GLOB_RECURSE LUISA_SHARED_SCENES RELATIVE ${LUISA_SHARED_DATA}/mitsuba
       ${LUISA_SHARED_DATA}/mitsuba/*.xml)
  foreach(scene ${LUISA_SHARED_SCENES})
    if(scene MATCHES "/fragments/")
      continue()
    endif()
    string(REGEX REPLACE "\\.xml$" "" name ${scene})
    string(REPLACE "/" "." name ${name})
    # Mitsuba's sample budget needs small images: the Cornell boxes at 64^2.
    set(defines)
    if(scene MATCHES "scenes/cbox/")
      set(defines -D res=64)
    elseif(scene MATCHES "scenes/matpreview/")
      set(defines -D width=64 -D height=48)
    endif()
    add_test(NAME render.mitsuba.${name}
      COMMAND luisa-scene-ztest ${LUISA_SHARED_DATA}/mitsuba/${scene} ${defines}
              --mitsuba ${LUISA_MITSUBA_VENV}/bin/python
              --script ${CMAKE_CURRENT_SOURCE_DIR}/mitsuba_reference.py
              --cache ${CMAKE_BINARY_DIR}/mitsuba-references)
    set_tests_properties(render.mitsuba.${name} PROPERTIES LABELS render SKIP_RETURN_CODE 77
      FIXTURES_REQUIRED mitsuba ENVIRONMENT "${LUISA_ZTEST_ENVIRONMENT}")
  endforeach()
else()
  add_test(NAME render.mitsuba.shared-data-absent
    COMMAND ${CMAKE_COMMAND} -E echo "SKIPPED: ${LUISA_SHARED_DATA}/mitsuba is absent")
  set_tests_properties(render.mitsuba.shared-data-absent PROPERTIES LABELS render
    SKIP_REGULAR_EXPRESSION "SKIPPED")
endif()
