# The primitive database: schema, import, bin index (Alg. 4), queries (Alg. 5-6), mppi-db.
add_subdirectory(trajopt)
add_library(mppi_db STATIC course_flight.cpp resampling.cpp schema.cpp primitive_store.cpp primitive_index.cpp primitive_json.cpp
            primitive_merge.cpp)
add_library(mppi::db ALIAS mppi_db)

target_link_libraries(mppi_db PUBLIC mppi::core SQLiteCpp SQLite::SQLite3 PRIVATE nlohmann_json::nlohmann_json mppi_warnings mppi_cpu_arch)

# Alg. 3: the generator that fills the database with solved primitives.
add_library(mppi_generator STATIC primitive_generator.cpp track_seeding.cpp seeding_process.cpp)
target_link_libraries(mppi_generator PUBLIC mppi::db mppi::trajopt PRIVATE mppi_warnings mppi_cpu_arch)

add_executable(mppi-db mppi_db_main.cpp)
target_link_libraries(mppi-db PRIVATE mppi::db mppi_generator CLI11::CLI11 mppi_warnings)
# The closest-state scans of the query are `omp simd` loops (no OpenMP runtime is used).
set_source_files_properties(primitive_index.cpp PROPERTIES COMPILE_OPTIONS "-fopenmp-simd")
