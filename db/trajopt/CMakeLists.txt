# The time-optimal solver (issue 5): multiple shooting of the core model on IPOPT.
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
add_library(mppi_trajopt STATIC time_optimal_solver.cpp solution_checks.cpp point_mass_bound.cpp split_s_track.cpp)
add_library(mppi::trajopt ALIAS mppi_trajopt)
target_link_libraries(mppi_trajopt PUBLIC mppi::core Eigen3::Eigen PkgConfig::IPOPT PRIVATE mppi_warnings mppi_cpu_arch)
