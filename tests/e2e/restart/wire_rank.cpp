// One rank of a small run, spoken by hand over the wire (tests/server/wire_client.hpp), with a run id the
// test chooses: what the e2e restart test needs to show a run resuming on a restarted server.
//   wire_rank ENDPOINT RUN_ID_HEX FIRST LAST [--resume] [--bye]
// Sends Hello, Config and frames FIRST..LAST (every cell of frame f holds f + 0.5), then waits until the
// server acknowledged them. --resume: the server was restarted; like an adaptor that lost it, the rank
// first sends frame FIRST as if nothing happened, waits for the server's Ack{resend}, then says Hello
// again (resent, next_frame) with rank 0's Config and sends FIRST..LAST. --bye: ends the run.
// Exit 0 on success, 1 with a reason when the server did not answer as it should.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include "wire_client.hpp"

using povstream::server::test::box;
using povstream::server::test::WireClient;
using namespace std::chrono;

namespace {

constexpr std::uint64_t kDigest = 0xd1e5e1;
constexpr auto kPatience = seconds(120);  // a hang guard only
const char* kPrm = R"(povray {
  spacing 10;
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 1..2; field FIELD_DENS; range 0..100; precision 2; }
  camera { position L <3,2,20>; lookAt L <3,2,2>; pointlight { position L <3,2,20>; } }
}
)";

void frame(WireClient& c, std::uint64_t f) {
  c.densfield(f, 0, 0, box({1, 1, 1}, {4, 4, 2}), std::vector<double>(32, f + 0.5));
  c.end_of_frame(f, static_cast<std::int64_t>(f) * 10, 1, kDigest);
}

int fail(const std::string& why) {
  std::fprintf(stderr, "wire_rank: %s\n", why.c_str());
  return 1;
}

// Waits for an Ack that satisfies `ok`; false after kPatience.
template <typename F>
bool await(WireClient& c, F ok) {
  const auto end = steady_clock::now() + kPatience;
  while (steady_clock::now() < end)
    if (auto h = c.receive(milliseconds(500)); h && h->has_ack() && ok(h->ack())) return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) return fail("usage: wire_rank ENDPOINT RUN_ID_HEX FIRST LAST [--resume] [--bye]");
  const std::string ep = argv[1];
  const std::uint64_t run = std::stoull(argv[2], nullptr, 16);
  const std::uint64_t first = std::stoull(argv[3]), last = std::stoull(argv[4]);
  bool resume = false, bye = false;
  for (int i = 5; i < argc; ++i) {
    resume = resume || std::strcmp(argv[i], "--resume") == 0;
    bye = bye || std::strcmp(argv[i], "--bye") == 0;
  }
  WireClient c(ep, 0, run);
  if (resume) {
    frame(c, first);
    if (!await(c, [](const povstream::wire::Ack& a) { return a.resend(); }))
      return fail("no Ack{resend} from the restarted server");
    std::printf("asked to say hello again\n");
  }
  auto h = c.header();
  h.mutable_hello()->set_size(1);
  h.mutable_hello()->set_host("wire_rank");
  h.mutable_hello()->set_config_digest(kDigest);
  h.mutable_hello()->set_resent(resume);
  h.mutable_hello()->set_next_frame(first);
  c.send(h);
  c.config(kPrm, {4, 4, 2}, kDigest);
  for (std::uint64_t f = first; f <= last; ++f) frame(c, f);
  const std::uint64_t n = last - first + 1;
  if (!await(c, [&](const povstream::wire::Ack& a) { return a.frames_received() >= n; }))
    return fail("the server did not acknowledge the " + std::to_string(n) + " frames");
  if (bye) {
    c.bye(n, n, 0);
    if (!await(c, [](const povstream::wire::Ack& a) { return a.bye(); })) return fail("no Ack of the Bye");
  }
  std::printf("sent frames %llu..%llu\n", static_cast<unsigned long long>(first),
              static_cast<unsigned long long>(last));
  return 0;
}
