include(GoogleTest)

function(mppi_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE GTest::gtest_main mppi_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

mppi_test(core_tests dynamics_test.cpp)
target_link_libraries(core_tests PRIVATE mppi::core)
