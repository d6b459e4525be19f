# Compiler flags shared by every Luisa target.

add_library(luisa_compile_options INTERFACE)

if(CMAKE_CXX_COMPILER_ID MATCHES "Clang|GNU")
  target_compile_options(luisa_compile_options INTERFACE
    -Wall -Wextra -Wno-unused-parameter
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  if(LUISA_WARNINGS_AS_ERRORS)
    target_compile_options(luisa_compile_options INTERFACE -Werror)
  endif()
endif()

# Optimized builds keep our assertions: they are cheap and they guard invariants the
# verifier relies on. LLVM's own ABI does not depend on NDEBUG
# (LLVM_ENABLE_ABI_BREAKING_CHECKS is fixed when LLVM is built).
if(LUISA_ENABLE_ASSERTIONS)
  foreach(flags_var CMAKE_CXX_FLAGS_RELEASE CMAKE_CXX_FLAGS_RELWITHDEBINFO
                    CMAKE_CXX_FLAGS_MINSIZEREL)
    string(REGEX REPLACE "(^| )[/-]D *NDEBUG($| )" " " ${flags_var} "${${flags_var}}")
  endforeach()
endif()

# Link with lld when the compiler is clang and lld is present: links against the
# large libMLIR.so / libLLVM.so are several times faster.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  find_program(LUISA_LLD NAMES ld.lld-19 ld.lld)
  if(LUISA_LLD)
    target_link_options(luisa_compile_options INTERFACE "--ld-path=${LUISA_LLD}")
  endif()
endif()
