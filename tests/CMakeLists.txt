include(GoogleTest)

function(mppi_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main mppi::test_support mppi_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

mppi_test(core_tests dynamics_test.cpp text_file_test.cpp data_files_test.cpp)
target_link_libraries(core_tests PRIVATE mppi::core)
target_sources(core_tests PRIVATE weights_test.cpp cost_terms_test.cpp noise_test.cpp settings_test.cpp
                                  settings_preset_test.cpp)
target_link_libraries(core_tests PRIVATE mppi::settings_flags)
target_compile_definitions(core_tests PRIVATE MPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

mppi_test(wire_tests wire_test.cpp)
target_link_libraries(wire_tests PRIVATE mppi::wire)

mppi_test(mppi_tests optimizer_test.cpp reference_test.cpp primitive_reference_test.cpp gpu_batcher_test.cpp
          course_flight_reference_test.cpp
          delay_compensator_test.cpp)
target_link_libraries(mppi_tests PRIVATE mppi::optimizer)
target_compile_definitions(mppi_tests PRIVATE MPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

mppi_test(service_tests service_test.cpp experiment_test.cpp admission_test.cpp)
target_link_libraries(service_tests PRIVATE mppi::service mppi::sim mppi::experiment)
target_sources(service_tests PRIVATE backend_registry_test.cpp)
target_compile_definitions(service_tests PRIVATE MPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Forks a helper process: a binary of its own, which has one thread when it does.
mppi_test(seeding_process_tests seeding_process_test.cpp)
target_link_libraries(seeding_process_tests PRIVATE mppi_generator)
mppi_test(mission_queue_tests mission_queue_test.cpp)
target_link_libraries(mission_queue_tests PRIVATE mppi::service)

add_test(NAME mission_prepare
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mission_prepare.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-sim>
          ${PROJECT_SOURCE_DIR}/data/primitives.db)

add_test(NAME flight_integration
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/flight_integration.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-sim>)
set_tests_properties(flight_integration PROPERTIES TIMEOUT 300 LABELS integration)

add_test(NAME close_tracking
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/close_tracking.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-sim>)
set_tests_properties(close_tracking PROPERTIES TIMEOUT 300 LABELS integration)

add_test(NAME tls_integration
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tls_integration.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-sim>)
set_tests_properties(tls_integration PROPERTIES TIMEOUT 300 LABELS integration)
add_test(NAME listener_survival
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/listener_survival.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-sim>)
set_tests_properties(listener_survival PROPERTIES TIMEOUT 300 LABELS integration)
add_test(NAME shutdown_mid_solve
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/shutdown_mid_solve.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-sim>
          ${PROJECT_SOURCE_DIR}/data/tracks/obstacles-slalom.json)
set_tests_properties(shutdown_mid_solve PROPERTIES TIMEOUT 300 LABELS integration)

# GPU tests build everywhere and skip themselves without a device.
mppi_test(gpu_tests gpu_parity_test.cpp)
target_link_libraries(gpu_tests PRIVATE mppi::service mppi::sim)
target_compile_definitions(gpu_tests PRIVATE MPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

mppi_test(db_tests db_test.cpp)
target_link_libraries(db_tests PRIVATE mppi::db)

# The time-optimal solver; the split-S reference runs on its own, labelled slow (still in CI).
add_executable(trajopt_tests trajopt_test.cpp point_mass_bound_test.cpp keep_out_test.cpp)
target_link_libraries(trajopt_tests PRIVATE mppi_generator GTest::gtest_main mppi::test_support mppi_warnings)
gtest_discover_tests(trajopt_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-TimeOptimalSlow.*")
add_test(NAME TimeOptimalSlow.SplitS COMMAND trajopt_tests --gtest_filter=TimeOptimalSlow.*)
set_tests_properties(TimeOptimalSlow.SplitS PROPERTIES LABELS slow TIMEOUT 600)

mppi_test(primitive_service_tests primitive_service_test.cpp)
target_link_libraries(primitive_service_tests PRIVATE mppi::service mppi::client)

add_executable(make_synthetic_primitives make_synthetic_primitives.cpp)
target_link_libraries(make_synthetic_primitives PRIVATE mppi::db mppi::test_support CLI11::CLI11 nlohmann_json::nlohmann_json mppi_warnings)
add_test(NAME db_integration
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/db_integration.sh $<TARGET_FILE:mppi-db> $<TARGET_FILE:make_synthetic_primitives>
          $<TARGET_FILE:mppi-server>)
set_tests_properties(db_integration PROPERTIES TIMEOUT 300 LABELS integration)

add_test(NAME prometheus_scrape
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/prometheus_scrape.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-sim>)
set_tests_properties(prometheus_scrape PROPERTIES TIMEOUT 120 LABELS integration)

add_test(NAME generator_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/generator_resume.sh $<TARGET_FILE:mppi-db>)
set_tests_properties(generator_resume PROPERTIES TIMEOUT 300 LABELS integration)

# mppi-db solve on a track of one's own: per-segment times, CSV, import-format JSON, --import.
add_test(NAME solve_command COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/solve_command.sh $<TARGET_FILE:mppi-db>)
set_tests_properties(solve_command PROPERTIES TIMEOUT 300 LABELS integration)

# mppi-db seed: primitives for one course, found again by Alg. 6; reruns skip; bad input refused.
add_test(NAME seed_command COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/seed_command.sh $<TARGET_FILE:mppi-db>
                                    ${PROJECT_SOURCE_DIR}/data/primitives.db)
set_tests_properties(seed_command PROPERTIES TIMEOUT 300 LABELS integration)

# Generation as a Slurm job array on a one-node cluster started by the test (skips without Slurm).
add_test(NAME slurm_generation COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_generation.sh $<TARGET_FILE:mppi-db>)
set_tests_properties(slurm_generation PROPERTIES TIMEOUT 300 LABELS integration SKIP_RETURN_CODE 77)

# Three servers behind one name, one killed mid-flight: its drones resume on the others.
add_test(NAME failover_integration
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/failover_integration.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-experiment>)
set_tests_properties(failover_integration PROPERTIES TIMEOUT 300 LABELS integration)

# The load generator: drones from several processes against a real server, every step accounted.
add_test(NAME fleet_load COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fleet_load.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-fleet>)
set_tests_properties(fleet_load PROPERTIES TIMEOUT 120 LABELS integration)

# The Python client against a real server (Debian's python3-grpcio; skips without it).
if(TARGET mppi_python_client)
  add_test(NAME python_client
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py $<TARGET_FILE:mppi-server>
            ${PROJECT_BINARY_DIR}/client/python ${PROJECT_SOURCE_DIR}/client/python/examples
            ${PROJECT_SOURCE_DIR}/data/primitives.db)
  set_tests_properties(python_client PROPERTIES TIMEOUT 300 LABELS integration SKIP_RETURN_CODE 77)
endif()

# The Prometheus config and alert rules as Prometheus itself reads them (Debian's prometheus).
find_program(PROMTOOL promtool)
if(PROMTOOL)
  add_test(NAME prometheus_rules COMMAND ${PROMTOOL} check config ${PROJECT_SOURCE_DIR}/deploy/prometheus/prometheus.yml)
  add_test(NAME prometheus_alert_rules COMMAND ${PROMTOOL} check rules ${PROJECT_SOURCE_DIR}/deploy/prometheus/mppi_rules.yml)
  set_tests_properties(prometheus_rules prometheus_alert_rules PROPERTIES TIMEOUT 60)
endif()
# The dashboards and rules name only metrics the server exports, and show every one.
add_test(NAME metric_names COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/metric_names_check.py
                                   $<TARGET_FILE:mppi-server> ${PROJECT_SOURCE_DIR}/deploy)
set_tests_properties(metric_names PROPERTIES TIMEOUT 60)
# The Prometheus console, served by Prometheus scraping a real server, in headless Chromium
# (skips without prometheus or chromium); the screenshot stays in build/tests/.
add_test(NAME prometheus_console
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/prometheus_console_test.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-fleet>
          $<TARGET_FILE:mppi-sim> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/prometheus-console.png)
set_tests_properties(prometheus_console PROPERTIES TIMEOUT 300 LABELS integration)

# deploy/k8s against the Kubernetes API types and the tools' own flags (Debian's python3, not a venv's).
add_test(NAME k8s_manifests
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/k8s_manifests_check.py ${PROJECT_SOURCE_DIR}/deploy/k8s
          $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-db>)
set_tests_properties(k8s_manifests PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77)

mppi_test(sim_tests flight_crash_test.cpp)
target_link_libraries(sim_tests PRIVATE mppi::sim)
target_sources(sim_tests PRIVATE realistic_plant_test.cpp plant_flags_test.cpp)
target_link_libraries(sim_tests PRIVATE mppi_plant_flags)
target_compile_definitions(sim_tests PRIVATE MPPI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# mppi-plot on a flight and an experiment flown here (Debian's matplotlib; skips without it).
add_test(NAME plots COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.sh $<TARGET_FILE:mppi-server> $<TARGET_FILE:mppi-sim>
                            $<TARGET_FILE:mppi-experiment> ${PROJECT_BINARY_DIR}/sim_client/mppi-plot
                            ${PROJECT_SOURCE_DIR}/data/tracks/obstacles-pillar.json)
set_tests_properties(plots PROPERTIES TIMEOUT 300 LABELS integration)

# The CPU container image built with podman and flown against (skips without podman/debootstrap;
# the image build compiles the server again: minutes).
add_test(NAME container COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/container_test.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:mppi-sim>)
set_tests_properties(container PROPERTIES TIMEOUT 2400 LABELS "integration;container")
