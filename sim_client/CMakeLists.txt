add_library(mppi_sim STATIC flight_stats.cpp flight_runner.cpp airframe.cpp realistic_plant.cpp disturbances.cpp
                     plant_options.cpp fleet_drone.cpp fleet_reactors.cpp interrupt.cpp)
add_library(mppi::sim ALIAS mppi_sim)
add_library(mppi_plant_flags STATIC plant_flags.cpp)
target_link_libraries(mppi_plant_flags PUBLIC mppi::sim CLI11::CLI11 PRIVATE mppi_warnings)
target_link_libraries(mppi_sim PUBLIC mppi::core mppi::client Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json mppi_warnings)

add_executable(mppi-sim main.cpp)
target_link_libraries(mppi-sim PRIVATE mppi::sim mppi_plant_flags mppi::settings_flags CLI11::CLI11 mppi_warnings)

# The thesis's experiments (Tables 5.3-5.5) as one command; the time-optimal column comes from
# db/trajopt, the same solver as the primitive generator.
add_library(mppi_experiment STATIC experiment.cpp)
add_library(mppi::experiment ALIAS mppi_experiment)
target_link_libraries(mppi_experiment PUBLIC mppi::sim PRIVATE mppi_warnings)
add_executable(mppi-experiment experiment_main.cpp)
target_link_libraries(mppi-experiment PRIVATE mppi_experiment mppi_plant_flags mppi::trajopt mppi::settings_flags CLI11::CLI11 mppi_warnings)

# A load generator for a running server: drones from several processes, pinned apart (issue 14).
find_package(CURL REQUIRED)
add_executable(mppi-fleet fleet_main.cpp)
target_link_libraries(mppi-fleet PRIVATE mppi::sim CURL::libcurl CLI11::CLI11 mppi_warnings)

# mppi-plot (Python + Debian's matplotlib): beside the other executables in the build tree, so
# that mppi-experiment finds it next to itself.
configure_file(mppi-plot ${CMAKE_CURRENT_BINARY_DIR}/mppi-plot COPYONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
