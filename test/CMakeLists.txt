# lit suites (one ctest entry per folder) and GoogleTest unit tests.

find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(LUISA_LIT NAMES lit.py lit
  PATHS /usr/lib/llvm-19/build/utils/lit ${LLVM_TOOLS_BINARY_DIR}
  NO_DEFAULT_PATH)
if(NOT LUISA_LIT)
  find_program(LUISA_LIT NAMES lit REQUIRED)
endif()
find_program(LUISA_FILECHECK FileCheck PATHS ${LLVM_TOOLS_BINARY_DIR} NO_DEFAULT_PATH REQUIRED)

configure_file(lit.site.cfg.py.in ${CMAKE_CURRENT_BINARY_DIR}/lit.site.cfg.py @ONLY)


# Each lit suite is a ctest entry; lit runs its files in parallel itself.
set(LUISA_LIT_SUITES ir passes codegen tools dsl)
foreach(suite ${LUISA_LIT_SUITES})
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/${suite})
  add_test(NAME lit.${suite}
    COMMAND ${Python3_EXECUTABLE} ${LUISA_LIT} -sv ${CMAKE_CURRENT_BINARY_DIR}/${suite})
  set_tests_properties(lit.${suite} PROPERTIES LABELS lit)
endforeach()

add_subdirectory(unit)
add_subdirectory(dsl)
add_subdirectory(conformance)
add_subdirectory(render)
add_subdirectory(vulkan)
