#include "law/InterfaceLaw.hpp"
#include "law/LocalSolvers.hpp"
#include <gtest/gtest.h>
#include <random>

using namespace bcm::law;

namespace {
// A symmetric positive definite block far from diagonal (strong normal–tangential coupling).
Mat3 coupledW()
{
	Mat3 A;
	A << 2.0, 0.9, -0.6, 0.9, 1.5, 0.4, -0.6, 0.4, 1.2;
	return A;
}
}

TEST(MinimizeInDisk, InteriorAndBoundary)
{
	Mat2 S;
	S << 2, 0.5, 0.5, 1;
	const Vec2 d(1, -1);
	const Vec2 inside = minimizeInDisk(S, d, 10);
	EXPECT_NEAR((S * inside + d).norm(), 0, 1e-15);
	const Vec2 x = minimizeInDisk(S, d, 0.1);
	EXPECT_NEAR(x.norm(), 0.1, 1e-15);
	// KKT on the circle: S x + d = -λ x with λ > 0
	const Vec2   g      = S * x + d;
	const double lambda = -g.dot(x) / x.squaredNorm();
	EXPECT_GT(lambda, 0);
	EXPECT_NEAR((g + lambda * x).norm(), 0, 1e-13);
	EXPECT_EQ(minimizeInDisk(S, d, 0), Vec2::Zero());
}

TEST(Cohesive, ClosedAndStuckWithinTheCaps)
{
	const Mat3 W = Mat3::Identity();
	// pulled apart (c_n > 0 means opening) by less than the cap: the interface holds, u = 0
	const Vec3 r = solveCohesive(W, Vec3(0.5, 0.2, -0.1), 1.0, 1.0);
	EXPECT_NEAR((r - Vec3(-0.5, -0.2, 0.1)).norm(), 0, 1e-15);
}

TEST(Cohesive, OpensAtTheTensionCap)
{
	const Vec3 r = solveCohesive(Mat3::Identity(), Vec3(3.0, 0, 0), 1.0, 1.0);
	EXPECT_DOUBLE_EQ(r[0], -1.0); // u_n = 2 > 0: open, pulling with C_n s h
	EXPECT_EQ(r.tail<2>(), Vec2::Zero());
}

TEST(Cohesive, CompressionIsUnlimited)
{
	const Vec3 r = solveCohesive(Mat3::Identity(), Vec3(-50, 0, 0), 1.0, 1.0);
	EXPECT_DOUBLE_EQ(r[0], 50);
}

TEST(Cohesive, SlipsAtTheShearCap)
{
	const Vec3 r = solveCohesive(Mat3::Identity(), Vec3(0, 3, 4), 1.0, 2.0);
	EXPECT_NEAR((r - Vec3(0, -1.2, -1.6)).norm(), 0, 1e-15); // |r_t| = 2 opposite to the slip velocity
}

TEST(Cohesive, CoupledBlockSatisfiesTheLawExactly)
{
	const Mat3      W = coupledW();
	std::mt19937    rng(3);
	std::normal_distribution<double> n(0, 2);
	for (int k = 0; k < 200; ++k) {
		const Vec3   c(n(rng), n(rng), n(rng));
		const double tn = std::abs(n(rng)), ts = std::abs(n(rng));
		const Vec3   r = solveCohesive(W, c, tn, ts);
		EXPECT_LT(cohesiveResidual(r, W * r + c, tn, ts), 1e-12) << k;
	}
}

TEST(Cohesive, HintsOfTheLastSolveGiveTheSameImpulse)
{
	// a point solved again with what its last solve found (a sweep's case), right or wrong about the
	// tension cap: the same optimum as a solve from nothing, to round-off
	const CohesiveOperator W(coupledW());
	std::mt19937           rng(5);
	std::normal_distribution<double> n(0, 2);
	int bound = 0, free = 0;
	for (int k = 0; k < 400; ++k) {
		const Vec3   c(n(rng), n(rng), n(rng));
		const double tn = std::abs(n(rng)), ts = std::abs(n(rng));
		const Vec3   cold = solveCohesive(W, c, tn, ts);
		CohesiveHints last;
		solveCohesive(W, Vec3(c + 0.3 * Vec3(n(rng), n(rng), n(rng))), tn, ts, &last); // a neighbouring problem
		for (bool guess : { false, true }) {
			CohesiveHints hints = last;
			hints.tensionBound  = guess;
			const Vec3 r        = solveCohesive(W, c, tn, ts, &hints);
			EXPECT_LT((r - cold).norm(), 1e-13 * (1 + cold.norm())) << k << (guess ? " tried bound" : " tried free");
			EXPECT_EQ(hints.tensionBound, cold[0] == -tn) << k; // what it found, for the next solve
		}
		(cold[0] == -tn ? bound : free)++;
	}
	EXPECT_GT(bound, 50);
	EXPECT_GT(free, 50);
}

