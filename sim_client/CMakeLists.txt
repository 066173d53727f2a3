add_library(mppi_sim STATIC flight_stats.cpp flight_runner.cpp)
add_library(mppi::sim ALIAS mppi_sim)
target_link_libraries(mppi_sim PUBLIC mppi::core mppi::client PRIVATE nlohmann_json::nlohmann_json mppi_warnings)

add_executable(mppi-sim main.cpp)
target_link_libraries(mppi-sim PRIVATE mppi::sim mppi::settings_flags CLI11::CLI11 mppi_warnings)
