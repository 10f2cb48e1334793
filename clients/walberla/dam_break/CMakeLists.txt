# App 2: waLBerla's showcase FreeSurface/DamBreakCylindrical: its fill levels (and interface normals) meshed
# by povstream's server, through its load balancing.
povstream_walberla_app(DamBreakCylindrical apps/showcases/FreeSurface/DamBreakCylindrical.cpp dam_break.patch
  walberla::blockforest walberla::boundary walberla::core walberla::domain_decomposition walberla::field
  walberla::lbm walberla::postprocessing walberla::timeloop walberla::vtk)
configure_file(dam_break.prm ${PROJECT_BINARY_DIR}/bin/dam_break.prm COPYONLY)
