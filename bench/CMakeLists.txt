# Benchmarks print tables; they are not tests (speed targets are never asserted in ctest).
add_executable(mppi_iteration_bench mppi_iteration_bench.cpp)
target_link_libraries(mppi_iteration_bench PRIVATE mppi::optimizer benchmark::benchmark mppi_warnings mppi_cpu_arch)

add_executable(grpc_roundtrip_bench grpc_roundtrip_bench.cpp)
target_link_libraries(grpc_roundtrip_bench PRIVATE mppi::service mppi::sim CLI11::CLI11 mppi_warnings)
