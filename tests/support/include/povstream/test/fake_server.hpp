#pragma once
// A povstream server as far as a rank can tell, in a thread of the test: a ROUTER bound on loopback that
// records every message (each as its parts, header first, without the routing id) and answers with Acks:
// after Hello, after Bye, and (ack_every_frame) after each EndOfFrame. Acks count the EndOfFrames of
// frames that were not dropped, as the server does, and carry `instance`. As the front of a K-process
// server job (redirect), it answers Hellos with Ack.redirect naming another server.
#include <atomic>
#include <cstdint>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

namespace povstream::test {

class FakeServer {
 public:
  enum class Answer {
    Povstream,   // as above
    WrongRun,    // every Ack names another run
    NoBye,       // never answers Bye
    Never,       // never answers at all
    ResendOnce,  // asks for the run again (Ack.resend) in its first Ack after an EndOfFrame
    Restarted,   // as a restarted server: knows a rank only from a Hello it heard, answers anything else
                 // with Ack.resend
  };
  using Message = std::vector<std::string>;

  // `bind` may name the endpoint of a server this one replaces.
  explicit FakeServer(Answer answer = Answer::Povstream, bool ack_every_frame = false,
                      const std::string& bind = "tcp://127.0.0.1:*", std::uint64_t instance = 1);
  ~FakeServer();
  FakeServer(const FakeServer&) = delete;
  FakeServer& operator=(const FakeServer&) = delete;

  const std::string& endpoint() const { return endpoint_; }
  // Every message so far.
  std::vector<Message> messages() const;
  // Answers the next `hellos` Hellos (every one when negative) with Ack.redirect = `endpoint` (and
  // Ack.resend when `with_resend`); an empty endpoint stops redirecting.
  void redirect(const std::string& endpoint, int hellos = -1, bool with_resend = false);

 private:
  void loop();
  void answer(const std::string& routing_id, const std::string& header);

  Answer answer_;
  bool every_frame_;
  std::uint64_t instance_;
  std::uint64_t end_of_frames_ = 0, last_frame_ = 0;
  bool resent_ = false;
  std::set<std::string> heard_;  // Restarted: the connections that said Hello
  std::string redirect_;         // under mutex_, with the two below
  int redirect_hellos_ = 0;
  bool redirect_resend_ = false;
  zmq::context_t ctx_{1};
  zmq::socket_t router_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::vector<Message> messages_;
  std::thread thread_;
};

}  // namespace povstream::test
