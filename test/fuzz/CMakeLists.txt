# libFuzzer target over the parser, the verifier and the bytecode reader.
# Built only with LUISA_BUILD_FUZZERS=ON and clang (scripts/fuzz.sh does both).
add_executable(luisa-ir-fuzzer ParserFuzzer.cpp)
target_link_libraries(luisa-ir-fuzzer PRIVATE LuisaIR luisa_compile_options)
target_link_options(luisa-ir-fuzzer PRIVATE -fsanitize=fuzzer)

# libFuzzer target over the scene-file reader and the plugins it creates.
add_executable(luisa-scene-fuzzer SceneFuzzer.cpp)
target_link_libraries(luisa-scene-fuzzer PRIVATE LuisaRender luisa_compile_options)
target_link_options(luisa-scene-fuzzer PRIVATE -fsanitize=fuzzer)
