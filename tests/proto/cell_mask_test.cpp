// The CellField mask codec: every mask survives the round trip in the encoding the encoder picks, the
// encoder never spends more than the bit mask, and malformed bytes are refused with a reason.
#include "povstream/wire/cell_mask.hpp"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace povstream::wire {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes round_trip(const Bytes& mask, Encoding* used = nullptr) {
  Bytes wire;
  const Encoding e = encode_cell_mask(mask.data(), mask.size(), wire);
  if (used) *used = e;
  EXPECT_TRUE(e == ENCODING_BITMASK || e == ENCODING_RUNS);
  EXPECT_LE(wire.size(), bitmask_size(mask.size()));
  EXPECT_EQ(check_cell_mask(e, wire.data(), wire.size(), mask.size()), "");
  Bytes back(mask.size(), 7);
  decode_cell_mask(e, wire.data(), wire.size(), mask.size(), back.data());
  return back;
}

Bytes random_mask(std::size_t n, double p, std::mt19937& rng) {
  std::bernoulli_distribution d(p);
  Bytes m(n);
  for (auto& c : m) c = d(rng) ? 1 : 0;
  return m;
}

// The decoder's refusal, or "" if it accepted.
std::string refusal(Encoding e, const Bytes& data, std::size_t n) {
  Bytes mask(n);
  try {
    decode_cell_mask(e, data.data(), data.size(), n, mask.data());
  } catch (const std::invalid_argument& x) {
    EXPECT_EQ(check_cell_mask(e, data.data(), data.size(), n), x.what());
    return x.what();
  }
  EXPECT_EQ(check_cell_mask(e, data.data(), data.size(), n), "");
  return "";
}

TEST(CellMask, EveryLengthUpTo200RoundTrips) {
  std::mt19937 rng(9);
  for (std::size_t n = 0; n <= 200; ++n)
    for (double p : {0.0, 0.03, 0.4, 0.5, 0.97, 1.0}) {
      const Bytes m = random_mask(n, p, rng);
      EXPECT_EQ(round_trip(m), m) << "n " << n << " p " << p;
    }
}

TEST(CellMask, BothEncodingsDecodeEveryLength) {
  // The encoder picks one; the decoder must read either for any mask, so write both by hand.
  std::mt19937 rng(10);
  for (std::size_t n = 0; n <= 200; ++n) {
    const Bytes m = random_mask(n, 0.3, rng);
    Bytes bits((n + 7) / 8, 0), runs;
    for (std::size_t i = 0; i < n; ++i)
      if (m[i]) bits[i / 8] |= std::uint8_t(1u << (i % 8));
    bool value = false;
    for (std::size_t i = 0; i < n;) {
      std::size_t j = i;
      while (j < n && bool(m[j]) == value) ++j;
      for (std::uint64_t len = j - i;; len >>= 7) {
        runs.push_back(std::uint8_t((len & 0x7f) | (len >= 0x80 ? 0x80 : 0)));
        if (len < 0x80) break;
      }
      i = j;
      value = !value;
    }
    Bytes a(n), b(n);
    decode_cell_mask(ENCODING_BITMASK, bits.data(), bits.size(), n, a.data());
    decode_cell_mask(ENCODING_RUNS, runs.data(), runs.size(), n, b.data());
    EXPECT_EQ(a, m) << n;
    EXPECT_EQ(b, m) << n;
  }
}

TEST(CellMask, EmptyFullAndSparse) {
  Encoding e{};
  EXPECT_EQ(round_trip({}, &e), Bytes{});
  const std::size_t n = 941 * 941;  // a plane of the report's porous medium
  Bytes none(n, 0), all(n, 1), sparse(n, 0);
  Bytes wire;
  EXPECT_EQ(round_trip(none, &e), none);
  EXPECT_EQ(e, ENCODING_RUNS);
  EXPECT_EQ(encode_cell_mask(none.data(), n, wire), ENCODING_RUNS);
  EXPECT_EQ(wire.size(), 3u);  // one run of 885481 cells
  EXPECT_EQ(round_trip(all, &e), all);
  EXPECT_EQ(encode_cell_mask(all.data(), n, wire), ENCODING_RUNS);
  EXPECT_EQ(wire.size(), 4u);                               // an empty unselected run, then all
  for (std::size_t i = 1000; i < 1100; ++i) sparse[i] = 1;  // one short obstacle row
  sparse[n - 1] = 1;
  EXPECT_EQ(round_trip(sparse, &e), sparse);
  EXPECT_EQ(encode_cell_mask(sparse.data(), n, wire), ENCODING_RUNS);
  EXPECT_LE(wire.size(), 8u);
}

TEST(CellMask, NoiseFallsBackToTheBitMask) {
  std::mt19937 rng(11);
  const Bytes m = random_mask(10000, 0.5, rng);
  Bytes wire;
  EXPECT_EQ(encode_cell_mask(m.data(), m.size(), wire), ENCODING_BITMASK);
  EXPECT_EQ(wire.size(), 1250u);
  EXPECT_EQ(round_trip(m), m);
}

