# Benchmarks: programs that time stages on realistic inputs and print (and write as JSON) what they
# measured. Not tests: they assert nothing.

# The bend step: CPU reference and GPU solvers over a synthetic shot (fem_gpu/README.md).
add_executable(fem_bench fem_bench.cpp)
target_link_libraries(fem_bench PRIVATE stickbend_fem_gpu stickbend_fem_synthetic stickbend_synth CLI11::CLI11 stickbend_warnings)
