# The server's sources that decode and ingest what the wire brings, and the kinds' entries they ask:
# compiled into povstream::server and, alone, into the fuzz tree (fuzz/CMakeLists.txt). One list, so that
# a new kind's entry reaches both.
set(POVSTREAM_SERVER_INGEST_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/ack.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/decode.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/frame.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/frame_assembler.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/ingest.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/kinds.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/run.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/stages/cellfield_kind.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/stages/densfield_kind.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/stages/objects_kind.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/stages/surface_kind.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/stages/vectorfield_kind.cpp)
