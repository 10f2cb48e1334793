// Numbers, vectors, ranges, the L marker and arithmetic on 'domainX' etc.
#include "povstream/config/expression.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

namespace povstream::config::test {
namespace {

// The value of `k TEXT;` as the parser produces it: it starts at line 1, column 3.
Value val(const std::string& text) {
  return ParameterFile::parse("k " + text + ";").root().keys.at(0).value;
}

Domain box(int x, int y, int z, double dx = 1.0) {
  Domain d;
  d.cells = {x, y, z};
  d.dx = dx;
  return d;
}

const Domain kD = box(50, 40, 30);

double num(const std::string& text, const Domain& d = kD, bool physical = false) {
  return eval_number(val(text), d, physical);
}

TEST(Expression, Numbers) {
  EXPECT_EQ(num("10"), 10);
  EXPECT_EQ(num("-25"), -25);
  EXPECT_EQ(num("+3"), 3);
  EXPECT_DOUBLE_EQ(num("0.017"), 0.017);
  EXPECT_DOUBLE_EQ(num(".5"), 0.5);
  EXPECT_DOUBLE_EQ(num("2."), 2.0);
  EXPECT_DOUBLE_EQ(num("1e-6"), 1e-6);
  EXPECT_DOUBLE_EQ(num("2.5E+3"), 2500);
  EXPECT_DOUBLE_EQ(num("1e3*2"), 2000);
}

TEST(Expression, ArithmeticPrecedenceAndParentheses) {
  EXPECT_EQ(num("1+2*3"), 7);
  EXPECT_EQ(num("(1+2)*3"), 9);
  EXPECT_EQ(num("10-4-3"), 3);  // left associative
  EXPECT_EQ(num("12/3/2"), 2);
  EXPECT_EQ(num("-(2+3)*2"), -10);
  EXPECT_EQ(num("--4"), 4);
  EXPECT_EQ(num("2*-3"), -6);
  EXPECT_EQ(num(" ( ( 7 ) ) "), 7);
}

TEST(Expression, DomainVariables) {
  EXPECT_EQ(num("'domainX'"), 50);
  EXPECT_EQ(num("'domainY'"), 40);
  EXPECT_EQ(num("'domainZ'"), 30);
  EXPECT_EQ(num("'domainX'-10"), 40);
  EXPECT_EQ(num("'domainY'/2"), 20);
  EXPECT_DOUBLE_EQ(num("'domainZ'/8.0"), 3.75);
  EXPECT_EQ(num("('domainX'+'domainY')/2 - 'domainZ'"), 15);
  EXPECT_EQ(num("'DOMAINX'"), 50);  // names are case-insensitive
}

TEST(Expression, LatticeMarkerAndPhysicalUnits) {
  const Domain d = box(50, 50, 50, 0.01);
  EXPECT_DOUBLE_EQ(num("L 3", d, true), 3);       // lattice units: as written
  EXPECT_DOUBLE_EQ(num("0.25", d, true), 25);     // physical: divided by dx
  EXPECT_DOUBLE_EQ(num("0.25", d, false), 0.25);  // a pure number: never converted
  EXPECT_DOUBLE_EQ(num("L'domainX'/2", d, true), 25);
  const Vec3 v = eval_vector(val("<0.1, 0.2, -0.3>"), d, true);
  EXPECT_DOUBLE_EQ(v.x, 10);
  EXPECT_DOUBLE_EQ(v.y, 20);
  EXPECT_DOUBLE_EQ(v.z, -30);
  EXPECT_EQ(eval_vector(val("L<1,2,3>"), d, true), (Vec3{1, 2, 3}));
  const Range r = eval_range(val("0..0.5"), d, true);
  EXPECT_DOUBLE_EQ(r.lo, 0);
  EXPECT_DOUBLE_EQ(r.hi, 50);
}

TEST(Expression, Vectors) {
  EXPECT_EQ(eval_vector(val("L <-25,-25,75>"), kD), (Vec3{-25, -25, 75}));
  EXPECT_EQ(eval_vector(val("<1 , 1 , 1>"), kD), (Vec3{1, 1, 1}));
  const Vec3 c = eval_vector(val("L <'domainX'/2.0, 'domainY'/2.0, 'domainZ'/2.0>"), kD);
  EXPECT_EQ(c, (Vec3{25, 20, 15}));
  EXPECT_EQ(eval_vector(val("<1,\n 2,\n 3>"), kD), (Vec3{1, 2, 3}));
}

TEST(Expression, Ranges) {
  auto range = [](const std::string& t) { return eval_range(val(t), kD); };
  EXPECT_EQ(range("L 0..'domainX'").hi, 50);
  EXPECT_EQ(range("25..25").lo, 25);
  EXPECT_EQ(range("25..25").hi, 25);
  EXPECT_DOUBLE_EQ(range("0.0..0.017").lo, 0.0);
  EXPECT_DOUBLE_EQ(range("0.0..0.017").hi, 0.017);
  EXPECT_EQ(range("10..'domainX'-10").hi, 40);
  EXPECT_EQ(range("10 .. 'domainY'/2").hi, 20);
  EXPECT_EQ(range("-5..-1").lo, -5);
  EXPECT_DOUBLE_EQ(range("1e-6..2e-6").hi, 2e-6);
  EXPECT_DOUBLE_EQ(range("0.98..1.02").lo, 0.98);
}

TEST(Expression, IntegersRejectFractions) {
  EXPECT_EQ(eval_integer(val("'domainX'/2"), kD), 25);
  EXPECT_EQ(eval_integer(val("1e2"), kD), 100);
  const auto e = error_of([] { eval_integer(val("2.5"), kD); });
  EXPECT_EQ(at(e), "1:3");
  EXPECT_EQ(e.message(), "expected an integer, found '2.5'");
}

TEST(Expression, Words) {
  bool quoted = true;
  EXPECT_EQ(eval_word(val("FIELD_VELOCITY"), &quoted), "FIELD_VELOCITY");
  EXPECT_FALSE(quoted);
  EXPECT_EQ(eval_word(val("\"textures.inc\""), &quoted), "textures.inc");
  EXPECT_TRUE(quoted);
  EXPECT_EQ(eval_word(val("examples/povray/resources/Textures.dat"), &quoted),
            "examples/povray/resources/Textures.dat");
  EXPECT_FALSE(quoted);
  const auto e = error_of([] { eval_word(val("\"a.inc\" junk")); });
  EXPECT_EQ(at(e), "1:10");
  EXPECT_EQ(e.message(), "unexpected text after the quoted string");
}

// --- errors point at the offending place ---------------------------------------------------------------

TEST(ExpressionError, UnknownVariable) {
  const auto e = error_of([] { eval_range(val("L 0..'domainW'"), kD); });
  EXPECT_EQ(at(e), "1:8");
  EXPECT_EQ(e.message(), "unknown variable 'domainW' (known: 'domainX', 'domainY', 'domainZ')");
}

TEST(ExpressionError, VariableWithoutADomain) {
  const auto e = error_of([] { eval_number(val("'domainX'"), Domain{}); });
  EXPECT_EQ(at(e), "1:3");
  EXPECT_NE(e.message().find("needs the domain size"), std::string::npos);
}

TEST(ExpressionError, MalformedVectors) {
  const auto two = error_of([] { eval_vector(val("<1,2>"), kD); });
  EXPECT_EQ(at(two), "1:3");
  EXPECT_EQ(two.message(), "malformed vector: expected 3 components <x,y,z>, found 2");
  const auto open = error_of([] { eval_vector(val("<1,2,3"), kD); });
  EXPECT_EQ(at(open), "1:9");
  EXPECT_EQ(open.message(), "malformed vector: expected '>' to close '<'");
  const auto four = error_of([] { eval_vector(val("L <1,2,3,4>"), kD); });
  EXPECT_EQ(four.message(), "malformed vector: expected 3 components <x,y,z>, found 4");
  const auto junk = error_of([] { eval_vector(val("<1 2 3>"), kD); });
  EXPECT_EQ(at(junk), "1:6");
  EXPECT_EQ(junk.message(), "malformed vector: expected ',' or '>', found '2'");
}

TEST(ExpressionError, MalformedRanges) {
  const auto open = error_of([] { eval_range(val("1.."), kD); });
  EXPECT_EQ(at(open), "1:6");
  EXPECT_EQ(open.message(), "malformed range: expected a value after '..'");
  const auto three = error_of([] { eval_range(val("1..2..3"), kD); });
  EXPECT_EQ(at(three), "1:7");
  EXPECT_EQ(three.message(), "malformed range: more than one '..' (expected a..b)");
  const auto lead = error_of([] { eval_range(val("..2"), kD); });
  EXPECT_EQ(at(lead), "1:3");
}

TEST(ExpressionError, DivisionByZero) {
  const auto e = error_of([] { eval_number(val("L 'domainX'/(5-5)"), kD); });
  EXPECT_EQ(at(e), "1:14");
  EXPECT_EQ(e.message(), "division by zero");
}

TEST(ExpressionError, WrongKindOfValue) {
  EXPECT_EQ(error_of([] { eval_number(val("<1,2,3>"), kD); }).message(),
            "expected a number, found a vector '<1,2,3>'");
  EXPECT_EQ(error_of([] { eval_vector(val("1..2"), kD); }).message(),
            "expected a vector <x,y,z>, found a range '1..2'");
  EXPECT_EQ(error_of([] { eval_range(val("7"), kD); }).message(),
            "expected a range a..b, found a number '7'");
}

TEST(ExpressionError, GarbageAndIncompleteInput) {
  const auto word = error_of([] { eval_number(val("ten"), kD); });
  EXPECT_EQ(at(word), "1:3");
  EXPECT_NE(word.message().find("expected a number"), std::string::npos);
  const auto trailing = error_of([] { eval_number(val("1 2"), kD); });
  EXPECT_EQ(at(trailing), "1:5");
  EXPECT_EQ(trailing.message(), "unexpected '2'");
  EXPECT_EQ(error_of([] { eval_vector(val("L 1,2,3"), kD); }).message(),
            "unexpected ',2,3' (a vector is written <x,y,z>)");
  EXPECT_EQ(at(error_of([] { eval_number(val("(1+2"), kD); })), "1:3");
  EXPECT_EQ(error_of([] { eval_number(val("L"), kD); }).message(), "expected a value after 'L'");
  EXPECT_EQ(error_of([] { eval_number(val("1e"), kD); }).message(),
            "malformed number: expected digits after the exponent 'e'");
  EXPECT_EQ(error_of([] { eval_number(val("'domainX"), kD); }).message(),
            "unterminated variable name: the quote ' is never closed");
  EXPECT_EQ(error_of([] { eval_number(val("1+"), kD); }).message(),
            "expected a number, 'domainX', 'domainY', 'domainZ' or '(', found end of value");
}

TEST(ExpressionError, PlacesSurviveCommentsInsideTheValue) {
  // The cut comment shifts text against the source; the error still points at the real column.
  const auto f = ParameterFile::parse("k L 0 /* comment */ .. 'domainW';");
  const auto e = error_of([&] { eval_range(f.root().keys[0].value, kD); });
  EXPECT_EQ(at(e), "1:24");
}

}  // namespace
}  // namespace povstream::config::test
