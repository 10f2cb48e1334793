# povstream::proto — the wire schema, generated C++.
protobuf_generate_cpp(POVSTREAM_PROTO_SRCS POVSTREAM_PROTO_HDRS povstream.proto)
add_library(povstream_proto STATIC ${POVSTREAM_PROTO_SRCS} ${POVSTREAM_PROTO_HDRS})
add_library(povstream::proto ALIAS povstream_proto)
set_target_properties(povstream_proto PROPERTIES EXPORT_NAME proto)
target_include_directories(povstream_proto PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
target_link_libraries(povstream_proto PUBLIC protobuf::libprotobuf)
target_compile_options(povstream_proto PRIVATE -Wno-unused-parameter)

# povstream::cell_mask — the CellField mask codec (encode in the adaptor, decode in the server).
add_library(povstream_cell_mask STATIC src/cell_mask.cpp)
add_library(povstream::cell_mask ALIAS povstream_cell_mask)
set_target_properties(povstream_cell_mask PROPERTIES EXPORT_NAME cell_mask)
target_include_directories(povstream_cell_mask PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(povstream_cell_mask PUBLIC povstream_proto)
