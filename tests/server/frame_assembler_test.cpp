#include "povstream/server/frame_assembler.hpp"

#include <gtest/gtest.h>

using povstream::server::FrameAssembler;
using povstream::server::Payload;
using povstream::server::PayloadKind;

namespace {
Payload patch(int rank) {
  Payload p;
  p.rank = rank;
  p.bulk = std::make_shared<zmq::message_t>(8);
  return p;
}
}  // namespace

TEST(FrameAssembler, CompletesWhenEveryRankEndedAndAllPatchesArrived) {
  FrameAssembler a;
  a.set_ranks(2);
  a.add_payload(0, patch(0));
  std::string why;
  EXPECT_FALSE(a.end_of_frame(0, 0, 10, 1, false, &why));
  a.add_payload(0, patch(1));
  auto f = a.end_of_frame(1, 0, 10, 1, false, &why);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->frame, 0u);
  EXPECT_EQ(f->step, 10);
  EXPECT_EQ(f->of(PayloadKind::DensField).size(), 2u);
  EXPECT_TRUE(why.empty());
  EXPECT_EQ(a.pending(), 0u);
}

TEST(FrameAssembler, DiscardsAFrameARankDroppedAndIgnoresItsLatePatches) {
  FrameAssembler a;
  a.set_ranks(2);
  std::string why;
  EXPECT_FALSE(a.end_of_frame(1, 3, 30, 0, true, &why));
  EXPECT_NE(why.find("rank(s) 1"), std::string::npos) << why;
  a.add_payload(3, patch(0));  // late: ignored, nothing pending
  EXPECT_EQ(a.pending(), 0u);
  EXPECT_FALSE(a.end_of_frame(0, 3, 30, 1, false, nullptr));
  EXPECT_EQ(a.counters().dropped_by_ranks, 1u);
}

TEST(FrameAssembler, AFrameWithMissingPatchesIsInconsistent) {
  FrameAssembler a;
  a.set_ranks(1);
  std::string why;
  EXPECT_FALSE(a.end_of_frame(0, 0, 0, 2, false, &why));
  EXPECT_NE(why.find("announced 2 payloads, 0 arrived"), std::string::npos) << why;
}

TEST(FrameAssembler, GivesUpTheOldestIncompleteFramesBeyondItsBound) {
  FrameAssembler a(3);
  a.set_ranks(2);
  for (std::uint64_t f = 0; f < 5; ++f) a.end_of_frame(0, f, 0, 0, false, nullptr);  // rank 1 never ends
  EXPECT_EQ(a.pending(), 3u);
  EXPECT_EQ(a.take_abandoned(), (std::vector<std::uint64_t>{0, 1}));
  // The newest frames still complete.
  EXPECT_TRUE(a.end_of_frame(1, 4, 0, 0, false, nullptr));
}

// EndOfFrame.messages counts every payload of the frame, whatever its kind; a rank's part is whole when
// all of them arrived before its end of frame.
TEST(FrameAssembler, CountsPayloadsOfEveryKindAndSaysWhetherARanksPartIsWhole) {
  FrameAssembler a;
  a.set_ranks(2);
  a.add_payload(5, patch(0));
  a.add_payload(5, patch(0));
  bool whole = true;
  EXPECT_FALSE(a.end_of_frame(0, 5, 50, 3, false, nullptr, &whole));
  EXPECT_FALSE(whole) << "2 of 3 payloads";
  a.add_payload(6, patch(1));
  EXPECT_FALSE(a.end_of_frame(1, 6, 60, 1, false, nullptr, &whole));
  EXPECT_TRUE(whole);
  EXPECT_FALSE(a.end_of_frame(1, 7, 70, 0, true, nullptr, &whole));
  EXPECT_FALSE(whole) << "dropped by the rank";
  EXPECT_EQ(a.frames_of(1), (std::vector<std::uint64_t>{6}));
  EXPECT_TRUE(a.discard(6));
  EXPECT_FALSE(a.discard(6));
  a.add_payload(6, patch(0));  // late: ignored
  EXPECT_TRUE(a.frames_of(0) == std::vector<std::uint64_t>{5});
}