TEST(CellMask, NonZeroBytesCountAsSelected) {
  const Bytes m{0, 2, 255, 0, 1};
  EXPECT_EQ(round_trip(m), (Bytes{0, 1, 1, 0, 1}));
}

TEST(CellMask, LongRunsUseMultiByteLengths) {
  Bytes m(1u << 22, 0);
  m[(1u << 21) + 5] = 1;
  Bytes wire;
  EXPECT_EQ(encode_cell_mask(m.data(), m.size(), wire), ENCODING_RUNS);
  EXPECT_EQ(round_trip(m), m);
}

TEST(CellMask, DigestDependsOnEncodingAndBytes) {
  const Bytes a{1, 2, 3}, b{1, 2, 4};
  EXPECT_EQ(cell_mask_digest(ENCODING_RUNS, a.data(), 3), cell_mask_digest(ENCODING_RUNS, a.data(), 3));
  EXPECT_NE(cell_mask_digest(ENCODING_RUNS, a.data(), 3), cell_mask_digest(ENCODING_RUNS, b.data(), 3));
  EXPECT_NE(cell_mask_digest(ENCODING_RUNS, a.data(), 3), cell_mask_digest(ENCODING_BITMASK, a.data(), 3));
  EXPECT_NE(cell_mask_digest(ENCODING_RUNS, a.data(), 2), cell_mask_digest(ENCODING_RUNS, a.data(), 3));
}

TEST(CellMask, MalformedBitMasksAreRefused) {
  EXPECT_EQ(refusal(ENCODING_BITMASK, {0xff}, 8), "");
  EXPECT_NE(refusal(ENCODING_BITMASK, {0xff}, 9).find("has 2 bytes, this one 1"), std::string::npos);
  EXPECT_NE(refusal(ENCODING_BITMASK, {0xff, 0, 0}, 9).find("this one 3"), std::string::npos);
  EXPECT_NE(refusal(ENCODING_BITMASK, {0x1f}, 4).find("padding bits"), std::string::npos);
  EXPECT_EQ(refusal(ENCODING_BITMASK, {0x0f}, 4), "");
  EXPECT_NE(refusal(ENCODING_BITMASK, {0x01}, 0).find("has 0 bytes"), std::string::npos);
}

TEST(CellMask, MalformedRunsAreRefused) {
  EXPECT_EQ(refusal(ENCODING_RUNS, {0, 5}, 5), "");
  EXPECT_EQ(refusal(ENCODING_RUNS, {}, 0), "");
  EXPECT_NE(refusal(ENCODING_RUNS, {}, 5).find("cover 0 of the mask's 5 cells"), std::string::npos);
  EXPECT_NE(refusal(ENCODING_RUNS, {2, 2}, 5).find("cover 4 of"), std::string::npos);
  EXPECT_NE(refusal(ENCODING_RUNS, {2, 4}, 5).find("more than the mask's 5 cells"), std::string::npos);
  EXPECT_NE(refusal(ENCODING_RUNS, {2, 0, 3}, 5).find("run 1 (at byte 1) has length 0"), std::string::npos);
  EXPECT_NE(refusal(ENCODING_RUNS, {0x85}, 5).find("run 0 (at byte 0) is cut off"), std::string::npos);
  EXPECT_NE(refusal(ENCODING_RUNS, Bytes(11, 0xff), 5).find("overflows 64 bits"), std::string::npos);
  EXPECT_NE(refusal(ENCODING_RUNS, {0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x02}, 5)
                .find("overflows"),
            std::string::npos);
  // A huge length that would wrap a size_t sum is refused, not wrapped.
  EXPECT_NE(refusal(ENCODING_RUNS, {1, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01}, 5)
                .find("more than"),
            std::string::npos);
}

TEST(CellMask, OtherEncodingsAreRefused) {
  EXPECT_NE(refusal(ENCODING_RAW, {1, 1}, 2).find("not a cell mask encoding"), std::string::npos);
  EXPECT_NE(refusal(ENCODING_UNSPECIFIED, {}, 0).find("encoding 0"), std::string::npos);
}

TEST(CellMask, RandomBytesNeverCrash) {
  // Whatever arrives is either a valid mask (and then decodes to 0/1 bytes) or refused with a reason.
  std::mt19937 rng(12);
  std::uniform_int_distribution<int> byte(0, 255), len(0, 24);
  for (int t = 0; t < 20000; ++t) {
    Bytes data(len(rng));
    for (auto& b : data) b = std::uint8_t(byte(rng) & (t % 2 ? 0xff : 0x0f));
    const std::size_t n = std::size_t(len(rng)) * 3;
    for (Encoding e : {ENCODING_BITMASK, ENCODING_RUNS}) {
      Bytes mask(n, 9);
      if (refusal(e, data, n).empty()) {
        decode_cell_mask(e, data.data(), data.size(), n, mask.data());
        for (auto c : mask) EXPECT_LE(c, 1);
      }
    }
  }
}

}  // namespace
}  // namespace povstream::wire
