# The renderer's tests (docs/testing.md, "Renderer"): GoogleTest suites per
# plugin kind, and the Z-test harness run on every scene of the shared data.
find_package(GTest REQUIRED)
include(GoogleTest)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_package(pugixml REQUIRED CONFIG)

add_subdirectory(loaders)

add_library(luisa-render-test-support STATIC support/statistics.cpp support/render_support.cpp)
target_include_directories(luisa-render-test-support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(luisa-render-test-support PUBLIC LUISA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(luisa-render-test-support PUBLIC LuisaRender PRIVATE luisa_compile_options)

# The unit tests, one folder per plugin kind as in renderer/src.
file(GLOB LUISA_RENDER_TEST_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/base/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cameras/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/films/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/integrators/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/lights/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/materials/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/samplers/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/shapes/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/textures/*.cpp)
add_executable(luisa-render-tests ${LUISA_RENDER_TEST_SOURCES})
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
target_link_libraries(luisa-scene-ztest PRIVATE luisa-render-test-support luisa_compile_options pugixml::pugixml)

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
    # The shipped reference of test_constant is tinted (its background is
    # 1.00108, 0.99971, 0.99970 where the constant emitter's radiance is 1,
    # which Mitsuba 3.9.1 renders exactly): the image mean test sees the
    # 0.1 % at z = -11. Mitsuba 3 renders that one afresh.
    if(scene MATCHES "bsdf_spheres/test_constant_path")
      list(APPEND defines --render-reference)
    endif()
    add_test(NAME render.mitsuba.${name}
      COMMAND luisa-scene-ztest ${LUISA_SHARED_DATA}/mitsuba/${scene} ${defines}
              --mitsuba ${LUISA_MITSUBA_VENV}/bin/python
              --script ${CMAKE_CURRENT_SOURCE_DIR}/mitsuba_reference.py
              --cache ${CMAKE_BINARY_DIR}/mitsuba-references)
    set_tests_properties(render.mitsuba.${name} PROPERTIES LABELS render SKIP_RETURN_CODE 77
      FIXTURES_REQUIRED mitsuba ENVIRONMENT "${LUISA_ZTEST_ENVIRONMENT}")
    # One scene on opencl too. (On vulkan = lavapipe the luminaire's own
    # pixels come out 0.1-0.5 % dark and fail the per-pixel test, 12253 of
    # 12288 passing where 12257 must: paths diverge from the cpu's from the
    # fourth bounce on there while opencl's stay bit-identical; under
    # investigation, docs/renderer.md.)
    if(scene STREQUAL "scenes/cbox/cbox-rgb.xml")
      foreach(backend opencl)
        add_test(NAME render.mitsuba.${name}.${backend}
          COMMAND luisa-scene-ztest ${LUISA_SHARED_DATA}/mitsuba/${scene} ${defines} --device ${backend}
                  --mitsuba ${LUISA_MITSUBA_VENV}/bin/python
                  --script ${CMAKE_CURRENT_SOURCE_DIR}/mitsuba_reference.py
                  --cache ${CMAKE_BINARY_DIR}/mitsuba-references)
        set_tests_properties(render.mitsuba.${name}.${backend} PROPERTIES LABELS render
          SKIP_RETURN_CODE 77 FIXTURES_REQUIRED mitsuba
          ENVIRONMENT "${LUISA_ZTEST_ENVIRONMENT};POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache;MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/mesa-cache;XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}")
      endforeach()
    endif()
  endforeach()
  # Scenes of our own (test/render/scenes) against Mitsuba 3: the environment
  # emitters (their maps come from the shared data).
  # One Z-test against Mitsuba 3: ctest entry render.mitsuba.<name> of
  # `scene` with the harness's ARGS, on DEVICE (cpu if not given).
  function(luisa_scene_ztest name scene)
    cmake_parse_arguments(ARG "" "DEVICE" "ARGS" ${ARGN})
    set(device_args)
    set(environment "${LUISA_ZTEST_ENVIRONMENT}")
    if(ARG_DEVICE)
      set(device_args --device ${ARG_DEVICE})
      set(environment "${LUISA_ZTEST_ENVIRONMENT};POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache;MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/mesa-cache;XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}")
    endif()
    add_test(NAME render.mitsuba.${name}
      COMMAND luisa-scene-ztest ${scene} ${ARG_ARGS} ${device_args}
              --mitsuba ${LUISA_MITSUBA_VENV}/bin/python
              --script ${CMAKE_CURRENT_SOURCE_DIR}/mitsuba_reference.py
              --cache ${CMAKE_BINARY_DIR}/mitsuba-references)
    set_tests_properties(render.mitsuba.${name} PROPERTIES LABELS render SKIP_RETURN_CODE 77
      FIXTURES_REQUIRED mitsuba ENVIRONMENT "${environment}")
  endfunction()
  function(luisa_own_scene_ztest name scene)
    cmake_parse_arguments(ARG "" "DEVICE" "DEFINES" ${ARGN})
    luisa_scene_ztest(own.${name} ${CMAKE_CURRENT_SOURCE_DIR}/scenes/${scene} DEVICE "${ARG_DEVICE}"
                      ARGS ${ARG_DEFINES})
  endfunction()
  # Mitsuba's matpreview scene with each material on its preview object
  # (test/render/scenes/matpreview/<material>.xml replaces bsdf-matpreview),
  # at 32x24 and 651 spp. Glass over the diffuse interior and floor makes
  # caustics whose rare bright paths fail the one-sample test in a few
  # pixels of either image: those count both images' noise (--two-sample).
  file(GLOB LUISA_MATPREVIEW_MATERIALS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenes/matpreview/*.xml)
  foreach(material ${LUISA_MATPREVIEW_MATERIALS})
    get_filename_component(name ${material} NAME_WE)
    set(test_args)
    if(name MATCHES "dielectric$")
      set(test_args --two-sample)
    endif()
    luisa_scene_ztest(matpreview.${name} ${LUISA_SHARED_DATA}/mitsuba/scenes/matpreview/matpreview.xml
                      ARGS -D width=32 -D height=24 --budget 5e5 --material ${material} ${test_args})
  endforeach()
  luisa_own_scene_ztest(envmap_spheres envmap_spheres.xml)
  luisa_own_scene_ztest(envmap_spheres.opencl envmap_spheres.xml DEVICE opencl)
  luisa_own_scene_ztest(envmap_spheres.vulkan envmap_spheres.xml DEVICE vulkan)
  luisa_own_scene_ztest(envmap_spheres.hide_emitters envmap_spheres.xml DEFINES -D hide=true)
  luisa_own_scene_ztest(envmap_spheres.direct envmap_spheres.xml DEFINES -D integrator=direct)
  luisa_own_scene_ztest(envmap_spheres.constant envmap_spheres.xml DEFINES -D emitter=constant)
  luisa_own_scene_ztest(delta_lights.projector delta_lights.xml DEFINES -D emitter=projector)
  luisa_own_scene_ztest(delta_lights.projector.vulkan delta_lights.xml DEVICE vulkan DEFINES -D emitter=projector)
  luisa_own_scene_ztest(delta_lights.spot delta_lights.xml DEFINES -D emitter=spot)
  luisa_own_scene_ztest(delta_lights.spot.opencl delta_lights.xml DEVICE opencl DEFINES -D emitter=spot)
else()
  add_test(NAME render.mitsuba.shared-data-absent
    COMMAND ${CMAKE_COMMAND} -E echo "SKIPPED: ${LUISA_SHARED_DATA}/mitsuba is absent")
  set_tests_properties(render.mitsuba.shared-data-absent PROPERTIES LABELS render
    SKIP_REGULAR_EXPRESSION "SKIPPED")
endif()
