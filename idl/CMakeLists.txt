# Interface code generated at build time (docs/INTERFACES.md):
#   couav::msgs          DDS types of couav.idl, by fastddsgen (type + PubSubType classes)
#   couav::control_proto gRPC control services of control.proto, by protoc + grpc_cpp_plugin
# Generated code is not ours: it is compiled without couav::warnings and its include directory
# is SYSTEM, so our warning flags never fire on it.
find_program(COUAV_FASTDDSGEN fastddsgen REQUIRED)
set(couav_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)

# --- DDS types ---------------------------------------------------------------------------------
set(couav_msgs_dir ${couav_gen_dir}/couav/msg)
set(couav_msgs_generated
  ${couav_msgs_dir}/couav.h ${couav_msgs_dir}/couav.cxx
  ${couav_msgs_dir}/couavPubSubTypes.h ${couav_msgs_dir}/couavPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${couav_msgs_generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${couav_msgs_dir}
  COMMAND ${COUAV_FASTDDSGEN} -replace -d ${couav_msgs_dir} -I ${CMAKE_CURRENT_SOURCE_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/couav.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/couav.idl
  COMMENT "fastddsgen couav.idl"
  VERBATIM)
add_library(couav_msgs ${couav_msgs_generated})
add_library(couav::msgs ALIAS couav_msgs)
target_include_directories(couav_msgs SYSTEM PUBLIC ${couav_gen_dir})
target_link_libraries(couav_msgs PUBLIC fastrtps fastcdr)

# --- gRPC control services ---------------------------------------------------------------------
set(couav_control_dir ${couav_gen_dir}/couav/control)
set(couav_control_generated
  ${couav_control_dir}/control.pb.h ${couav_control_dir}/control.pb.cc
  ${couav_control_dir}/control.grpc.pb.h ${couav_control_dir}/control.grpc.pb.cc)
add_custom_command(
  OUTPUT ${couav_control_generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${couav_control_dir}
  COMMAND protobuf::protoc -I ${CMAKE_CURRENT_SOURCE_DIR}
          --cpp_out=${couav_control_dir} --grpc_out=${couav_control_dir}
          --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
          ${CMAKE_CURRENT_SOURCE_DIR}/control.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/control.proto
  COMMENT "protoc + grpc_cpp_plugin control.proto"
  VERBATIM)
add_library(couav_control_proto ${couav_control_generated})
add_library(couav::control_proto ALIAS couav_control_proto)
target_include_directories(couav_control_proto SYSTEM PUBLIC ${couav_gen_dir})
target_link_libraries(couav_control_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)

# --- Python stubs of the control services (clients/python) ------------------------------------
# control_pb2.py and control_pb2_grpc.py for Debian's python3-grpcio and python3-protobuf, by
# protoc and grpc_python_plugin (protobuf-compiler-grpc), into <build>/clients/python.
find_program(COUAV_GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
set(couav_python_dir ${CMAKE_BINARY_DIR}/clients/python)
add_custom_command(
  OUTPUT ${couav_python_dir}/control_pb2.py ${couav_python_dir}/control_pb2_grpc.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${couav_python_dir}
  COMMAND protobuf::protoc -I ${CMAKE_CURRENT_SOURCE_DIR}
          --python_out=${couav_python_dir} --grpc_out=${couav_python_dir}
          --plugin=protoc-gen-grpc=${COUAV_GRPC_PYTHON_PLUGIN}
          ${CMAKE_CURRENT_SOURCE_DIR}/control.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/control.proto
  COMMENT "protoc + grpc_python_plugin control.proto"
  VERBATIM)
add_custom_target(couav_python_stubs ALL
  DEPENDS ${couav_python_dir}/control_pb2.py ${couav_python_dir}/control_pb2_grpc.py)
