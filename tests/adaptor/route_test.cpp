// adaptor/src/route.cpp: where the rank speaks, the moves a server's redirect and a lost server ask for,
// and what the solver's thread is told of them.
#include "route.hpp"

#include <gtest/gtest.h>

namespace {

using povstream::adaptor::Route;
using Move = Route::Move;

const std::string kFront = "tcp://front:5555", kB = "tcp://b:5556", kC = "tcp://c:5557";

TEST(Route, ARedirectIsAskedOnceAndMadeAtTheNextHello) {
  Route r(kFront);
  EXPECT_FALSE(r.away());
  EXPECT_FALSE(r.redirect(kFront)) << "the endpoint in use";
  EXPECT_EQ(r.take_asked(), Move::None);
  EXPECT_TRUE(r.redirect(kB));
  EXPECT_FALSE(r.redirect(kB)) << "already on its way there";
  EXPECT_EQ(r.destination(), kB);
  EXPECT_EQ(r.take_asked(), Move::Redirect);
  EXPECT_EQ(r.take_asked(), Move::None) << "once";
  EXPECT_TRUE(r.moving());
  EXPECT_EQ(r.current(), kFront) << "until the Hello";
  EXPECT_EQ(r.take_move(), kB);
  EXPECT_FALSE(r.moving());
  EXPECT_TRUE(r.away());
  EXPECT_EQ(r.current(), kB);
}

TEST(Route, ARedirectToTheEndpointInUseCancelsAMoveNotYetMade) {
  Route r(kFront);
  EXPECT_TRUE(r.redirect(kB));
  EXPECT_FALSE(r.redirect(kFront));
  EXPECT_FALSE(r.moving());
  EXPECT_EQ(r.take_asked(), Move::None);
  EXPECT_EQ(r.destination(), kFront);
  // The latest redirect wins.
  EXPECT_TRUE(r.redirect(kB));
  EXPECT_TRUE(r.redirect(kC));
  EXPECT_EQ(r.take_move(), kC);
}

TEST(Route, ALostServerAwayFromTheFrontSendsTheRankBack) {
  Route r(kFront);
  EXPECT_FALSE(r.back_to_front()) << "at the front already";
  r.redirect(kB);
  r.take_asked();
  r.take_move();
  EXPECT_TRUE(r.back_to_front());
  EXPECT_FALSE(r.back_to_front()) << "asked once";
  EXPECT_EQ(r.take_asked(), Move::Front);
  EXPECT_FALSE(r.redirect(kB)) << "the lost server's word does not cancel the return";
  EXPECT_TRUE(r.moving());
  EXPECT_EQ(r.take_move(), kFront);
  EXPECT_FALSE(r.away());
}

TEST(Route, AMoveThatFailsStaysWhereItWas) {
  Route r(kFront);
  r.redirect(kB);
  EXPECT_EQ(r.take_move(), kB);
  r.stay(kFront);
  EXPECT_FALSE(r.away());
  EXPECT_EQ(r.destination(), kFront);
}

}  // namespace

// While the courier holds what follows a Hello, a redirect is pending but the solver's thread is not
// asked for a Hello: the courier makes the move itself, with a copy of the held Hello.
TEST(Route, ARedirectWhileHeldIsTheCouriersToMake) {
  Route r(kFront);
  r.hold();
  EXPECT_TRUE(r.redirect(kB));
  EXPECT_EQ(r.take_asked(), Move::None) << "no Hello again";
  EXPECT_EQ(r.destination(), kB);
  r.release();
  EXPECT_EQ(r.take_asked(), Move::None) << "release asks for nothing either";
  EXPECT_TRUE(r.moving());
  EXPECT_FALSE(r.returning());
  EXPECT_EQ(r.take_move(), kB);
  EXPECT_TRUE(r.away());
  EXPECT_TRUE(r.back_to_front());
  EXPECT_TRUE(r.returning());
  EXPECT_EQ(r.take_asked(), Move::Front) << "not held: asked of the solver's thread";
}
