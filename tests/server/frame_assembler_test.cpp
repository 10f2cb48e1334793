#include "povstream/server/frame_assembler.hpp"

#include <gtest/gtest.h>

using povstream::server::ClosedFrame;
using povstream::server::FrameAssembler;
using povstream::server::Payload;
using povstream::server::PayloadKind;

namespace {
using Clock = std::chrono::steady_clock;
using std::chrono::seconds;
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

TEST(FrameAssembler, ClosesTheOldestIncompleteFramesBeyondItsBoundWithWhatArrived) {
  FrameAssembler a(3);
  a.set_ranks(2);
  a.add_payload(4, patch(1));  // rank 1 is at frame 4 already: its parts of frames 0..3 were lost
  for (std::uint64_t f = 0; f < 5; ++f) {
    a.add_payload(f, patch(0));
    a.end_of_frame(0, f, 10 * f, 1, false, nullptr);  // rank 1 never ends them
  }
  EXPECT_EQ(a.pending(), 3u);
  const auto closed = a.take_closed();
  ASSERT_EQ(closed.size(), 2u);
  for (std::uint64_t f = 0; f < 2; ++f) {
    const ClosedFrame& c = closed[f];
    EXPECT_EQ(c.why, ClosedFrame::Why::Bound);
    EXPECT_EQ(c.frame.frame, f);
    EXPECT_EQ(c.frame.step, std::int64_t(10 * f));
    EXPECT_FALSE(c.frame.complete);
    EXPECT_EQ(c.frame.ranks, 2);
    EXPECT_EQ(c.frame.ranks_heard, 1);
    EXPECT_EQ(c.missing, std::vector<int>{1});
    EXPECT_EQ(c.missing_count, 1u);
    EXPECT_TRUE(c.discard.empty()) << c.discard;
    EXPECT_EQ(c.frame.of(PayloadKind::DensField).size(), 1u);
  }
  EXPECT_EQ(a.counters().abandoned, 2u);
  // The newest frames still complete, whole.
  const auto f = a.end_of_frame(1, 4, 0, 1, false, nullptr);
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->complete);
  EXPECT_EQ(f->ranks, 2);
  EXPECT_EQ(f->ranks_heard, 2);
}

// After a stall the server reads the ranks' backlogs in turn, one message each: a rank that dropped frames
// (one message per frame) runs ahead of one that sent them whole (several). The bound must not close the
// frames whose whole parts are still on the way from a rank that has not reached them yet.
TEST(FrameAssembler, FramesWaitBeyondTheBoundForARankThatHasNotReachedThemYet) {
  FrameAssembler a(2);
  a.set_ranks(2);
  a.add_payload(0, patch(1));
  a.end_of_frame(1, 0, 0, 1, false, nullptr);  // rank 1 is at frame 0
  for (std::uint64_t f = 0; f < 8; ++f) {
    a.add_payload(f, patch(0));
    a.end_of_frame(0, f, 0, 1, false, nullptr);
  }
  EXPECT_TRUE(a.take_closed().empty());
  EXPECT_EQ(a.pending(), 7u);  // frames 1..7 wait for rank 1
  int complete = 0;
  for (std::uint64_t f = 1; f < 8; ++f) {
    a.add_payload(f, patch(1));
    const auto done = a.end_of_frame(1, f, 0, 1, false, nullptr);
    complete += done && done->complete && done->ranks_heard == 2;
  }
  EXPECT_EQ(complete, 7);
  EXPECT_TRUE(a.take_closed().empty());
  EXPECT_EQ(a.pending(), 0u);
}

// A frame not complete `timeout` after its first message closes with the parts that arrived whole; a
// rank's payloads without its end of frame are left out (half a rank's part is not written).
TEST(FrameAssembler, AFrameTimesOutWithTheWholePartsOnly) {
  FrameAssembler a;
  a.set_ranks(3);
  const Clock::time_point t0 = Clock::now();
  a.add_payload(7, patch(0));
  a.add_payload(7, patch(2));  // rank 2 dies before its end of frame
  EXPECT_FALSE(a.end_of_frame(0, 7, 70, 1, false, nullptr));
  a.expire(t0, seconds(10));   // stamps frame 7 (its messages came before the first tick)
  a.add_payload(8, patch(0));  // opened on the clock of that tick
  EXPECT_FALSE(a.end_of_frame(0, 8, 80, 1, false, nullptr));
  a.expire(t0 + seconds(9), seconds(10));
  EXPECT_FALSE(a.has_closed());
  a.expire(t0 + seconds(10), seconds(10));
  auto closed = a.take_closed();
  ASSERT_EQ(closed.size(), 2u);  // frame 8 opened at t0 too
  const ClosedFrame& c = closed[0];
  EXPECT_EQ(c.why, ClosedFrame::Why::Timeout);
  EXPECT_EQ(c.frame.frame, 7u);
  EXPECT_EQ(c.frame.ranks_heard, 1);
  EXPECT_EQ(c.missing, (std::vector<int>{1, 2}));
  EXPECT_EQ(c.partial, std::vector<int>{2});
  ASSERT_EQ(c.frame.of(PayloadKind::DensField).size(), 1u);
  EXPECT_EQ(c.frame.of(PayloadKind::DensField)[0].rank, 0);
  EXPECT_EQ(closed[1].frame.frame, 8u);
  EXPECT_EQ(a.pending(), 0u);
  EXPECT_EQ(a.counters().timed_out, 2u);
  // Late parts of a closed frame are ignored.
  bool whole = true;
  EXPECT_FALSE(a.end_of_frame(1, 7, 70, 0, false, nullptr, &whole));
  EXPECT_FALSE(whole);
  EXPECT_EQ(a.pending(), 0u);
}

