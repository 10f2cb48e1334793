// Opening the adaptor: errors named with their place, the endpoint's sources and their order, dx from the
// solver or the parameter file (C++ and C API), and calls the adaptor refuses.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "adaptor_support.hpp"

using namespace povstream::adaptor::test;
using namespace std::chrono;
namespace fs = std::filesystem;

TEST(Adaptor, RejectsBadCallsWithClearErrors) {
  TempDir dir;
  auto a = open_adaptor(dir, unused_endpoint());
  Velocity u;
  auto p = u.patch();
  EXPECT_THROW(a->put_field("FIELD_VELOCITY", p), povstream::AdaptorError);  // outside a frame
  ASSERT_TRUE(a->begin_frame(0));
  EXPECT_THROW(a->begin_frame(5), povstream::AdaptorError);  // frame still open
  p.hi[0] = 9;                                               // beyond the domain
  try {
    a->put_field("FIELD_VELOCITY", p);
    FAIL() << "accepted a block outside the domain";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("not inside the domain"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[povstream adaptor rank 0]"), std::string::npos) << e.what();
  }
  p = u.patch();
  p.components = 2;
  EXPECT_THROW(a->put_field("FIELD_VELOCITY", p), povstream::AdaptorError);
  a->end_frame();
}

TEST(Adaptor, OpenFailsWithThePlaceOfTheProblem) {
  TempDir dir;
  povstream::AdaptorOptions o;
  o.domain = {8, 6, 4};
  o.endpoint = unused_endpoint();
  o.parameter_file = (fs::temp_directory_path() / "povstream-does-not-exist.prm").string();
  EXPECT_THROW(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>()),
               povstream::AdaptorError);

  // A user resource that is not there: named with its file, line and column.
  o.parameter_file = dir.file("missing.prm", "povray {\n  resource { file nowhere.inc; }\n}\n");
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    FAIL();
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.prm:2:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nowhere.inc"), std::string::npos) << e.what();
  }

  // No endpoint anywhere.
  unsetenv("POVSTREAM_ENDPOINT");
  o.endpoint.clear();
  o.parameter_file = dir.file("noserver.prm", "povray { spacing 1; }\n");
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    FAIL();
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("POVSTREAM_ENDPOINT"), std::string::npos) << e.what();
  }
}

TEST(Adaptor, EndpointComesFromArgumentThenEnvironmentThenParameterFile) {
  TempDir dir;
  povstream::AdaptorOptions o;
  o.domain = {8, 6, 4};
  // The file writes the endpoint without "//" (waLBerla cuts lines there); the argument and the
  // environment may be written either way.
  o.parameter_file = dir.file("s.prm", "povray { server tcp:127.0.0.1:1; }\n");
  unsetenv("POVSTREAM_ENDPOINT");
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:1");
  setenv("POVSTREAM_ENDPOINT", "tcp://127.0.0.1:2", 1);
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:2");
  setenv("POVSTREAM_ENDPOINT", "tcp:127.0.0.1:4", 1);
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:4");
  o.endpoint = "tcp://127.0.0.1:3";
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:3");
  o.endpoint = "tcp:127.0.0.1:5";
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:5");
  unsetenv("POVSTREAM_ENDPOINT");
}

TEST(Adaptor, AnEndpointThatIsNoneIsRefusedNamingWhereItCameFrom) {
  TempDir dir;
  povstream::AdaptorOptions o;
  o.domain = {8, 6, 4};
  o.parameter_file = dir.file("s.prm", "povray { server tcp:127.0.0.1:1; }\n");
  setenv("POVSTREAM_ENDPOINT", "127.0.0.1:2", 1);
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    ADD_FAILURE() << "no error";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(
        std::string(e.what()).find("open: '127.0.0.1:2' is not a ZeroMQ endpoint ($POVSTREAM_ENDPOINT)"),
        std::string::npos)
        << e.what();
  }
  unsetenv("POVSTREAM_ENDPOINT");
  o.endpoint = "tcp:";
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    ADD_FAILURE() << "no error";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("(the endpoint passed to open)"), std::string::npos) << e.what();
  }
}

