# splatcast::proto — C++ code generated from the one schema in this folder.
set(SPLATCAST_PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/splatcast/model.proto)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen_dir}/splatcast)
set(gen_srcs)
foreach(p ${SPLATCAST_PROTOS})
  get_filename_component(stem ${p} NAME_WE)
  set(cc ${gen_dir}/splatcast/${stem}.pb.cc)
  set(h ${gen_dir}/splatcast/${stem}.pb.h)
  add_custom_command(
    OUTPUT ${cc} ${h}
    COMMAND protobuf::protoc --cpp_out=${gen_dir} -I ${CMAKE_CURRENT_SOURCE_DIR} ${p}
    DEPENDS ${p} protobuf::protoc
    COMMENT "protoc ${stem}.proto")
  list(APPEND gen_srcs ${cc})
endforeach()
add_library(splatcast_proto STATIC ${gen_srcs})
target_include_directories(splatcast_proto SYSTEM PUBLIC ${gen_dir})
target_link_libraries(splatcast_proto PUBLIC protobuf::libprotobuf)
set_target_properties(splatcast_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(splatcast::proto ALIAS splatcast_proto)