TEST(SignoriniCoulomb, SeparatingGivesNoImpulse)
{
	const Mat3 W = Mat3::Identity();
	EXPECT_EQ(solveSignoriniCoulomb(W, W, Vec3(1, 5, 0), 0.5, Vec3::Zero()), Vec3::Zero());
}

TEST(SignoriniCoulomb, StickInsideTheCone)
{
	const Mat3 W = Mat3::Identity();
	const Vec3 r = solveSignoriniCoulomb(W, W, Vec3(-2, 0.5, 0), 0.5, Vec3::Zero());
	EXPECT_NEAR((r - Vec3(2, -0.5, 0)).norm(), 0, 1e-15);
}

TEST(SignoriniCoulomb, SlideOnTheConeBoundary)
{
	const Mat3 W = Mat3::Identity();
	const Vec3 r = solveSignoriniCoulomb(W, W, Vec3(-2, 3, 4), 0.5, Vec3::Zero());
	// r_n = 2 closes the normal gap; r_t = -μ r_n along the slip direction (0.6, 0.8)
	EXPECT_NEAR((r - Vec3(2, -0.6, -0.8)).norm(), 0, 1e-13);
}

TEST(SignoriniCoulomb, FrictionlessSlides)
{
	const Mat3 W = Mat3::Identity();
	EXPECT_NEAR((solveSignoriniCoulomb(W, W, Vec3(-2, 3, 4), 0, Vec3::Zero()) - Vec3(2, 0, 0)).norm(), 0, 1e-15);
}

TEST(SignoriniCoulomb, CoupledBlockSatisfiesTheLawExactly)
{
	const Mat3      W = coupledW(), Winv = W.inverse();
	std::mt19937    rng(5);
	std::normal_distribution<double> n(0, 2);
	for (double mu : { 0.1, 0.4, 1.0 })
		for (int k = 0; k < 200; ++k) {
			const Vec3 c(n(rng), n(rng), n(rng));
			const Vec3 r = solveSignoriniCoulomb(W, Winv, c, mu, Vec3::Zero());
			EXPECT_LT(signoriniCoulombResidual(r, W * r + c, mu), 1e-10) << "mu " << mu << " case " << k;
		}
}

TEST(InterfaceState, AccumulatesOpeningOnlyAtTheCap)
{
	CohesivePoint q;
	q.area = 2;
	accumulate(q, Vec3(-1, 0, 0), Vec3(0.5, 0, 0), 0.1, 1.0, 1.0); // at the tension cap, opening
	EXPECT_DOUBLE_EQ(q.opening, 0.05);
	accumulate(q, Vec3(-0.3, 0, 0), Vec3(1e-17, 0, 0), 0.1, 1.0, 1.0); // inside the cap: closed
	EXPECT_EQ(q.opening, 0);
	accumulate(q, Vec3(0, 1, 0), Vec3(0, -2, 0), 0.1, 1.0, 1.0); // on the shear cap: slips
	EXPECT_DOUBLE_EQ(q.slip[0], -0.2);
}

TEST(InterfaceState, WorkFailureAndStoredEnergy)
{
	const InterfaceParameters p { 2.0, 3.0, 1.0, 10.0 };
	std::vector<CohesivePoint> pts(2);
	pts[0].area    = 1;
	pts[1].area    = 3;
	pts[0].opening = 0.4;
	pts[1].slip    = Vec2(0.3, 0.4);
	const Work w = interfaceWork(pts, p);
	EXPECT_DOUBLE_EQ(w.Gn, 2.0 * 0.4 / 4);
	EXPECT_DOUBLE_EQ(w.Gt, 3.0 * 3 * 0.5 / 4);
	EXPECT_EQ(failureMode(w, p), Failure::None);
	EXPECT_DOUBLE_EQ(storedEnergy(pts, p), 2.0 * 0.4 + 3.0 * 3 * 0.5);
	pts[0].opening = 2.0;
	EXPECT_EQ(failureMode(interfaceWork(pts, p), p), Failure::Normal);
	EXPECT_EQ(failureMode(Work { 0, 0 }, InterfaceParameters { 1, 1, 0, 1 }), Failure::Normal); // G_f = 0 fails at once
}

