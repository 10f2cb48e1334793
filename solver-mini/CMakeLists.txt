# povstream::lbm — lbm-mini's D3Q19 lattice-Boltzmann core (MPI only, no adaptor), and the lbm-mini
# executable, which reads its `lbm { }` block with povstream::config and streams through povstream::adaptor.
add_library(povstream_lbm STATIC
  src/comm.cpp
  src/solver.cpp
  src/moving_sphere.cpp
  src/free_surface.cpp  # the free-surface solver (breaking dam)
)
add_library(povstream::lbm ALIAS povstream_lbm)
target_include_directories(povstream_lbm PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(povstream_lbm PUBLIC MPI::MPI_C)
# C API only: keep Open MPI's deprecated C++ bindings (and their warnings) out.
target_compile_definitions(povstream_lbm PUBLIC OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
# The sweep is the hot loop: -O3 on top of the Release flags. -ffp-contract=off is required, not a
# tuning choice: a run of fluid cells is processed partly by the vectorized loop body and partly by its
# scalar remainder, and where a cell falls depends on the block borders; without FMA contraction both
# round identically, which is what makes the fields bit-for-bit independent of the rank count.
target_compile_options(povstream_lbm PRIVATE -O3 -ffp-contract=off)

add_executable(lbm-mini
  main.cpp
  app/lbm_block.cpp       # the `lbm { }` block -> povstream::lbm::Params
  app/inner_block.cpp     # the `inner { sphere { } }` blocks (Listing 3) -> moving spheres
  app/povstream_sink.cpp  # FieldSink over the adaptor's C API
  app/run_common.cpp      # what both kinds of run share: exit codes, the time loop, the field dump
  app/flow_run.cpp        # a run of one fluid (walls, inflow, obstacles, moving spheres)
  app/free_surface_run.cpp  # a free-surface run (breaking dam)
)
target_include_directories(lbm-mini PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/app)
target_link_libraries(lbm-mini PRIVATE povstream::lbm povstream::config povstream::adaptor)
