// The Comm of K server processes (MPI) against what one process (SelfComm) gives.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "povstream/server/cluster/mpi_comm.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/test/temp_dir.hpp"

namespace povstream::server::cluster {
namespace {

std::unique_ptr<Comm> world() {
  return make_mpi_comm(MPI_COMM_WORLD);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ClusterComm, ExchangesBytesBetweenEveryPair) {
  auto c = world();
  const int me = c->rank(), k = c->size();
  std::vector<Bytes> to(k);
  for (int q = 0; q < k; ++q)
    to[q] = Bytes(static_cast<std::size_t>(me + q), static_cast<std::uint8_t>(10 * me + q));
  const auto from = c->alltoall(to);
  ASSERT_EQ(static_cast<int>(from.size()), k);
  for (int q = 0; q < k; ++q)
    EXPECT_EQ(from[q], Bytes(static_cast<std::size_t>(q + me), static_cast<std::uint8_t>(10 * q + me)));
  const auto all = c->allgather(Bytes(static_cast<std::size_t>(me), static_cast<std::uint8_t>(me)));
  for (int q = 0; q < k; ++q)
    EXPECT_EQ(all[q], Bytes(static_cast<std::size_t>(q), static_cast<std::uint8_t>(q)));
  const auto at0 = c->gather(Bytes{static_cast<std::uint8_t>(me)}, 0);
  EXPECT_EQ(at0.size(), me == 0 ? static_cast<std::size_t>(k) : 0u);
  EXPECT_EQ(c->broadcast(me == 0 ? Bytes{1, 2, 3} : Bytes{}, 0), (Bytes{1, 2, 3}));
  EXPECT_EQ(c->sum(me + 1), static_cast<std::int64_t>(k) * (k + 1) / 2);
  EXPECT_EQ(c->exscan_sum(me + 1), static_cast<std::int64_t>(me) * (me + 1) / 2);
  EXPECT_EQ(c->all(true), true);
  EXPECT_FALSE(c->all(me != k - 1));
}

TEST(ClusterComm, WritesOneFileTogetherAsOneProcessWould) {
  auto c = world();
  const int me = c->rank(), k = c->size();
  // Process 0's directory for every process.
  std::optional<povstream::test::TempDir> tmp;
  if (me == 0) tmp.emplace("povstream-comm");
  std::string dir = tmp ? tmp->path().string() : std::string();
  const Bytes name = c->broadcast(Bytes(dir.begin(), dir.end()), 0);
  dir.assign(name.begin(), name.end());
  // Interleaved pieces: byte i belongs to process i % k; the last bytes to nobody (zeros).
  const std::uint64_t size = 1000;
  std::string body(size, '\0');
  for (std::size_t i = 0; i + 7 < size; ++i) body[i] = static_cast<char>('a' + i % 26);
  std::vector<FilePiece> mine;
  for (std::size_t i = static_cast<std::size_t>(me); i + 7 < size; i += static_cast<std::size_t>(k))
    mine.push_back({i, body.data() + i, 1});
  const std::uint32_t crc = c->write_file(dir + "/dat/f.bin", size, mine);
  // The CRC-32 of the whole file on every process, from every process's part of it (1000 bytes in k parts).
  EXPECT_EQ(crc, povstream::server::text_crc32(body)) << "process " << me << " of " << k;
  std::vector<FilePiece> all;
  for (std::size_t i = 0; i + 7 < size; ++i) all.push_back({i, body.data() + i, 1});
  if (me == 0) {
    SelfComm one;
    EXPECT_EQ(one.write_file(dir + "/dat/one.bin", size, all), crc);
    EXPECT_EQ(povstream::server::file_crc32(dir + "/dat/f.bin"), crc);
    EXPECT_EQ(slurp(dir + "/dat/f.bin"), body);
    EXPECT_EQ(slurp(dir + "/dat/one.bin"), body);
    for (const auto& e : std::filesystem::directory_iterator(dir + "/dat"))
      EXPECT_EQ(e.path().string().find(".part"), std::string::npos) << e.path();
  }
  // A piece beyond the end fails on every process, and leaves nothing behind.
  std::vector<FilePiece> bad = mine;
  if (me == k - 1) bad.push_back({size, body.data(), 1});
  EXPECT_THROW(c->write_file(dir + "/dat/bad.bin", size, bad), std::runtime_error);
  if (me == 0) {
    EXPECT_FALSE(std::filesystem::exists(dir + "/dat/bad.bin"));
  }
}

TEST(ClusterShares, AreContiguousAndCoverEveryRank) {
  for (int ranks : {1, 2, 7, 8, 10000})
    for (int k : {1, 2, 3, 16, 64}) {
      int last = 0;
      for (int r = 0; r < ranks; ++r) {
        const int p = share_of(r, ranks, k);
        ASSERT_GE(p, last);
        ASSERT_LT(p, k);
        ASSERT_GE(r, share_begin(p, ranks, k));
        ASSERT_LT(r, share_begin(p + 1, ranks, k));
        last = p;
      }
      EXPECT_EQ(share_begin(0, ranks, k), 0);
      EXPECT_EQ(share_begin(k, ranks, k), ranks);
    }
}

}  // namespace
}  // namespace povstream::server::cluster
