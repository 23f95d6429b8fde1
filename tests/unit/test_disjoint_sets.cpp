// Union–find: sets and their smallest-member representatives.
#include "common/DisjointSets.hpp"
#include <gtest/gtest.h>

TEST(DisjointSets, SetsAreRepresentedByTheirSmallestMemberWhateverTheOrderOfUnions)
{
	bcm::DisjointSets s(6);
	s.unite(5, 3);
	s.unite(4, 5);
	s.unite(1, 2);
	EXPECT_EQ(s.find(4), 3);
	EXPECT_EQ(s.find(5), 3);
	EXPECT_EQ(s.find(2), 1);
	EXPECT_EQ(s.find(0), 0);
	s.unite(4, 2); // joins {3, 4, 5} and {1, 2}
	for (int i : { 1, 2, 3, 4, 5 }) EXPECT_EQ(s.find(i), 1) << i;
	EXPECT_EQ(s.find(0), 0);
}