TEST(InterfaceState, WorkFractionIsOneExactlyWhereTheInterfaceFails)
{
	const InterfaceParameters p { 2.0, 3.0, 1.0, 10.0 };
	EXPECT_DOUBLE_EQ(workFraction(Work { 0.5, 2.0 }, p), 0.5);  // the normal mode is the nearer
	EXPECT_DOUBLE_EQ(workFraction(Work { 0.5, 7.0 }, p), 0.7);  // the tangential one
	EXPECT_DOUBLE_EQ(workFraction(Work { 0, 0 }, p), 0.0);
	for (double gn : { 0.0, 0.5, 0.999, 1.0, 1.5 })
		for (double gt : { 0.0, 9.99, 10.0, 12.0 }) {
			const Work w { gn, gt };
			EXPECT_EQ(workFraction(w, p) >= 1, failureMode(w, p) != Failure::None) << gn << " " << gt;
		}
	EXPECT_DOUBLE_EQ(workFraction(Work { 0, 0 }, InterfaceParameters { 1, 1, 0, 1 }), 1.0); // G_f = 0: failed at once
}

TEST(InterfaceState, PerPointFailureUsesThePointsOwnWork)
{
	// the interface's mean work is below G_f, the most-open point's own work is not: per-point failure
	// breaks that point first, the whole-interface test does not yet
	const InterfaceParameters  p { 2.0, 3.0, 1.0, 10.0 };
	std::vector<CohesivePoint> pts(3);
	for (auto& q : pts) q.area = 1;
	pts[0].opening = 0.6; // C_n Δ_n = 1.2 >= 1
	pts[1].opening = 0.2;
	pts[2].slip    = Vec2(3.0, 4.0); // C_t |Δ_t| = 15 >= 10
	EXPECT_EQ(failureMode(interfaceWork(pts, p), p), Failure::None);
	EXPECT_DOUBLE_EQ(pointWork(pts[0], p).Gn, 1.2);
	EXPECT_EQ(failureMode(pointWork(pts[0], p), p), Failure::Normal);
	EXPECT_EQ(failureMode(pointWork(pts[1], p), p), Failure::None);
	EXPECT_DOUBLE_EQ(pointWork(pts[2], p).Gt, 15.0);
	EXPECT_EQ(failureMode(pointWork(pts[2], p), p), Failure::Tangential);
	// a uniform opening: each point's work is the interface's, both tests agree
	for (auto& q : pts) q = CohesivePoint { 1.0, 0.5, Vec2::Zero() };
	EXPECT_EQ(failureMode(interfaceWork(pts, p), p), Failure::Normal);
	for (const auto& q : pts) EXPECT_EQ(failureMode(pointWork(q, p), p), Failure::Normal);
}

TEST(ContactShift, GapAndRestitution)
{
	const Vec3 s = contactShift(0.2, Vec3(-3, 1, 0), 0.5, 0.0, 0.1);
	EXPECT_DOUBLE_EQ(s[0], 0.5 * -3 + 1.5 * 2.0);
	EXPECT_EQ(contactShift(-0.1, Vec3(2, 0, 0), 0.5, 0, 0.1), Vec3::Zero()); // penetrated: no push-out, separating: no restitution
}

TEST(MinimizeInDisk, MultiplierHintsFromEitherSideGiveTheSameSolution)
{
	Mat2 S;
	S << 3, 0.8, 0.8, 0.5; // anisotropic: the secular equation is not trivial
	const Vec2   d(2, -1.5);
	double       exact = -1;
	const Vec2   x     = minimizeInDisk(DiskOperator(S), d, 0.3, &exact);
	EXPECT_GT(exact, 0);
	for (double hint : { 0.0, 0.5 * exact, 0.99 * exact, 1.01 * exact, 10 * exact, 1e6 }) {
		double     lambda = hint;
		const Vec2 y      = minimizeInDisk(DiskOperator(S), d, 0.3, &lambda);
		EXPECT_NEAR((y - x).norm(), 0, 1e-14) << "hint " << hint;
		EXPECT_NEAR(lambda, exact, 1e-12 * exact) << "hint " << hint;
	}
	double inside = 7;
	minimizeInDisk(DiskOperator(S), d, 100, &inside);
	EXPECT_EQ(inside, 0); // interior solution: no multiplier
}

