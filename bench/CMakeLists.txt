# Benchmarks: built with the project, run only by the scripts in bench/.
find_package(benchmark REQUIRED)
add_executable(luisa-bench-dsl dsl_recording.cpp)
target_link_libraries(luisa-bench-dsl PRIVATE LuisaDSL luisa_compile_options benchmark::benchmark)
