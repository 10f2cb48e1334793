# povstream::proto — the wire schema, generated C++.
protobuf_generate_cpp(POVSTREAM_PROTO_SRCS POVSTREAM_PROTO_HDRS povstream.proto)
add_library(povstream_proto STATIC ${POVSTREAM_PROTO_SRCS} ${POVSTREAM_PROTO_HDRS})
add_library(povstream::proto ALIAS povstream_proto)
set_target_properties(povstream_proto PROPERTIES EXPORT_NAME proto)
target_include_directories(povstream_proto PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
target_link_libraries(povstream_proto PUBLIC protobuf::libprotobuf)
target_compile_options(povstream_proto PRIVATE -Wno-unused-parameter)

# povstream::cell_mask — what adaptor and server share beyond the schema: the CellField mask codec (encode
# in the adaptor, decode in the server) and the object record's rules (the adaptor checks its objects with
# them, the server the records it reads).
add_library(povstream_cell_mask STATIC src/cell_mask.cpp src/object_record.cpp)
add_library(povstream::cell_mask ALIAS povstream_cell_mask)
set_target_properties(povstream_cell_mask PROPERTIES EXPORT_NAME cell_mask)
target_include_directories(povstream_cell_mask PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(povstream_cell_mask PUBLIC povstream_proto)

# povstream::wire_layout — the record layout's header alone (offsets, shape numbers and names), for code
# that draws objects but never touches the wire (scene): no protobuf, nothing to link.
add_library(povstream_wire_layout INTERFACE)
add_library(povstream::wire_layout ALIAS povstream_wire_layout)
target_include_directories(povstream_wire_layout INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