// Halley's iteration (cubic) on the secular equation, stopped after a step below 1e-4 of the shifted smallest eigenvalue:
// the KKT conditions on the circle must hold to round-off whatever the anisotropy and wherever the hint starts it.
TEST(MinimizeInDisk, KktHoldsOverRandomAnisotropicProblemsFromAnyHint)
{
	std::mt19937                           rng(7);
	std::uniform_real_distribution<double> logEigen(0, std::log(1000.)), angle(0, 2 * M_PI), logSize(-3, 8);
	int                                    boundary = 0;
	for (int trial = 0; trial < 500; ++trial) {
		const double       a = angle(rng), b = angle(rng);
		const Eigen::Matrix2d Q = Eigen::Rotation2Dd(a).toRotationMatrix();
		const Mat2         S = Q * Vec2(std::exp(logEigen(rng)), std::exp(logEigen(rng))).asDiagonal() * Q.transpose();
		const Vec2         d = std::exp(logSize(rng)) * Vec2(std::cos(b), std::sin(b));
		const double       radius = 1;
		double             exact  = -1;
		const Vec2         x      = minimizeInDisk(DiskOperator(S), d, radius, &exact);
		if (exact == 0) continue; // inside the disk
		++boundary;
		const double scale = (S * x).norm() + d.norm();
		for (double hint : { 0.0, 1e-3 * exact, 0.5 * exact, 0.999 * exact, 1.001 * exact, 3 * exact, 1e3 * exact }) {
			double     lambda = hint;
			const Vec2 y      = minimizeInDisk(DiskOperator(S), d, radius, &lambda);
			ASSERT_TRUE(y.allFinite()) << "trial " << trial << " hint " << hint;
			EXPECT_NEAR(y.norm(), radius, 1e-15) << "trial " << trial;
			// S y + d = -λ y, λ > 0
			EXPECT_GT(lambda, 0);
			EXPECT_LT((S * y + d + lambda * y).norm(), 1e-11 * scale) << "trial " << trial << " hint " << hint;
			EXPECT_LT((y - x).norm(), 1e-11) << "trial " << trial << " hint " << hint;
		}
	}
	EXPECT_GT(boundary, 200); // about half the cases: |S⁻¹d| > 1
}

TEST(InterfaceState, PlasticReadingKeepsTheOpeningAndSlipWhenStuck)
{
	CohesivePoint q;
	q.area    = 2;
	q.opening = 1e-9;
	q.slip    = Vec2(3e-9, -4e-9);
	const double h = 1e-7, T = 1, S = 1;
	EXPECT_EQ(cohesiveShift(q, h, Reading::Plastic), Vec3::Zero()); // no pull-back
	EXPECT_NEAR((cohesiveShift(q, h) - Vec3(1e-9, 3e-9, -4e-9) / h).norm(), 0, 1e-12);
	CohesivePoint kept = q, reset = q;
	accumulate(kept, Vec3(0.2, 0.1, 0), Vec3::Zero(), h, T, S, Reading::Plastic); // stuck inside the caps
	accumulate(reset, Vec3(0.2, 0.1, 0), Vec3::Zero(), h, T, S);
	EXPECT_EQ(kept.opening, q.opening);
	EXPECT_EQ(kept.slip, q.slip);
	EXPECT_EQ(reset.opening, 0);
	EXPECT_EQ(reset.slip, Vec2::Zero());
	// at the tension cap and slipping: both grow by h u, and the plastic work is C s (ΔΔ_n + |ΔΔ_t|)
	CohesivePoint grown = q;
	accumulate(grown, Vec3(-T, 0, S), Vec3(0.01, 0, 0.02), h, T, S, Reading::Plastic);
	EXPECT_NEAR(grown.opening, 1e-9 + h * 0.01, 1e-22);
	EXPECT_NEAR(grown.slip[1], -4e-9 + h * 0.02, 1e-22);
	const InterfaceParameters p { 1e6, 2e6, 1, 1 };
	EXPECT_NEAR(plasticWork(q, grown, p), 2 * (1e6 * h * 0.01 + 2e6 * h * 0.02), 1e-15);
}

TEST(InterfaceLaw, ARigidMotionHoldsOpenedAndSlippedComponentsOfTheReversibleReadingOnly)
{
	CohesivePoint q;
	EXPECT_FALSE(normalHeld(q, Reading::Reversible));
	EXPECT_FALSE(tangentHeld(q, Reading::Reversible));
	q.opening = 1e-10; // opened, not slipped
	EXPECT_TRUE(normalHeld(q, Reading::Reversible));
	EXPECT_FALSE(tangentHeld(q, Reading::Reversible));
	q.opening = 0;
	q.slip    = Vec2(0, -1e-12); // slipped, closed
	EXPECT_FALSE(normalHeld(q, Reading::Reversible));
	EXPECT_TRUE(tangentHeld(q, Reading::Reversible));
	q.opening = 1e-10; // the plastic reading keeps Δ as a permanent displacement: nothing held
	EXPECT_FALSE(normalHeld(q, Reading::Plastic));
	EXPECT_FALSE(tangentHeld(q, Reading::Plastic));
}
