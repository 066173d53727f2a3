# Benchmarks print tables; they are not tests (speed targets are never asserted in ctest).
add_executable(mppi_iteration_bench mppi_iteration_bench.cpp)
target_link_libraries(mppi_iteration_bench PRIVATE mppi::optimizer benchmark::benchmark mppi_warnings mppi_cpu_arch)

add_executable(grpc_roundtrip_bench grpc_roundtrip_bench.cpp)
target_link_libraries(grpc_roundtrip_bench PRIVATE mppi::test_support mppi::service mppi::sim CLI11::CLI11 mppi_warnings)

if(MPPI_HAVE_CUDA)
  add_library(mppi_cuda_floor STATIC cuda_floor.cu)
  set_target_properties(mppi_cuda_floor PROPERTIES CUDA_ARCHITECTURES "${CMAKE_CUDA_ARCHITECTURES}")
  target_link_libraries(mppi_cuda_floor PUBLIC mppi::core CUDA::cudart_static)
  if(MPPI_CUDA_FAST_MATH)  # the floor's chain runs the same arithmetic as the backend
    target_compile_options(mppi_cuda_floor PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--use_fast_math>)
    target_compile_definitions(mppi_cuda_floor PRIVATE MPPI_CUDA_FAST_MATH=1)  # nvcc defines no macro for it
  endif()
  add_executable(cuda_iteration_bench cuda_iteration_bench.cpp)
  target_link_libraries(cuda_iteration_bench PRIVATE mppi::optimizer mppi_cuda_floor CLI11::CLI11 mppi_warnings)

  add_executable(fleet_bench fleet_bench.cpp)
  target_link_libraries(fleet_bench PRIVATE mppi::test_support mppi::service mppi::sim CLI11::CLI11 mppi_warnings)
endif()

add_executable(db_bench db_bench.cpp)
target_link_libraries(db_bench PRIVATE mppi::test_support mppi::service mppi::client CLI11::CLI11 mppi_warnings)

# Time-optimal solver (issue 5): primitive solve-time distribution and the split-S reference.
add_executable(trajopt_bench trajopt_bench.cpp)
target_link_libraries(trajopt_bench PRIVATE mppi_generator CLI11::CLI11 mppi_warnings)

# Issue 11's density study: Alg. 6's miss at w3 and query latency against the number of primitives.
add_executable(db_density_bench db_density_bench.cpp)
target_link_libraries(db_density_bench PRIVATE mppi::db mppi::client CLI11::CLI11 mppi_warnings)
