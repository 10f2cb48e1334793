// CURVE on the server (security.hpp): which binds need keys, key files that do not fit together, and a
// real Server over TCP: a client in the allow-list is answered, a client with another key and a
// plaintext client are refused and counted, and nothing of theirs is read.
#include "povstream/server/security.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>
#include <zmq.hpp>

#include "povstream.pb.h"
#include "povstream/config/curve_keys.hpp"
#include "povstream/server/server.hpp"

namespace {

using namespace std::chrono;
namespace server = povstream::server;

TEST(Security, OnlyLoopbackAndIpcCountAsLoopback) {
  for (const char* e : {"tcp://127.0.0.1:5555", "tcp://127.3.2.1:*", "tcp://localhost:1", "tcp://[::1]:5555",
                        "ipc:///tmp/povstream.sock"})
    EXPECT_TRUE(server::is_loopback(e)) << e;
  for (const char* e : {"tcp://0.0.0.0:5555", "tcp://*:5555", "tcp://10.0.0.1:5555", "tcp://eth0:5555",
                        "tcp://[::]:5555", "tcp://128.0.0.1:1", "tcp://127.0.0.1.example.org:1"})
    EXPECT_FALSE(server::is_loopback(e)) << e;
}

TEST(Security, ANonLoopbackBindNeedsKeysOrInsecure) {
  server::CurveOptions none, keys;
  keys.secret_key = "x";
  EXPECT_EQ(server::bind_problem("tcp://127.0.0.1:1", none, false), "");
  EXPECT_NE(server::bind_problem("tcp://0.0.0.0:1", none, false).find("is not a loopback address"),
            std::string::npos);
  EXPECT_EQ(server::bind_problem("tcp://0.0.0.0:1", keys, false), "");
  EXPECT_EQ(server::bind_problem("tcp://0.0.0.0:1", none, true), "");
  EXPECT_NE(server::bind_problem("tcp://0.0.0.0:1", keys, true).find("--insecure contradicts --key"),
            std::string::npos);
}

struct Keys {
  std::string pub, sec;
  Keys() { std::tie(pub, sec) = server::new_key_pair(); }
};

std::string write(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/security_test_" + name;
  std::ofstream(path) << text;
  ::chmod(path.c_str(), 0600);
  return path;
}

TEST(Security, KeyFilesMustFitTogether) {
  const Keys a, b;
  EXPECT_EQ(server::public_of(a.sec), a.pub);
  const std::string allow = write("ok.allow", b.pub + "\n");
  const auto c =
      server::load_curve(write("a.key", povstream::config::key_file_text(a.pub, a.sec, "a.pub")), allow);
  EXPECT_EQ(c.public_key, a.pub);
  ASSERT_EQ(c.allowed.size(), 1u);
  EXPECT_EQ(c.allowed[0].key, b.pub);
  // The public key of another pair: named with its line.
  const std::string mixed = write("mixed.key", povstream::config::key_file_text(b.pub, a.sec, "a.pub"));
  try {
    server::load_curve(mixed, allow);
    FAIL() << "no error";
  } catch (const povstream::config::KeyFileError& e) {
    EXPECT_EQ(std::string(e.what()),
              mixed +
                  ":5: public-key does not belong to the secret-key of this file (edited, "
                  "or lines of two key pairs)");
  }
  EXPECT_THROW(server::load_curve(mixed, ""), std::invalid_argument);
  EXPECT_THROW(server::load_curve("", allow), std::invalid_argument);
  EXPECT_FALSE(server::load_curve("", "").enabled());
}

// A DEALER that says Hello, with CURVE keys or without, and waits for the answer.
class Client {
 public:
  Client(const std::string& endpoint, const Keys* client, const std::string& server_pub)
      : d_(ctx_, zmq::socket_type::dealer) {
    d_.set(zmq::sockopt::linger, 0);
    if (client) {
      d_.set(zmq::sockopt::curve_serverkey, server_pub);
      d_.set(zmq::sockopt::curve_publickey, client->pub);
      d_.set(zmq::sockopt::curve_secretkey, client->sec);
    }
    d_.connect(endpoint);
    povstream::wire::Header h;
    h.set_version(povstream::wire::VERSION_CURRENT);
    h.set_run_id(42);
    h.set_rank(0);
    h.mutable_hello()->set_size(2);
    h.mutable_hello()->set_host("test");
    d_.send(zmq::buffer(h.SerializeAsString()), zmq::send_flags::none);
  }
  std::optional<povstream::wire::Header> answer(milliseconds wait) {
    zmq::pollitem_t item{d_.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, wait) <= 0) return std::nullopt;
    zmq::message_t m;
    if (!d_.recv(m)) return std::nullopt;
    povstream::wire::Header ack;
    if (!ack.ParseFromArray(m.data(), static_cast<int>(m.size()))) return std::nullopt;
    return ack;
  }

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t d_;
};

TEST(Security, TheServerAnswersTheAllowListAndRefusesEveryoneElse) {
  const Keys server_keys, allowed, stranger;
  server::ServeOptions o;
  o.listen = "tcp://127.0.0.1:*";
  o.out = testing::TempDir() + "/security_test_out";
  o.write = false;
  o.curve.secret_key = server_keys.sec;
  o.curve.public_key = server_keys.pub;
  o.curve.allowed = {{allowed.pub, "the solver"}};
  o.curve.allow_file = "test.allow";
  server::Server s(o);
  std::atomic<bool> stop{false};
  std::thread t([&] { s.run(stop); });

  Client unknown(s.bound_endpoint(), &stranger, server_keys.pub), plaintext(s.bound_endpoint(), nullptr, ""),
      wrong_server(s.bound_endpoint(), &allowed, stranger.pub);
  // Admitted: the Hello is read and answered (an Ack). The bounds only keep a broken build from hanging.
  Client good(s.bound_endpoint(), &allowed, server_keys.pub);
  const auto ack = good.answer(seconds(60));
  ASSERT_TRUE(ack);
  EXPECT_TRUE(ack->has_ack());
  // The three others keep being refused while they retry.
  for (int i = 0; i < 600 && s.counters().connections_refused < 3; ++i)
    std::this_thread::sleep_for(milliseconds(100));
  EXPECT_GE(s.counters().connections_refused, 3u);
  EXPECT_FALSE(unknown.answer(milliseconds(0)));
  EXPECT_FALSE(plaintext.answer(milliseconds(0)));
  EXPECT_FALSE(wrong_server.answer(milliseconds(0)));
  stop = true;
  t.join();
  EXPECT_EQ(s.counters().messages, 1u) << "only the allowed client's Hello was read";
}

}  // namespace
