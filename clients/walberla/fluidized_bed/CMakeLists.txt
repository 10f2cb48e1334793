# App 3: waLBerla's showcase FluidizedBed (FluidizedBedMEM): mesa_pd spheres of every rank, with their paths
# and forces, in a parameter file in SI units.
povstream_walberla_app(FluidizedBedMEM apps/showcases/FluidizedBed/FluidizedBedMEM.cpp fluidized_bed.patch
  walberla::blockforest walberla::boundary walberla::core walberla::domain_decomposition walberla::field
  walberla::lbm walberla::lbm_mesapd_coupling walberla::mesa_pd walberla::timeloop walberla::vtk)
configure_file(fluidized_bed.prm ${PROJECT_BINARY_DIR}/bin/fluidized_bed.prm COPYONLY)
