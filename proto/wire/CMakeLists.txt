# proto <-> core conversion (no validation), linked by the service, the client library, the
# simulator, the replay tool, benches and tools.
add_library(mppi_wire STATIC wire.cpp settings_wire.cpp)
add_library(mppi::wire ALIAS mppi_wire)
target_link_libraries(mppi_wire PUBLIC mppi::core mppi::proto PRIVATE mppi_warnings)
