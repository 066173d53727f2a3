# Test support shared by tests and benchmarks (header-only): the in-process loopback gRPC
# server, factories for test objects, synthetic primitives.
add_library(mppi_test_support INTERFACE)
add_library(mppi::test_support ALIAS mppi_test_support)
target_link_libraries(mppi_test_support INTERFACE mppi::core gRPC::grpc++)
