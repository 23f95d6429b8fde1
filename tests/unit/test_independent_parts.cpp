#include "solver/IndependentParts.hpp"
#include "SolverFixtures.hpp"
#include <algorithm>
#include <gtest/gtest.h>

using namespace bcm::solver;

namespace {
// Vertical chains of unit masses standing on one fixed base (body 0), linked by cohesive points and given a free velocity
// of -1 (one gravity impulse): chain c's bodies follow the chains before it, and its links carry n, n-1, ..., 1.
struct Chains {
	std::vector<BodyDofs> bodies;
	std::vector<Point>    points;
	std::vector<std::vector<size_t>> pointsOf; // each chain's points, bottom up
};
// The chains' points stored interleaved (the first link of each chain, then the second ones, ...), so that a part's
// points are not contiguous.
Chains chains(const std::vector<int>& lengths)
{
	Chains c;
	c.bodies.push_back(fixtures::ground());
	std::vector<int> first;
	for (int n : lengths) {
		first.push_back(int(c.bodies.size()));
		for (int i = 0; i < n; ++i) {
			BodyDofs b;
			b.v = Vec3(0, 0, -1);
			b.w.setZero();
			b.invMass = Vec3::Ones();
			b.invInertia.setZero();
			c.bodies.push_back(b);
		}
	}
	c.pointsOf.resize(lengths.size());
	const int longest = *std::max_element(lengths.begin(), lengths.end());
	for (int level = 0; level < longest; ++level)
		for (size_t j = 0; j < lengths.size(); ++j)
			if (level < lengths[j]) {
				c.pointsOf[j].push_back(c.points.size());
				c.points.push_back(fixtures::verticalLink(level == 0 ? 0 : first[j] + level - 1, first[j] + level));
			}
	for (Point& p : c.points) computeDelassus(c.bodies, p);
	return c;
}
Settings tight()
{
	Settings s;
	s.tolerance = 1e-12;
	s.maxSweeps = 5000;
	return s;
}
}

TEST(IndependentParts, PointsAreJoinedThroughMovingBodiesOnly)
{
	Chains c = chains({ 3, 5 });
	// the fixed base carries both chains and joins nothing
	std::vector<Part> parts = independentParts(c.points, c.bodies);
	ASSERT_EQ(parts.size(), 2u);
	EXPECT_EQ(parts[0].points, c.pointsOf[0]);
	EXPECT_EQ(parts[1].points, c.pointsOf[1]);
	EXPECT_EQ(parts[0].bodies, (std::vector<size_t> { 0, 1, 2, 3 }));
	EXPECT_EQ(parts[1].bodies, (std::vector<size_t> { 0, 4, 5, 6, 7, 8 }));
	// a point between the two chains' tops makes them one
	c.points.push_back(fixtures::verticalLink(3, 8));
	parts = independentParts(c.points, c.bodies);
	ASSERT_EQ(parts.size(), 1u);
	EXPECT_EQ(parts[0].points.size(), c.points.size());
}

TEST(IndependentParts, EachPartIsSolvedToTheBitAsItWouldBeAlone)
{
	Chains       both = chains({ 3, 12 });
	const Report rep  = solveByParts(both.bodies, both.points, tight(), solve);
	EXPECT_EQ(rep.parts, 2);
	EXPECT_TRUE(rep.converged);
	long updates = 0;
	int  sweeps  = 0;
	for (size_t j = 0; j < 2; ++j) {
		const int n     = j == 0 ? 3 : 12;
		Chains    alone = chains({ n });
		const Report r  = solve(alone.bodies, alone.points, tight());
		updates += r.updates;
		sweeps = std::max(sweeps, r.sweeps);
		for (int k = 0; k < n; ++k) {
			const Point& p = both.points[both.pointsOf[j][size_t(k)]];
			EXPECT_EQ(p.r, alone.points[size_t(k)].r) << "chain " << j << ", link " << k;
			EXPECT_EQ(both.bodies[size_t(p.b)].v, alone.bodies[size_t(k + 1)].v);
			EXPECT_NEAR(p.r[0], n - k, 1e-9); // it carries the masses above it
			// the whole problem's body indices are back
			EXPECT_EQ(p.b, int(j == 0 ? k + 1 : 4 + k));
		}
	}
	// the step's sweeps are its longest part's, its updates all of them
	EXPECT_EQ(rep.sweeps, sweeps);
	EXPECT_EQ(rep.updates, updates);
	// the base is never written
	EXPECT_EQ(both.bodies[0].v, Vec3::Zero());
}