namespace {

// The cell size the server was told (rank 0's Config), once the adaptor has closed.
double config_dx(const FakeServer& server) {
  for (const auto& m : server.messages())
    if (const auto h = header_of(m[0]); h.has_config()) return h.config().dx();
  ADD_FAILURE() << "no Config arrived";
  return 0;
}

const char* kDxPrm = R"(
lbm { domain <8,6,4>; dx 0.5; }
povray { close_timeout 5; camera { position <2,1.5,10>; lookAt L <4,3,2>; } }
)";

}  // namespace

// `povstream check` takes dx from the solver's block; so does open when the solver does not pass one,
// and a solver that passes another is told, with both values and the file.
TEST(AdaptorDx, ComesFromTheSolverOrTheParameterFileAndTheTwoMustAgree) {
  TempDir dir;
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("dx.prm", kDxPrm);
  o.domain = {8, 6, 4};
  {
    FakeServer server;
    o.endpoint = server.endpoint();
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->close();
    EXPECT_EQ(config_dx(server), 0.5) << "the file's dx, as povstream check uses it";
  }
  {
    FakeServer server;
    o.endpoint = server.endpoint();
    o.dx = 0.5;
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->close();
    EXPECT_EQ(config_dx(server), 0.5);
  }
  o.endpoint = unused_endpoint();
  o.dx = 0.25;
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    ADD_FAILURE() << "open took dx 0.25 against the file's dx 0.5";
  } catch (const povstream::AdaptorError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("open: dx 0.25"), std::string::npos) << m;
    EXPECT_NE(m.find("the parameter file's dx 0.5 (" + o.parameter_file + ":2:"), std::string::npos) << m;
  }
  {
    FakeServer server;
    o.endpoint = server.endpoint();
    o.parameter_file = dir.file("nodx.prm", "lbm { domain <8,6,4>; }\npovray { close_timeout 5; }\n");
    o.dx = 0.25;
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->close();
    EXPECT_EQ(config_dx(server), 0.25) << "the solver's dx where the file has none";
  }
}

TEST(AdaptorCApi, OpenWithoutDxTakesTheParameterFilesDx) {
  FakeServer server;
  TempDir dir;
  const std::string prm = dir.file("dx.prm", kDxPrm);
  const int domain[3] = {8, 6, 4};
  char err[512] = "";
  povstream_adaptor* a =
      povstream_open(prm.c_str(), mpi_world(), domain, server.endpoint().c_str(), err, sizeof err);
  ASSERT_NE(a, nullptr) << err;
  povstream_close(a);
  EXPECT_EQ(config_dx(server), 0.5);
}

// The solver's dx from C (and, through povstream_open_dx_f, Fortran): taken when the file agrees, refused
// with both values and the file when it does not, and refused when it is not a cell size.
TEST(AdaptorCApi, OpenDxPassesTheSolversDxAndRefusesAnotherThanTheFiles) {
  TempDir dir;
  const std::string prm = dir.file("dx.prm", kDxPrm);
  const int domain[3] = {8, 6, 4};
  char err[512] = "";
  {
    FakeServer server;
    povstream_adaptor* a =
        povstream_open_dx(prm.c_str(), mpi_world(), domain, 0.5, server.endpoint().c_str(), err, sizeof err);
    ASSERT_NE(a, nullptr) << err;
    povstream_close(a);
    EXPECT_EQ(config_dx(server), 0.5);
  }
  EXPECT_EQ(
      povstream_open_dx(prm.c_str(), mpi_world(), domain, 0.1, unused_endpoint().c_str(), err, sizeof err),
      nullptr);
  EXPECT_NE(std::string(err).find("open: dx 0.1 (passed to open) is not the parameter file's dx 0.5 (" + prm +
                                  ":2:"),
            std::string::npos)
      << err;
  EXPECT_EQ(povstream_open_dx_f(prm.c_str(), MPI_Comm_c2f(mpi_world()), domain, 0.0,
                                unused_endpoint().c_str(), err, sizeof err),
            nullptr);
  EXPECT_NE(std::string(err).find("open: dx must be positive, got 0"), std::string::npos) << err;
}
