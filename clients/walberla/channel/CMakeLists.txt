# App 1: waLBerla's tutorial 01_BasicLBM in 3-D (D3Q19) around a sphere: density and velocity from the PDF
# field, waLBerla's velocity field in place, the flag field's NoSlip cells.
povstream_walberla_app(Channel apps/tutorials/lbm/01_BasicLBM.cpp channel.patch
  walberla::blockforest walberla::core walberla::field walberla::lbm walberla::geometry walberla::timeloop
  walberla::vtk)
configure_file(channel.prm ${PROJECT_BINARY_DIR}/bin/channel.prm COPYONLY)
