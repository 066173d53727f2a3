# The Python client (issue 16): stubs generated with this build's protoc and grpc_python_plugin
# into build/client/python/ (a package `mppi.v1`), beside the typed wrapper `mppi_client`.
# Use with Debian's python3-grpcio and python3-protobuf: PYTHONPATH=build/client/python.
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(NOT GRPC_PYTHON_PLUGIN)
  message(STATUS "grpc_python_plugin not found: no Python client")
  return()
endif()
set(py_dir ${CMAKE_CURRENT_BINARY_DIR})
set(protos ${PROJECT_SOURCE_DIR}/proto/mppi/v1/control.proto ${PROJECT_SOURCE_DIR}/proto/mppi/v1/primitives.proto)
set(py_outputs)
foreach(proto ${protos})
  get_filename_component(name ${proto} NAME_WE)
  list(APPEND py_outputs ${py_dir}/mppi/v1/${name}_pb2.py ${py_dir}/mppi/v1/${name}_pb2_grpc.py)
  add_custom_command(
    OUTPUT ${py_dir}/mppi/v1/${name}_pb2.py ${py_dir}/mppi/v1/${name}_pb2_grpc.py
    COMMAND protobuf::protoc --proto_path=${PROJECT_SOURCE_DIR}/proto --python_out=${py_dir} --grpc_out=${py_dir}
            --plugin=protoc-gen-grpc=${GRPC_PYTHON_PLUGIN} ${proto}
    DEPENDS ${proto}
    COMMENT "protoc ${name}.proto (Python)")
endforeach()
set(wrapper ${CMAKE_CURRENT_SOURCE_DIR}/mppi_client/__init__.py)
add_custom_command(
  OUTPUT ${py_dir}/mppi/__init__.py ${py_dir}/mppi/v1/__init__.py ${py_dir}/mppi_client/__init__.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${py_dir}/mppi/v1 ${py_dir}/mppi_client
  COMMAND ${CMAKE_COMMAND} -E touch ${py_dir}/mppi/__init__.py ${py_dir}/mppi/v1/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${wrapper} ${py_dir}/mppi_client/__init__.py
  DEPENDS ${wrapper})
add_custom_target(mppi_python_client ALL DEPENDS ${py_outputs} ${py_dir}/mppi/__init__.py ${py_dir}/mppi_client/__init__.py)
