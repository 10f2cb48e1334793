# povstream::config — the waLBerla parameter-file syntax and the typed povray block.
# Standard library only: the adaptor links it into every solver rank, the server into its scene writer.
add_library(povstream_config
  src/lexer.cpp          # characters, comments, strings, raw values up to ';'
  src/walberla_comments.cpp  # refuses files that waLBerla's line-by-line comment filter reads otherwise
  src/endpoint.cpp       # tcp:host:5555 -> tcp://host:5555 (the form a parameter file can hold)
  src/parser.cpp         # statements and nested blocks
  src/expression.cpp     # numbers, vectors, ranges, L, 'domainX' arithmetic
  src/vocabulary.cpp     # known names per block, "did you mean"
  src/keys.cpp           # one key's value typed, with its name and place in errors
  src/povray_config.cpp  # typing of the povray block, find_domain, CellBox
  src/vectorfield.cpp    # the VectorField block: its box, sample lattice, glyphs and streamline seeds
  src/resources.cpp      # resource files looked up as the adaptor and POV-Ray will
  src/describe.cpp       # the `povstream check` summary
  src/curve_keys.cpp     # CURVE key files and allow-lists (povstream keygen, serve --key/--allow, client_key)
  src/excerpt.cpp        # user text quoted in messages: printable, long tokens shortened
)
add_library(povstream::config ALIAS povstream_config)
set_target_properties(povstream_config PROPERTIES EXPORT_NAME config)
target_include_directories(povstream_config
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(povstream_config PUBLIC cxx_std_17)
