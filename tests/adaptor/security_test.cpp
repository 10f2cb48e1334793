// The adaptor's CURVE keys (server_key, client_key, POVSTREAM_SERVER_KEY/CLIENT_KEY): a misconfigured key
// is a clear error from open, and a rank the server refuses is told so at close; an allowed one streams.
#include "povstream/server/security.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <atomic>
#include <cstdlib>
#include <thread>

#include "povstream/adaptor.hpp"
#include "povstream/adaptor/comm.hpp"
#include "povstream/config/curve_keys.hpp"
#include "povstream/server/server.hpp"
#include "povstream/test/temp_dir.hpp"

namespace {

using namespace std::chrono;

using povstream::test::TempDir;

// Key files as users must keep them: readable by their owner only.
constexpr mode_t kOwnerOnly = 0600;

struct Keys {
  std::string pub, sec;
  // The public key goes into the tests' parameter files, as povstream keygen's would.
  Keys() { std::tie(pub, sec) = povstream::server::new_parameter_file_key_pair(); }
  std::string key_file() const { return povstream::config::key_file_text(pub, sec, "x.pub"); }
};

// Unsets the adaptor's key variables for a test, and restores nothing: the tests set what they need.
struct CleanEnv {
  CleanEnv() {
    unsetenv("POVSTREAM_SERVER_KEY");
    unsetenv("POVSTREAM_CLIENT_KEY");
  }
  ~CleanEnv() {
    unsetenv("POVSTREAM_SERVER_KEY");
    unsetenv("POVSTREAM_CLIENT_KEY");
  }
};

std::string prm(const std::string& keys) {
  return "povray {\n  spacing 1;\n  close_timeout 20;\n" + keys +
         "  camera { position L <4,3,20>; lookAt L <4,3,2>; }\n"
         "  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 1..1; field FIELD_DENS; range 0..1; "
         "precision 1; }\n"
         "}\n";
}

std::unique_ptr<povstream::Adaptor> open(const TempDir& dir, const std::string& keys,
                                         const std::string& endpoint) {
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("run.prm", prm(keys), kOwnerOnly);
  o.domain = {8, 6, 4};
  o.endpoint = endpoint;
  return povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
}

std::string open_error(const TempDir& dir, const std::string& keys) {
  try {
    open(dir, keys, "tcp://127.0.0.1:9");
  } catch (const povstream::AdaptorError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(AdaptorSecurity, AMisconfiguredKeyIsAClearOpenError) {
  const CleanEnv env;
  const TempDir dir;
  const Keys server, client;
  dir.file("client.key", client.key_file(), kOwnerOnly);
  dir.file("client.pub", povstream::config::public_file_text(client.pub, "client.key"), kOwnerOnly);
  const std::string server_key = "  server_key \"" + server.pub + "\";\n";
  EXPECT_NE(
      open_error(dir, server_key).find("run.prm:4:14: server_key is given but not this client's key file"),
      std::string::npos)
      << open_error(dir, server_key);
  EXPECT_NE(open_error(dir, "  client_key client.key;\n").find("is given but not the server's public key"),
            std::string::npos);
  EXPECT_NE(
      open_error(dir, server_key + "  client_key missing.key;\n").find("missing.key: cannot read a key file"),
      std::string::npos);
  EXPECT_NE(open_error(dir, server_key + "  client_key client.pub;\n").find("client.pub:1: a bare key"),
            std::string::npos);
  // The environment wins over the povray block, and is named when it is wrong.
  setenv("POVSTREAM_SERVER_KEY", "short", 1);
  EXPECT_NE(open_error(dir, server_key + "  client_key client.key;\n")
                .find("POVSTREAM_SERVER_KEY is not a CURVE public key: it is 5 characters long"),
            std::string::npos);
  // A wrong key in the block is the parameter file's error, with its line.
  unsetenv("POVSTREAM_SERVER_KEY");
  EXPECT_NE(open_error(dir, "  server_key \"abc\";\n").find("run.prm:4:"), std::string::npos);
}

// A real CURVE server in this process.
class CurveServer {
 public:
  CurveServer(const Keys& server, const std::vector<std::string>& allowed) {
    povstream::server::ServeOptions o;
    o.listen = "tcp://127.0.0.1:*";
    o.out = testing::TempDir() + "/adaptor_security_out";
    o.write = false;
    o.curve.secret_key = server.sec;
    o.curve.public_key = server.pub;
    for (const auto& k : allowed) o.curve.allowed.push_back({k, ""});
    s_ = std::make_unique<povstream::server::Server>(o);
    t_ = std::thread([this] { s_->run(stop_); });
  }
  ~CurveServer() {
    stop_ = true;
    t_.join();
  }
  std::string endpoint() const { return s_->bound_endpoint(); }
  povstream::server::ServeCounters counters() const { return s_->counters(); }

 private:
  std::unique_ptr<povstream::server::Server> s_;
  std::atomic<bool> stop_{false};
  std::thread t_;
};

TEST(AdaptorSecurity, AnAllowedRankStreamsAndARefusedOneIsToldAtClose) {
  const CleanEnv env;
  const TempDir dir;
  const Keys server, allowed, stranger;
  CurveServer s(server, {allowed.pub});
  dir.file("allowed.key", allowed.key_file(), kOwnerOnly);
  dir.file("stranger.key", stranger.key_file(), kOwnerOnly);
  const std::string keys = "  server_key \"" + server.pub + "\";\n  client_key allowed.key;\n";
  {
    auto a = open(dir, keys, s.endpoint());
    povstream::FrameStats st{};
    for (int f = 0; f < 3; ++f) {
      ASSERT_TRUE(a->begin_frame(f));
      a->end_frame(&st);
    }
    a->close();
    EXPECT_EQ(a->stats().frames_delivered, 3u);
  }
  setenv("POVSTREAM_CLIENT_KEY", dir.file("stranger2.key", stranger.key_file(), kOwnerOnly).c_str(), 1);
  testing::internal::CaptureStderr();
  {
    auto a = open(dir, keys, s.endpoint());
    ASSERT_TRUE(a->begin_frame(0));
    a->end_frame(nullptr);
    // Refused connections are counted on the server while the rank retries (bounded: a broken build).
    for (int i = 0; i < 600 && s.counters().connections_refused == 0; ++i)
      std::this_thread::sleep_for(milliseconds(100));
    a->close();
    EXPECT_EQ(a->stats().frames_delivered, 0u);
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("never answered"), std::string::npos) << err;
  EXPECT_NE(err.find("the server refused this rank's key"), std::string::npos) << err;
  EXPECT_GE(s.counters().connections_refused, 1u);
}

}  // namespace
