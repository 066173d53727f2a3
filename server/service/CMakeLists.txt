add_library(mppi_service STATIC
  log.cpp
  proto_conversion.cpp
  service_metrics.cpp
  backend_registry.cpp
  control_session.cpp
  control_service.cpp
  primitive_service.cpp)
add_library(mppi::service ALIAS mppi_service)
target_link_libraries(mppi_service
  PUBLIC mppi::optimizer mppi::db mppi::proto prometheus-cpp::core
  PRIVATE mppi_warnings)

