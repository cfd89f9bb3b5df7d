# splatcast::proto — C++ code generated from the one schema in this folder: the model manifest
# (model.proto) and the wire protocol with its gRPC services (session.proto).
add_compile_options(${SPLATCAST_SANITIZE_IO_OPTIONS})
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen_dir}/splatcast)
set(gen_srcs)
foreach(stem model session)
  set(p ${CMAKE_CURRENT_SOURCE_DIR}/splatcast/${stem}.proto)
  add_custom_command(
    OUTPUT ${gen_dir}/splatcast/${stem}.pb.cc ${gen_dir}/splatcast/${stem}.pb.h
    COMMAND protobuf::protoc --cpp_out=${gen_dir} -I ${CMAKE_CURRENT_SOURCE_DIR} ${p}
    DEPENDS ${p} protobuf::protoc
    COMMENT "protoc ${stem}.proto")
  list(APPEND gen_srcs ${gen_dir}/splatcast/${stem}.pb.cc)
endforeach()
add_library(splatcast_proto STATIC ${gen_srcs})
target_include_directories(splatcast_proto SYSTEM PUBLIC ${gen_dir})
target_link_libraries(splatcast_proto PUBLIC protobuf::libprotobuf)
set_target_properties(splatcast_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(splatcast::proto ALIAS splatcast_proto)

# splatcast::proto_grpc — the gRPC stubs and service bases of session.proto.
set(grpc_cc ${gen_dir}/splatcast/session.grpc.pb.cc)
add_custom_command(
  OUTPUT ${grpc_cc} ${gen_dir}/splatcast/session.grpc.pb.h
  COMMAND protobuf::protoc --grpc_out=${gen_dir} --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
          -I ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/splatcast/session.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/splatcast/session.proto protobuf::protoc
  COMMENT "grpc_cpp_plugin session.proto")
add_library(splatcast_proto_grpc STATIC ${grpc_cc})
target_link_libraries(splatcast_proto_grpc PUBLIC splatcast_proto gRPC::grpc++)
add_library(splatcast::proto_grpc ALIAS splatcast_proto_grpc)
