# Tracks (Fig. 4.2 generator, JSON) stand alone: the primitive generator of mppi-db uses them too.
add_library(mppi_track STATIC track.cpp)
target_include_directories(mppi_track PUBLIC ${PROJECT_SOURCE_DIR}/sim_client)
target_link_libraries(mppi_track PUBLIC mppi::core PRIVATE nlohmann_json::nlohmann_json mppi_warnings)

add_library(mppi_sim STATIC flight_stats.cpp flight_runner.cpp)
add_library(mppi::sim ALIAS mppi_sim)
target_include_directories(mppi_sim PUBLIC ${PROJECT_SOURCE_DIR}/sim_client)
target_link_libraries(mppi_sim PUBLIC mppi::core mppi::client mppi_track PRIVATE nlohmann_json::nlohmann_json mppi_warnings)

add_executable(mppi-sim main.cpp)
target_link_libraries(mppi-sim PRIVATE mppi::sim CLI11::CLI11 mppi_warnings)
