// A coupling that outlives walberla::Environment, whose destructor calls MPI_Finalize: the coupling must
// close (say Bye) during MPI_Finalize, before MPI is gone, not in a static destructor after it.
// MPI_Finalize deletes MPI_COMM_SELF's attributes last-set first, so the probe attribute set before the
// coupling's is deleted after it, and reports whether the coupling had closed by then.
#include <cstdio>
#include <memory>

#include "blockforest/Initialization.h"
#include "core/Environment.h"
#include "field/AddToStorage.h"
#include "field/GhostLayerField.h"

#include "povstream/walberla.hpp"

namespace {
std::shared_ptr<povstream::walberla::Coupling> leaked;  // destroyed after main returns

int probe(MPI_Comm, int, void*, void*) {
  std::printf("povstream closed before MPI_Finalize ended: %s\n", leaked && leaked->streaming() ? "no" : "yes");
  std::fflush(stdout);
  return MPI_SUCCESS;
}
}  // namespace

int main(int argc, char** argv) {
  walberla::Environment env(argc, argv);
  auto blocks = walberla::blockforest::createUniformBlockGridFromConfig(env.config());
  using Field_T = walberla::GhostLayerField<walberla::real_t, 1>;
  const auto id = walberla::field::addToStorage<Field_T>(blocks, "f", walberla::real_t(1));
  int keyval = MPI_KEYVAL_INVALID;
  MPI_Comm_create_keyval(MPI_COMM_NULL_COPY_FN, probe, &keyval, nullptr);
  MPI_Comm_set_attr(MPI_COMM_SELF, keyval, nullptr);
  leaked = std::make_shared<povstream::walberla::Coupling>(blocks, povstream::walberla::parameterFile(argc, argv));
  leaked->addField<Field_T>("FIELD_F", id);
  for (int step = 0; step < 3; ++step) leaked->write(step);
  return 0;
}
