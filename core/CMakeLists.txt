# The foundation every part shares: state, dynamics (Eq. 2.10-2.19), RK4, cost terms, noise,
# weights, drone presets, waypoint progress, track generation (Fig. 4.2). Header-only
# host+device code plus a small host part; no gRPC, SQLite or CUDA headers.
add_library(mppi_core STATIC drone_model.cpp mppi_settings.cpp preset_settings.cpp waypoint_progress.cpp track.cpp
                      text_file.cpp data_files.cpp)
add_library(mppi::core ALIAS mppi_core)
# One include root for the whole project: every include is written from the repository root.
target_include_directories(mppi_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mppi_core PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json mppi_warnings)
# -fno-math-errno lets sqrtf/logf inline and the rollout loop vectorize; no other IEEE rule bends.
target_compile_options(mppi_core PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno>)
# The shipped data/ of this checkout, the last place core::shippedDataFile looks.
set_source_files_properties(data_files.cpp PROPERTIES COMPILE_DEFINITIONS MPPI_CHECKOUT_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
configure_file(version.hpp.in ${PROJECT_BINARY_DIR}/generated/core/version.hpp @ONLY)
target_include_directories(mppi_core PUBLIC ${PROJECT_BINARY_DIR}/generated)

# Flags for every controller setting (server defaults, simulator overrides), kept out of
# mppi_core so that the foundation does not depend on a command-line library.
add_library(mppi_settings_flags STATIC settings_flags.cpp)
add_library(mppi::settings_flags ALIAS mppi_settings_flags)
target_link_libraries(mppi_settings_flags PUBLIC mppi::core CLI11::CLI11 PRIVATE mppi_warnings)
