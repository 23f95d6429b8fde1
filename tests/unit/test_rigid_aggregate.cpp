// Mass properties and rigid motion of bodies taken as one rigid body, against closed forms.
#include "solver/RigidAggregate.hpp"
#include <gtest/gtest.h>

using namespace bcm::solver;

namespace {

// Unit cube of mass m at x: inertia m/6 about its centre.
Member cube(double m, const Vec3& x) { return { m, x, Mat3::Identity() * (m / 6) }; }

TEST(RigidAggregate, TwoCubesHaveTheParallelAxisInertia)
{
	const auto a = combine({ cube(1, Vec3(-1, 0, 0)), cube(3, Vec3(1, 0, 0)) });
	EXPECT_DOUBLE_EQ(a.mass, 4);
	EXPECT_NEAR((a.centre - Vec3(0.5, 0, 0)).norm(), 0, 1e-15);
	// about x: the cubes' own inertias only; about y and z: plus Σ m d² = 1·1.5² + 3·0.5² = 3
	EXPECT_NEAR(a.inertia(0, 0), 4. / 6, 1e-14);
	EXPECT_NEAR(a.inertia(1, 1), 4. / 6 + 3, 1e-14);
	EXPECT_NEAR(a.inertia(2, 2), 4. / 6 + 3, 1e-14);
	EXPECT_NEAR(a.inertia(0, 1), 0, 1e-14);
}

TEST(RigidAggregate, ARigidMotionIsKeptAndCarriesTheSameEnergy)
{
	const std::vector<Member> m = { cube(1, Vec3(0, 0, 0)), cube(2, Vec3(1, 0.5, 0)), cube(0.5, Vec3(0.2, -1, 0.7)) };
	const auto                a = combine(m);
	const Twist               rigid { Vec3(0.3, -0.2, 1), Vec3(2, -1, 0.5) };
	std::vector<Twist>        v;
	for (const Member& x : m) v.push_back(memberMotion(a, rigid, x.position));
	const Twist back = rigidMotion(a, m, v);
	EXPECT_NEAR((back.v - rigid.v).norm(), 0, 1e-13);
	EXPECT_NEAR((back.w - rigid.w).norm(), 0, 1e-13);
	EXPECT_NEAR(kineticEnergy(a, rigid), kineticEnergy(m, v), 1e-13 * kineticEnergy(m, v));
}

TEST(RigidAggregate, SeparatingCubesLoseTheirRelativeKineticEnergy)
{
	// equal cubes moving apart along x at ±1: no net momentum, no angular momentum about the centre
	const std::vector<Member> m = { cube(1, Vec3(-1, 0, 0)), cube(1, Vec3(1, 0, 0)) };
	const auto                a = combine(m);
	const Twist               r = rigidMotion(a, m, { { Vec3(-1, 0, 0), Vec3::Zero() }, { Vec3(1, 0, 0), Vec3::Zero() } });
	EXPECT_NEAR(r.v.norm(), 0, 1e-15);
	EXPECT_NEAR(r.w.norm(), 0, 1e-15);
	// sliding past each other along y (±1): the pair spins about z with L = 2 = I ω, I = 2/6 + 2
	const Twist s = rigidMotion(a, m, { { Vec3(0, -1, 0), Vec3::Zero() }, { Vec3(0, 1, 0), Vec3::Zero() } });
	EXPECT_NEAR(s.w[2], 2 / (2. / 6 + 2), 1e-14);
	const double before = kineticEnergy(m, { { Vec3(0, -1, 0), Vec3::Zero() }, { Vec3(0, 1, 0), Vec3::Zero() } });
	EXPECT_LT(kineticEnergy(a, s), before);
}

TEST(RigidAggregate, MasslessMembersAreRejected)
{
	EXPECT_THROW(combine({ cube(0, Vec3::Zero()) }), std::invalid_argument);
}

} // namespace
