# Benchmarks: built with the project, run only by the scripts in bench/.
find_package(benchmark REQUIRED)
add_executable(luisa-bench-dsl dsl_recording.cpp)
target_link_libraries(luisa-bench-dsl PRIVATE LuisaDSL luisa_compile_options benchmark::benchmark)

find_package(TBB REQUIRED CONFIG)
add_executable(luisa-bench-runtime runtime_backends.cpp)
target_link_libraries(luisa-bench-runtime PRIVATE
  LuisaDSL LuisaRuntime luisa_compile_options benchmark::benchmark TBB::tbb)
# The C++ baselines are the "same loop in plain C++ at -O3".
target_compile_options(luisa-bench-runtime PRIVATE -O3)

add_executable(luisa-bench-passes passes.cpp)
target_link_libraries(luisa-bench-passes PRIVATE
  LuisaDSL LuisaRuntime LuisaPasses LuisaIR luisa_compile_options)

add_executable(luisa-bench-scheduling scheduling.cpp)
target_link_libraries(luisa-bench-scheduling PRIVATE
  LuisaDSL LuisaRuntime luisa_compile_options benchmark::benchmark)

# Mrays/s of accel queries on each backend beside Embree on the same rays.
find_package(embree 3 REQUIRED CONFIG)
add_executable(luisa-bench-rays raytracing.cpp)
target_link_libraries(luisa-bench-rays PRIVATE
  LuisaDSL LuisaRuntime luisa_compile_options embree TBB::tbb)
target_compile_options(luisa-bench-rays PRIVATE -O3)

# What reading a buffer through a bindless array costs, beside a plain argument.
add_executable(luisa-bench-bindless bindless.cpp)
target_link_libraries(luisa-bench-bindless PRIVATE
  LuisaDSL LuisaRuntime luisa_compile_options benchmark::benchmark)
