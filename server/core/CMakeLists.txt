# Pure model: dynamics, costs, noise, weights. Header-only host+device code plus a small host part.
add_library(mppi_core STATIC drone_model.cpp waypoint_progress.cpp)
add_library(mppi::core ALIAS mppi_core)
target_include_directories(mppi_core PUBLIC ${PROJECT_SOURCE_DIR}/server)
target_link_libraries(mppi_core PRIVATE Eigen3::Eigen mppi_warnings)
# -fno-math-errno lets sqrtf/logf inline and the rollout loop vectorize; no other IEEE rule bends.
target_compile_options(mppi_core PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno>)