TEST(IndependentParts, APartSweepsInTheWholeProblemsOrderRestrictedToIt)
{
	// the whole problem swept top down: each chain alone swept top down
	Chains   both = chains({ 4, 6 });
	Settings s    = tight();
	for (size_t k = both.points.size(); k-- > 0;) s.baseOrder.push_back(k);
	solveByParts(both.bodies, both.points, s, solve);
	for (size_t j = 0; j < 2; ++j) {
		const int n     = j == 0 ? 4 : 6;
		Chains    alone = chains({ n });
		Settings  t     = tight();
		for (int k = n; k-- > 0;) t.baseOrder.push_back(size_t(k));
		solve(alone.bodies, alone.points, t);
		for (int k = 0; k < n; ++k) EXPECT_EQ(both.points[both.pointsOf[j][size_t(k)]].r, alone.points[size_t(k)].r) << "chain " << j << ", link " << k;
	}
}

TEST(IndependentParts, OnePartOrSlabsAreSolvedAsOneProblem)
{
	Chains       one  = chains({ 5 });
	Chains       ref  = chains({ 5 });
	const Report rep  = solveByParts(one.bodies, one.points, tight(), solve);
	const Report r    = solve(ref.bodies, ref.points, tight());
	EXPECT_EQ(rep.parts, 1);
	EXPECT_EQ(rep.sweeps, r.sweeps);
	for (size_t k = 0; k < 5; ++k) EXPECT_EQ(one.points[k].r, ref.points[k].r);
	// with domains the slabs are the whole problem's: not split
	Chains   two = chains({ 2, 3 });
	Settings s   = tight();
	s.domains    = 2;
	EXPECT_EQ(solveByParts(two.bodies, two.points, s, solve).parts, 1);
}

TEST(IndependentParts, PartsSolvedSideBySideGiveTheSameBitsAsOneAfterTheOther)
{
	Chains   one = chains({ 3, 9, 5, 12, 2 }), two = chains({ 3, 9, 5, 12, 2 });
	Settings s   = tight();
	const Report a = solveByParts(one.bodies, one.points, s, solve);
	s.threads      = 2;
	const Report b = solveByParts(two.bodies, two.points, s, solve);
	EXPECT_EQ(a.parts, 5);
	EXPECT_EQ(b.parts, 5);
	EXPECT_EQ(a.sweeps, b.sweeps);
	EXPECT_EQ(a.updates, b.updates);
	for (size_t k = 0; k < one.points.size(); ++k) EXPECT_EQ(one.points[k].r, two.points[k].r) << "point " << k;
	for (size_t i = 0; i < one.bodies.size(); ++i) EXPECT_EQ(one.bodies[i].v, two.bodies[i].v) << "body " << i;
}

TEST(IndependentParts, APartPosedAgainUnchangedKeepsItsSolutionAndTheOthersAreSolvedAgain)
{
	SolvedParts kept;
	Chains      first = chains({ 4, 7 });
	const Report a    = solveByParts(first.bodies, first.points, tight(), solve, &kept);
	EXPECT_EQ(kept.entries.size(), 2u);
	EXPECT_EQ(kept.reused, 0);
	// the same problem again, but the second chain pushed harder: the first chain is reused, the second solved again
	Chains again = chains({ 4, 7 });
	for (size_t i = 5; i < again.bodies.size(); ++i) again.bodies[i].v = Vec3(0, 0, -3);
	Chains       fresh = again;
	const Report b     = solveByParts(again.bodies, again.points, tight(), solve, &kept);
	const Report c     = solveByParts(fresh.bodies, fresh.points, tight(), solve);
	EXPECT_EQ(kept.reused, 1);
	EXPECT_EQ(kept.entries.size(), 3u);
	for (size_t k = 0; k < again.points.size(); ++k) EXPECT_EQ(again.points[k].r, fresh.points[k].r) << "point " << k;
	for (size_t i = 0; i < again.bodies.size(); ++i) EXPECT_EQ(again.bodies[i].v, fresh.bodies[i].v) << "body " << i;
	EXPECT_NEAR(again.points[again.pointsOf[1][0]].r[0], 21, 1e-9); // the base carries 7 masses at 3
	// the reused part did no work: only the second chain's updates are counted
	EXPECT_LT(b.updates, c.updates);
	EXPECT_EQ(a.parts, 2);
}