// A rank frames do not wait for (gone silent, said Bye, refused): the pending frames whose other parts
// are in close at once, and the next ones as soon as the other ranks' parts are in; waited for again, it
// holds frames again.
TEST(FrameAssembler, FramesDoNotWaitForARankThatIsNotWaitedFor) {
  FrameAssembler a;
  a.set_ranks(3);
  for (std::uint64_t f = 0; f < 3; ++f)
    for (int r : {0, 1}) EXPECT_FALSE(a.end_of_frame(r, f, 0, 0, false, nullptr));
  EXPECT_FALSE(a.end_of_frame(0, 3, 0, 0, false, nullptr));  // rank 1's part of frame 3 still to come
  EXPECT_EQ(a.pending(), 4u);
  a.set_waited(2, false);
  auto closed = a.take_closed();
  ASSERT_EQ(closed.size(), 3u);
  for (std::uint64_t f = 0; f < 3; ++f) {
    EXPECT_EQ(closed[f].frame.frame, f);  // in frame order
    EXPECT_EQ(closed[f].why, ClosedFrame::Why::NotWaitedFor);
    EXPECT_EQ(closed[f].missing, std::vector<int>{2});
    EXPECT_EQ(closed[f].frame.ranks_heard, 2);
  }
  EXPECT_EQ(a.pending(), 1u);
  EXPECT_FALSE(a.end_of_frame(1, 3, 0, 0, false, nullptr));
  ASSERT_EQ(a.take_closed().size(), 1u) << "frame 3 as soon as rank 1's part came";
  // Waited for again (it sends again): frame 4 waits for it, and completes whole.
  a.set_waited(2, true);
  for (int r : {0, 1}) EXPECT_FALSE(a.end_of_frame(r, 4, 0, 0, false, nullptr));
  EXPECT_FALSE(a.has_closed());
  const auto f4 = a.end_of_frame(2, 4, 0, 0, false, nullptr);
  ASSERT_TRUE(f4);
  EXPECT_TRUE(f4->complete);
  // Ranks that never said hello: not waited for either once the caller says so.
  a.set_absent(1);
  a.set_waited(2, false);
  EXPECT_FALSE(a.end_of_frame(0, 5, 0, 0, false, nullptr));
  closed = a.take_closed();
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_EQ(closed[0].frame.ranks_heard, 1);
  EXPECT_EQ(closed[0].missing, (std::vector<int>{1, 2}));
}

// Only parts of frames that no rank waited for: nothing to write, the frame is discarded with a reason;
// a rank short of its announced payloads makes the frame unusable, as for a complete one.
TEST(FrameAssembler, ClosedFramesWithoutAWholePartOrWithAShortPartAreDiscarded) {
  FrameAssembler a;
  a.set_ranks(2);
  a.add_payload(0, patch(1));
  a.expire(Clock::now(), seconds(1));
  a.expire(Clock::now() + seconds(2), seconds(1));
  auto closed = a.take_closed();
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_NE(closed[0].discard.find("no rank's part"), std::string::npos) << closed[0].discard;
  EXPECT_FALSE(a.end_of_frame(0, 1, 0, 2, false, nullptr));  // announces 2, none came
  a.set_waited(1, false);
  closed = a.take_closed();
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_NE(closed[0].discard.find("rank 0 announced 2 payloads, 0 arrived"), std::string::npos)
      << closed[0].discard;
}

// Time the caller could not read its socket does not count (shift); frames far behind the newest are
// never opened again (a rank that was stopped for long sends parts of frames closed long ago).
TEST(FrameAssembler, ShiftDelaysTimeoutsAndOldFramesStayClosed) {
  FrameAssembler a(2);
  a.set_ranks(2);
  const Clock::time_point t0 = Clock::now();
  a.expire(t0, seconds(10));
  EXPECT_FALSE(a.end_of_frame(0, 0, 0, 0, false, nullptr));
  a.shift(seconds(5));
  a.expire(t0 + seconds(12), seconds(10));
  EXPECT_FALSE(a.has_closed());
  a.expire(t0 + seconds(15), seconds(10));
  EXPECT_EQ(a.take_closed().size(), 1u);
  for (std::uint64_t f = 1; f < 1000; ++f) {
    EXPECT_FALSE(a.end_of_frame(0, f, 0, 0, false, nullptr));
    EXPECT_TRUE(a.end_of_frame(1, f, 0, 0, false, nullptr));
  }
  EXPECT_FALSE(a.end_of_frame(1, 0, 0, 0, false, nullptr));
  EXPECT_FALSE(a.end_of_frame(1, 5, 0, 0, false, nullptr));
  EXPECT_EQ(a.pending(), 0u) << "an old frame was opened again";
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

// A rank's part of a frame lost on a connection that broke: once a later frame is complete, every rank
// has sent all it will send of the earlier one, which is closed first (frames close in frame order).
TEST(FrameAssembler, AnEarlierFrameClosesWhenALaterOneCompletes) {
  FrameAssembler a;
  a.set_ranks(2);
  EXPECT_FALSE(a.end_of_frame(0, 0, 0, 0, false, nullptr));  // rank 1's end of frame 0 was lost
  EXPECT_FALSE(a.end_of_frame(0, 1, 10, 0, false, nullptr));
  EXPECT_FALSE(a.has_closed());
  const auto f1 = a.end_of_frame(1, 1, 10, 0, false, nullptr);
  ASSERT_TRUE(f1);
  EXPECT_EQ(f1->frame, 1u);
  const auto closed = a.take_closed();
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_EQ(closed[0].frame.frame, 0u);
  EXPECT_EQ(closed[0].why, ClosedFrame::Why::Overtaken);
  EXPECT_EQ(closed[0].missing, std::vector<int>{1});
  EXPECT_EQ(a.pending(), 0u);
}
