add_library(mppi_service STATIC admission.cpp token_auth.cpp
  log.cpp
  request_validation.cpp
  service_metrics.cpp
  backend_registry.cpp
  control_session.cpp
  control_service.cpp
  primitive_service.cpp
  mission_queue.cpp
  live_primitive_source.cpp
  plaintext_listener.cpp)
add_library(mppi::service ALIAS mppi_service)
target_link_libraries(mppi_service
  PUBLIC mppi::optimizer mppi::db mppi_generator mppi::wire prometheus-cpp::core
  PRIVATE mppi_warnings)

