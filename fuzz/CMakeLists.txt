# libFuzzer targets (issue 12), built when MPPI_FUZZ=ON with clang: the whole project is then
# compiled with ASan and UBSan (top-level CMakeLists), these with -fsanitize=fuzzer as well.
# scripts/fuzz.sh configures, builds and runs them on the corpus in fuzz/corpus/.
foreach(target control_request primitive_request primitive_json)
  add_executable(${target}_fuzz ${target}_fuzz.cpp)
  target_compile_options(${target}_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(${target}_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(control_request_fuzz PRIVATE mppi::service)
target_link_libraries(primitive_request_fuzz PRIVATE mppi::service mppi::client mppi::test_support)
target_link_libraries(primitive_json_fuzz PRIVATE mppi::db)
