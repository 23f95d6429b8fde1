#include "common/Validation.hpp"
#include <cmath>
#include <gtest/gtest.h>
#include <limits>

using bcm::Range;

TEST(Range, NonNegativeAcceptsZeroRejectsNegativeAndNonFinite)
{
	const Range r = Range::nonNegative();
	EXPECT_TRUE(r.contains(0.));
	EXPECT_TRUE(r.contains(1e30));
	EXPECT_FALSE(r.contains(-1e-300));
	EXPECT_FALSE(r.contains(std::nan("")));
	EXPECT_FALSE(r.contains(std::numeric_limits<double>::infinity()));
}

TEST(Range, PositiveRejectsZero)
{
	EXPECT_FALSE(Range::positive().contains(0.));
	EXPECT_TRUE(Range::positive().contains(1e-300));
}

TEST(Range, ClosedIncludesBothBounds)
{
	const Range r = Range::closed(0, 1);
	EXPECT_TRUE(r.contains(0.));
	EXPECT_TRUE(r.contains(1.));
	EXPECT_FALSE(r.contains(1.0000001));
	EXPECT_EQ(r.describe(), "[0, 1]");
}

TEST(RangeViolation, MessageNamesParameterValueAndRange)
{
	EXPECT_EQ(bcm::rangeViolation("X.en", 0.5, Range::closed(0, 1), "restitution"), "");
	const std::string msg = bcm::rangeViolation("X.Cn", -2, Range::nonNegative(), "tensile strength C_n [Pa]");
	EXPECT_NE(msg.find("X.Cn = -2"), std::string::npos) << msg;
	EXPECT_NE(msg.find("[0, inf)"), std::string::npos) << msg;
	EXPECT_THROW(bcm::requireInRange("X.Cn", std::nan(""), Range::nonNegative(), "C_n"), std::invalid_argument);
}
