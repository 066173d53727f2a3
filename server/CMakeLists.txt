add_subdirectory(mppi)
add_subdirectory(service)

add_executable(mppi-server main.cpp)
target_link_libraries(mppi-server PRIVATE mppi::service gRPC::grpc++_reflection prometheus-cpp::pull mppi::settings_flags CLI11::CLI11 mppi_warnings)
