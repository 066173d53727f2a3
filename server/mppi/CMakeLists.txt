add_library(mppi_optimizer STATIC
  mppi_settings.cpp
  linear_waypoint_reference.cpp
  thread_pool.cpp
  cpu_rollout_backend.cpp
  mppi_optimizer.cpp
  waypoint_controller.cpp)
add_library(mppi::optimizer ALIAS mppi_optimizer)
target_include_directories(mppi_optimizer PUBLIC ${PROJECT_SOURCE_DIR}/server)
target_link_libraries(mppi_optimizer PUBLIC mppi::core Threads::Threads PRIVATE mppi_warnings mppi_cpu_arch)
