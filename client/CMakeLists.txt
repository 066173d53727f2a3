add_library(mppi_client STATIC control_client.cpp failover_session.cpp mission_client.cpp flight_meta.cpp)
add_library(mppi::client ALIAS mppi_client)
target_link_libraries(mppi_client PUBLIC mppi::core mppi::wire mppi::proto gRPC::grpc++ Threads::Threads CLI11::CLI11 PRIVATE
                                                                                                          nlohmann_json::nlohmann_json mppi_warnings)

add_executable(mppi-replay replay_main.cpp)
target_link_libraries(mppi-replay PRIVATE mppi::client mppi::settings_flags CLI11::CLI11 mppi_warnings)
add_subdirectory(python)
