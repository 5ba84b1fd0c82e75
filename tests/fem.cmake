# Bend step (fem_gpu/; ctest -R Fem): the CPU co-rotational solver, checked against Euler-Bernoulli beam theory
# and against CalculiX on the same mesh (needs `ccx` on PATH; the test fails without it).
stickbend_add_test(fem_tests
  SOURCES
    ${CMAKE_CURRENT_LIST_DIR}/fem_solver_test.cpp
    ${CMAKE_CURRENT_LIST_DIR}/fem_euler_bernoulli_test.cpp
    ${CMAKE_CURRENT_LIST_DIR}/fem_calculix_test.cpp
  LIBS stickbend_fem stickbend_fem_calculix
  LABELS cpu)

# The GPU solver against the CPU reference (lavapipe with validation; skips without a Vulkan device).
stickbend_add_test(fem_gpu_tests
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/corotational_gpu_test.cpp
  LIBS stickbend_fem_gpu stickbend_fem_synthetic
  LABELS gpu)
