# One proto library target, linked by the server and every client.
set(MPPI_PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/mppi/v1/control.proto ${CMAKE_CURRENT_SOURCE_DIR}/mppi/v1/primitives.proto)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR})
set(gen_srcs)
foreach(proto ${MPPI_PROTOS})
  get_filename_component(name ${proto} NAME_WE)
  set(out ${gen_dir}/mppi/v1/${name})
  add_custom_command(
    OUTPUT ${out}.pb.cc ${out}.pb.h ${out}.grpc.pb.cc ${out}.grpc.pb.h
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${gen_dir} --grpc_out=${gen_dir}
      --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${proto}
    DEPENDS ${proto}
    COMMENT "protoc ${name}.proto")
  list(APPEND gen_srcs ${out}.pb.cc ${out}.grpc.pb.cc)
endforeach()
add_library(mppi_proto STATIC ${gen_srcs})
add_library(mppi::proto ALIAS mppi_proto)
target_include_directories(mppi_proto PUBLIC ${gen_dir})
target_link_libraries(mppi_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
add_subdirectory(wire)
