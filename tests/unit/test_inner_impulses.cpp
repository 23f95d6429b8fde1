// Impulses inside a rigidly moving fragment (InnerImpulses) against closed forms and their defining equations.
#include "solver/InnerImpulses.hpp"
#include <gtest/gtest.h>
#include <random>

using namespace bcm::solver;

namespace {

// Two unit cubes side by side along x, joined through the face x = 0 by its four corners.
std::vector<InnerPoint> twoCubes()
{
	std::vector<InnerPoint> pts;
	for (double y : { -0.5, 0.5 })
		for (double z : { -0.5, 0.5 }) pts.push_back({ 0, 1, Vec3(0.5, y, z), Vec3(-0.5, y, z), Mat3::Identity() });
	return pts;
}

// The inner impulses of a pair pulled apart along x by F (member 1 needs +F, member 0 the opposite); empty if the
// points do not hold it.
std::vector<Vec3> pulledApart(const std::vector<InnerPoint>& pts, double F, std::vector<MemberLoad>& loads)
{
	InnerImpulses inner;
	if (!inner.factorize(2, pts)) return {};
	loads.assign(2u, MemberLoad());
	loads[1].force = Vec3(F, 0, 0);
	loads[0].force = -loads[1].force;
	return inner.solve(pts, loads);
}

TEST(InnerImpulses, APulledPairSharesThePullEqually)
{
	const auto              pts = twoCubes();
	std::vector<MemberLoad> loads;
	const auto              rho = pulledApart(pts, 4, loads);
	ASSERT_EQ(rho.size(), pts.size());
	for (const Vec3& r : rho) EXPECT_NEAR((r - Vec3(1, 0, 0)).norm(), 0, 1e-13);
}

TEST(InnerImpulses, ATwistIsCarriedByTangentialImpulsesAroundTheFace)
{
	const auto    pts = twoCubes();
	InnerImpulses inner;
	ASSERT_TRUE(inner.factorize(2, pts));
	std::vector<MemberLoad> loads(2u);
	loads[1].moment = Vec3(2, 0, 0); // a torque about the joining axis
	loads[0].moment = -loads[1].moment; // member 0's balance, about its own centre (the force is zero)
	const auto rho  = inner.solve(pts, loads);
	const auto back = loadsOf(2, pts, rho);
	for (int m = 0; m < 2; ++m) {
		EXPECT_NEAR((back[size_t(m)].force - loads[size_t(m)].force).norm(), 0, 1e-13);
		EXPECT_NEAR((back[size_t(m)].moment - loads[size_t(m)].moment).norm(), 0, 1e-13);
	}
	// least norm: no normal part, equal magnitudes, each tangent to the circle through the corners
	for (size_t k = 0; k < pts.size(); ++k) {
		EXPECT_NEAR(rho[k][0], 0, 1e-13);
		EXPECT_NEAR(rho[k].norm(), 2 / (4 * std::sqrt(0.5)), 1e-13);
		EXPECT_NEAR(rho[k].dot(pts[k].rb), 0, 1e-13);
	}
}

TEST(InnerImpulses, AWeightedPointTakesItsShare)
{
	auto pts = twoCubes();
	pts[0].weight = pts[3].weight = 3 * Mat3::Identity(); // opposite corners: the pull's centre stays on the axis
	std::vector<MemberLoad> loads;
	const auto              rho = pulledApart(pts, 8, loads);
	ASSERT_EQ(rho.size(), pts.size());
	EXPECT_NEAR(rho[0][0], 3, 1e-12);
	EXPECT_NEAR(rho[1][0], 1, 1e-12);
}

TEST(InnerImpulses, AComponentWithoutWeightIsNotTaken)
{
	// one corner can take no normal (x) impulse, as a point whose normal impulse is fixed elsewhere: the pull must
	// then be carried without a moment by the three others, the two next to it half each, the opposite one none
	auto pts      = twoCubes();
	pts[0].weight = Mat3::Identity();
	pts[0].weight(0, 0) = 0;
	std::vector<MemberLoad> loads;
	const auto              rho = pulledApart(pts, 3, loads);
	ASSERT_EQ(rho.size(), pts.size());
	EXPECT_NEAR(rho[0][0], 0, 1e-13);
	const auto back = loadsOf(2, pts, rho);
	for (int m = 0; m < 2; ++m) {
		EXPECT_NEAR((back[size_t(m)].force - loads[size_t(m)].force).norm(), 0, 1e-12);
		EXPECT_NEAR((back[size_t(m)].moment - loads[size_t(m)].moment).norm(), 0, 1e-12);
	}
	EXPECT_NEAR(rho[1][0], 1.5, 1e-12);
	EXPECT_NEAR(rho[2][0], 1.5, 1e-12);
	EXPECT_NEAR(rho[3][0], 0, 1e-12);
}

TEST(InnerImpulses, RandomChainsBalanceEveryMember)
{
	std::mt19937                           rng(3);
	std::uniform_real_distribution<double> u(-1, 1);
	for (int trial = 0; trial < 50; ++trial) {
		const int               n = 2 + trial % 7;
		std::vector<Vec3>       centre(static_cast<size_t>(n));
		std::vector<InnerPoint> pts;
		for (int m = 0; m < n; ++m) centre[size_t(m)] = Vec3(m, 0.3 * u(rng), 0.3 * u(rng));
		for (int m = 1; m < n; ++m) // each member joined to one before it by three points
			for (int k = 0; k < 3; ++k) {
				const int  other = int(std::uniform_int_distribution<int>(0, m - 1)(rng));
				const Vec3 x     = 0.5 * (centre[size_t(m)] + centre[size_t(other)]) + 0.3 * Vec3(u(rng), u(rng), u(rng));
				pts.push_back({ other, m, x - centre[size_t(other)], x - centre[size_t(m)], (0.5 + 0.5 * (u(rng) + 1)) * Mat3::Identity() });
			}
		// balanced loads: those of some random inner impulses
		std::vector<Vec3> some;
		for (size_t k = 0; k < pts.size(); ++k) some.push_back(Vec3(u(rng), u(rng), u(rng)));
		const auto    loads = loadsOf(n, pts, some);
		InnerImpulses inner;
		ASSERT_TRUE(inner.factorize(n, pts));
		const auto rho  = inner.solve(pts, loads);
		const auto back = loadsOf(n, pts, rho);
		double     normRho = 0, normSome = 0;
		for (size_t k = 0; k < pts.size(); ++k) {
			normRho += rho[k].squaredNorm() / pts[k].weight(0, 0);
			normSome += some[k].squaredNorm() / pts[k].weight(0, 0);
		}
		EXPECT_LE(normRho, normSome * (1 + 1e-12)); // the least norm among impulses with these loads
		for (int m = 0; m < n; ++m) {
			EXPECT_NEAR((back[size_t(m)].force - loads[size_t(m)].force).norm(), 0, 1e-11);
			EXPECT_NEAR((back[size_t(m)].moment - loads[size_t(m)].moment).norm(), 0, 1e-11);
		}
	}
}

TEST(InnerImpulses, MembersNotHeldTogetherAreRefused)
{
	// two points only: the pair can turn about the line through them
	std::vector<InnerPoint> pts = { { 0, 1, Vec3(0.5, 0, -0.5), Vec3(-0.5, 0, -0.5), Mat3::Identity() }, { 0, 1, Vec3(0.5, 0, 0.5), Vec3(-0.5, 0, 0.5), Mat3::Identity() } };
	InnerImpulses           inner;
	EXPECT_FALSE(inner.factorize(2, pts));
	EXPECT_FALSE(inner.factorized());
	// a third member joined to nothing
	EXPECT_FALSE(inner.factorize(3, twoCubes()));
}

} // namespace
