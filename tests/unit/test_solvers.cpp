// The step solvers (NLGS and proximal Newton) on small scenes with closed-form answers, and against
// each other: a resting stack, a pulled bonded pair, a bonded cluster hit from below.
#include "solver/LawResidual.hpp"
#include "solver/Nlgs.hpp"
#include "solver/ProblemFile.hpp"
#include "solver/ProximalNewton.hpp"
#include "SolverFixtures.hpp"
#include <cmath>
#include <fstream>
#include <random>
#include <gtest/gtest.h>
#include <set>
#include <sstream>

using namespace bcm::solver;

namespace {

const double h = 1e-4, g = 9.81;

// Unit-density cubes of side `side`: mass side³, inertia side⁵/6.
BodyDofs cube(double side, const Vec3& v = Vec3::Zero())
{
	BodyDofs b;
	const double m = side * side * side;
	b.v            = v;
	b.w.setZero();
	b.invMass.setConstant(1 / m);
	b.invInertia = Mat3::Identity() * (6 / (m * side * side));
	return b;
}

using fixtures::ground;

struct Scene {
	std::vector<BodyDofs> bodies;
	std::vector<Vec3>     centres;
	std::vector<Point>    points;

	int add(const BodyDofs& b, const Vec3& centre)
	{
		bodies.push_back(b);
		centres.push_back(centre);
		return int(bodies.size()) - 1;
	}
	// Gravity's free step on every dynamic body.
	void fall()
	{
		for (BodyDofs& b : bodies)
			if (b.invMass[2] > 0) b.v[2] -= g * h;
	}
	// The four corners of the square face between a (below) and b (above), at height z, half-width s.
	void squareFace(int a, int b, double z, double s, Law law, double capPerPoint = 0, double mu = 0)
	{
		for (double x : { -s, s })
			for (double y : { -s, s }) point(a, b, Vec3(centres[b][0] + x, centres[b][1] + y, z), Vec3::UnitZ(), law, capPerPoint, mu);
	}
	void point(int a, int b, const Vec3& x, const Vec3& n, Law law, double cap, double mu)
	{
		Point p;
		p.a = a;
		p.b = b;
		p.ra = x - centres[a];
		p.rb = x - centres[b];
		const Vec3 t1 = n.unitOrthogonal();
		p.frame << n, t1, n.cross(t1);
		p.law = law;
		computeDelassus(bodies, p);
		p.shift.setZero();
		p.r.setZero();
		p.law        = law;
		p.mu         = mu;
		p.tensionCap = p.shearCap = cap;
		p.uRef                    = localVelocity(bodies, p);
		points.push_back(p);
	}
};

Settings tightNlgs()
{
	Settings s;
	s.tolerance     = 1e-12;
	s.maxSweeps     = 200000;
	s.andersonDepth = 0;
	return s;
}

// Tight: the laws' residual at NLGS's scale (testRho 1) to 10⁻¹⁰.
NewtonSettings tightNewton()
{
	NewtonSettings s;
	s.tolerance = 1e-10;
	return s;
}

double totalNormal(const std::vector<Point>& pts, int a, int b)
{
	double sum = 0;
	for (const Point& p : pts)
		if (p.a == a && p.b == b) sum += p.r[0];
	return sum;
}

// A stack of three unit cubes on the ground: at rest after the step, carrying exactly the weight above.
Scene restingStack(Law law)
{
	Scene s;
	const int g0 = s.add(ground(), Vec3(0, 0, -0.5));
	int       below = g0;
	for (int k = 0; k < 3; ++k) {
		const int c = s.add(cube(1), Vec3(0, 0, 0.5 + k));
		s.squareFace(below, c, k, 0.5, law, 1e3, 0.5);
		below = c;
	}
	s.fall();
	for (Point& p : s.points) p.uRef = localVelocity(s.bodies, p);
	return s;
}

} // namespace

TEST(Solvers, RestingStackCarriesTheWeightAbove)
{
	for (Law law : { Law::SignoriniCoulomb, Law::Cohesive }) {
		Scene newton = restingStack(law), nlgs = restingStack(law);
		ProximalNewton solver;
		const Report   rn = solver.solve(newton.bodies, newton.points, tightNewton());
		const Report   rg = solve(nlgs.bodies, nlgs.points, tightNlgs());
		EXPECT_TRUE(rn.converged);
		EXPECT_TRUE(rg.converged);
		for (int k = 1; k <= 3; ++k) {
			EXPECT_NEAR(newton.bodies[k].v.norm(), 0, 1e-12 * g * h) << "cube " << k;
			EXPECT_NEAR(newton.bodies[k].w.norm(), 0, 1e-12 * g * h) << "cube " << k;
			// contact k-1 -> k carries the weight of cubes k..3 over the step
			EXPECT_NEAR(totalNormal(newton.points, k - 1, k), (4 - k) * g * h, 1e-10 * g * h);
			EXPECT_NEAR(totalNormal(nlgs.points, k - 1, k), (4 - k) * g * h, 1e-9 * g * h);
		}
		// the stack's problem is statically indeterminate (4 points per face): Newton's impulses are admissible
		for (const Point& p : newton.points) EXPECT_GE(p.r[0], law == Law::Cohesive ? -p.tensionCap : 0);
	}
}

namespace {
// Two unit cubes side by side along x (bodies 0 and 1), bonded by 4 points of cap 0.25 each (1 in all); the right one
// pulled by `pull` (the pull's impulse over the step, per unit mass).
Scene pulledPair(double pull)
{
	Scene     s;
	const int a = s.add(cube(1), Vec3(0, 0, 0)), b = s.add(cube(1), Vec3(1, 0, 0));
	s.bodies[b].v[0] += pull;
	for (double y : { -0.5, 0.5 })
		for (double z : { -0.5, 0.5 }) s.point(a, b, Vec3(0.5, y, z), Vec3::UnitX(), Law::Cohesive, 0.25, 0);
	for (Point& p : s.points) p.uRef = localVelocity(s.bodies, p);
	return s;
}
}

TEST(Solvers, PulledBondedPairHoldsBelowAndOpensAboveTheStrength)
{
	for (double pull : { 0.5, 4.0 }) { // below the total cap, then above
		Scene          s = pulledPair(pull);
		const int      a = 0, b = 1;
		Scene          t = s;
		ProximalNewton solver;
		EXPECT_TRUE(solver.solve(s.bodies, s.points, tightNewton()).converged);
		EXPECT_TRUE(solve(t.bodies, t.points, tightNlgs()).converged);
		if (pull < 1) { // stuck: they move together, each at pull/2
			EXPECT_NEAR(s.bodies[a].v[0], pull / 2, 1e-12);
			EXPECT_NEAR(s.bodies[b].v[0], pull / 2, 1e-12);
		} else { // open: every point at its cap, the momentum transferred is exactly the total cap
			EXPECT_NEAR(s.bodies[a].v[0], 1.0, 1e-12);
			EXPECT_NEAR(s.bodies[b].v[0], pull - 1.0, 1e-12);
			for (const Point& p : s.points) EXPECT_DOUBLE_EQ(p.r[0], -0.25);
		}
		for (int k : { a, b }) {
			EXPECT_NEAR((s.bodies[k].v - t.bodies[k].v).norm(), 0, 1e-9);
			EXPECT_NEAR(s.bodies[k].w.norm(), 0, 1e-12);
		}
	}
}

// A warm start at the tension cap has NLGS try each point tension-bound first: right (pulled apart, every point opens)
// or wrong (held together, the points end inside their caps), the solution is the one from a zero warm start.
TEST(Solvers, WarmStartAtTheTensionCapReachesTheSameSolution)
{
	for (double pull : { 0.5, 4.0 }) {
		Scene     s = pulledPair(pull);
		const int a = 0, b = 1;
		Scene     atCap = s;
		for (Point& p : atCap.points) p.r = Vec3(-p.tensionCap, 0, 0);
		EXPECT_TRUE(solve(s.bodies, s.points, tightNlgs()).converged);
		EXPECT_TRUE(solve(atCap.bodies, atCap.points, tightNlgs()).converged);
		for (int k : { a, b }) EXPECT_NEAR((s.bodies[k].v - atCap.bodies[k].v).norm(), 0, 1e-10) << "pull " << pull;
		for (size_t k = 0; k < s.points.size(); ++k) EXPECT_NEAR((s.points[k].r - atCap.points[k].r).norm(), 0, 1e-10) << "pull " << pull;
	}
}

namespace {
// A 4 × 4 × 2 block of unit cubes bonded face to face (4 points per face), falling at `speed` onto the
// ground through frictional points under its bottom layer (or under one corner cell only).
Scene clusterOnGround(double speed, double cap, bool cornerOnly = false)
{
	Scene     s;
	const int g0 = s.add(ground(), Vec3(0, 0, -0.5));
	int       id[4][4][2];
	for (int i = 0; i < 4; ++i)
		for (int j = 0; j < 4; ++j)
			for (int k = 0; k < 2; ++k) id[i][j][k] = s.add(cube(1, Vec3(0.3 * speed, 0, -speed)), Vec3(i, j, 0.5 + k));
	auto face = [&](int a, int b, const Vec3& n) {
		const Vec3 mid = 0.5 * (s.centres[a] + s.centres[b]);
		const Vec3 t1 = n.unitOrthogonal(), t2 = n.cross(t1);
		for (double x : { -0.5, 0.5 })
			for (double y : { -0.5, 0.5 }) s.point(a, b, mid + x * t1 + y * t2, n, Law::Cohesive, cap, 0);
	};
	for (int i = 0; i < 4; ++i)
		for (int j = 0; j < 4; ++j)
			for (int k = 0; k < 2; ++k) {
				if (i < 3) face(id[i][j][k], id[i + 1][j][k], Vec3::UnitX());
				if (j < 3) face(id[i][j][k], id[i][j + 1][k], Vec3::UnitY());
				if (k < 1) face(id[i][j][k], id[i][j][k + 1], Vec3::UnitZ());
				if (k == 0 && (!cornerOnly || i + j == 0)) s.squareFace(g0, id[i][j][k], 0, 0.5, Law::SignoriniCoulomb, 0, 0.4);
			}
	s.fall();
	for (Point& p : s.points) p.uRef = localVelocity(s.bodies, p);
	return s;
}
}

TEST(Solvers, StrongClusterHitFromBelowStopsAsOneBody)
{
	Scene          s = clusterOnGround(1.0, 1e6), t = s;
	ProximalNewton solver;
	const Report   rn = solver.solve(s.bodies, s.points, tightNewton());
	Settings       nl = tightNlgs();
	nl.tolerance         = 1e-10;
	const Report rg      = solve(t.bodies, t.points, nl);
	EXPECT_TRUE(rn.converged);
	EXPECT_LT(rn.sweeps, 40) << "Newton iterations";
	// e = 0 and μ = 0.4: the normal velocity stops; the tangential one loses μ × the normal impulse
	const double vn = 1.0 + g * h, vt = 0.3 * 1.0, vtAfter = std::max(0., vt - 0.4 * vn);
	for (size_t k = 1; k < s.bodies.size(); ++k) {
		EXPECT_NEAR(s.bodies[k].v[2], 0, 1e-9) << "cell " << k;
		EXPECT_NEAR(s.bodies[k].v[0], vtAfter, 1e-9) << "cell " << k;
		EXPECT_NEAR(s.bodies[k].w.norm(), 0, 1e-9) << "cell " << k;
	}
	EXPECT_NEAR(s.bodies[5].v[2], t.bodies[5].v[2], 1e-6) << "NLGS, " << rg.sweeps << " sweeps";
}

TEST(Solvers, WeakClusterHitFromBelowAgreesWithNlgs)
{
	// landing on one corner cell, with caps below what stopping the rest needs: interfaces open and slip
	Scene          s = clusterOnGround(1.0, 0.05, true), t = s;
	ProximalNewton solver;
	EXPECT_TRUE(solver.solve(s.bodies, s.points, tightNewton()).converged);
	EXPECT_TRUE(solve(t.bodies, t.points, tightNlgs()).converged);
	double worst = 0;
	for (size_t k = 1; k < s.bodies.size(); ++k) worst = std::max({ worst, (s.bodies[k].v - t.bodies[k].v).norm(), (s.bodies[k].w - t.bodies[k].w).norm() });
	EXPECT_LT(worst, 1e-8);
	EXPECT_LT(s.bodies.back().v[2], -0.1); // the far corner still falls
	int atCap = 0;
	for (const Point& p : s.points) {
		EXPECT_LT(std::sqrt(squaredLawResidual(s.bodies, p, 1)), 1e-8); // its law's natural residual; velocities of order 1
		atCap += p.law == Law::Cohesive && (p.r[0] <= -p.tensionCap || p.r.tail<2>().norm() >= p.shearCap);
	}
	EXPECT_GT(atCap, 10);
}

TEST(Solvers, NewtonImpulsesReproduceTheVelocitiesExactly)
{
	// the energy identity needs V = V_free + M⁻¹ H r to round-off, whatever the iteration did
	Scene                       s    = clusterOnGround(2.0, 0.05);
	const std::vector<BodyDofs> free = s.bodies;
	ProximalNewton              solver;
	NewtonSettings              loose;
	loose.tolerance = 1e-2;
	solver.solve(s.bodies, s.points, loose);
	std::vector<BodyDofs> again;
	applyAllImpulses(again, free, s.points);
	for (size_t k = 0; k < s.bodies.size(); ++k) {
		EXPECT_EQ(s.bodies[k].v, again[k].v);
		EXPECT_EQ(s.bodies[k].w, again[k].w);
	}
}

TEST(Solvers, NlgsWithAndersonEndsWithVelocitiesOfItsImpulses)
{
	// Anderson combines the bodies' velocities along with the impulses (both affine in them); at the end
	// V = V_free + M⁻¹ H r holds to the last bit again, converged or stopped at the sweep limit
	for (int maxSweeps : { 7, 100000 }) {
		Scene                       s    = clusterOnGround(2.0, 0.05);
		const std::vector<BodyDofs> free = s.bodies;
		Settings                    set;
		set.tolerance     = 1e-9;
		set.maxSweeps     = maxSweeps;
		set.andersonDepth = 6;
		const Report rep  = solve(s.bodies, s.points, set);
		EXPECT_EQ(rep.converged, maxSweeps > 7);
		std::vector<BodyDofs> again;
		applyAllImpulses(again, free, s.points);
		for (size_t k = 0; k < s.bodies.size(); ++k) {
			EXPECT_EQ(s.bodies[k].v, again[k].v) << "body " << k;
			EXPECT_EQ(s.bodies[k].w, again[k].w) << "body " << k;
		}
	}
}

TEST(Solvers, NlgsResidualMeasureStopsWhereEveryLawHolds)
{
	// the weak cluster landing on a corner (points opening and slipping): stopped by the laws' natural residual,
	// NLGS ends where that residual is within the tolerance, at the velocities of a solve to round-off
	Scene    s = clusterOnGround(1.0, 0.05, true), t = s;
	Settings set;
	set.tolerance = 1e-6;
	set.measure   = Measure::Residual;
	set.maxSweeps = 100000;
	const Report rep = solve(s.bodies, s.points, set);
	EXPECT_TRUE(rep.converged);
	double reference = 0;
	for (const Point& p : s.points) reference += p.uRef.squaredNorm();
	EXPECT_LE(std::sqrt(squaredLawResidual(s.bodies, s.points, 1) / reference), 1.01 * set.tolerance) << rep.sweeps << " sweeps";
	EXPECT_TRUE(solve(t.bodies, t.points, tightNlgs()).converged);
	double worst = 0;
	for (size_t k = 1; k < s.bodies.size(); ++k) worst = std::max({ worst, (s.bodies[k].v - t.bodies[k].v).norm(), (s.bodies[k].w - t.bodies[k].w).norm() });
	EXPECT_LT(worst, 1e-4); // velocities of order 1
	EXPECT_GT(worst, 0);    // a stop, not a solve to round-off: the test compares something
}

TEST(Solvers, NlgsVelocityOrResidualIsTheVelocityIterationStoppedOnceTheLawsHold)
{
	// the weak cluster landing flat, its points opening and slipping: the laws hold one sweep before the sweep's
	// corrections are below 10⁻¹⁰ (on the 100-cell impact's self-stressed fragments, hundreds of sweeps before)
	Scene    s = clusterOnGround(1.0, 0.05), t = s, u = s;
	Settings set;
	set.tolerance = 1e-10;
	set.maxSweeps = 100000;
	Settings either = set;
	either.measure  = Measure::VelocityOrResidual;
	const Report byVelocity = solve(s.bodies, s.points, set);
	const Report byEither   = solve(t.bodies, t.points, either);
	EXPECT_TRUE(byVelocity.converged);
	EXPECT_TRUE(byEither.converged);
	EXPECT_LT(byEither.sweeps, byVelocity.sweeps);
	double reference = 0;
	for (const Point& p : t.points) reference += p.uRef.squaredNorm();
	EXPECT_LE(std::sqrt(squaredLawResidual(t.bodies, t.points, 1) / reference), 1.01 * set.tolerance);
	// the velocity iteration itself, stopped at the same sweep: the same result to the last bit
	set.maxSweeps = byEither.sweeps;
	solve(u.bodies, u.points, set);
	for (size_t k = 0; k < t.bodies.size(); ++k) {
		EXPECT_EQ(t.bodies[k].v, u.bodies[k].v) << "body " << k;
		EXPECT_EQ(t.bodies[k].w, u.bodies[k].w) << "body " << k;
	}
}

TEST(Solvers, NlgsCompressionPassesReachTheSameSolutionAndCountTheirUpdates)
{
	// the 4×4×2 block landing on the ground, its weak points opening and slipping: the extra passes over the points
	// carrying compression (the ground's, the closed ones) end at the solution of plain sweeps
	for (const bool corner : { false, true }) {
		Scene    s = clusterOnGround(1.0, 0.05, corner), t = s;
		Settings set;
		set.tolerance         = 1e-10;
		set.maxSweeps         = 100000;
		set.compressionPasses = 1;
		const Report rep      = solve(s.bodies, s.points, set);
		EXPECT_TRUE(rep.converged);
		EXPECT_TRUE(solve(t.bodies, t.points, tightNlgs()).converged);
		double worst = 0;
		for (size_t k = 1; k < s.bodies.size(); ++k) worst = std::max({ worst, (s.bodies[k].v - t.bodies[k].v).norm(), (s.bodies[k].w - t.bodies[k].w).norm() });
		EXPECT_LT(worst, 1e-6) << (corner ? "corner" : "flat"); // velocities of order 1
		// every sweep updates every point once, and those carrying compression (here nearly all) once more
		EXPECT_GT(rep.updates, long(rep.sweeps) * long(s.points.size()));
		EXPECT_LE(rep.updates, 2 * long(rep.sweeps) * long(s.points.size()));
		Scene u = clusterOnGround(1.0, 0.05, corner);
		set.compressionPasses = 0;
		const Report plain    = solve(u.bodies, u.points, set);
		EXPECT_EQ(plain.updates, long(plain.sweeps) * long(u.points.size()));
	}
}

TEST(Solvers, NlgsHistoryRecordsEverySweepAndLeavesTheIterationAsItWas)
{
	Scene    s = clusterOnGround(1.0, 0.05), t = s;
	Settings set;
	set.tolerance = 1e-8;
	set.maxSweeps = 100000;
	set.measure   = Measure::VelocityOrResidual;
	Settings recorded      = set;
	recorded.recordHistory = true;
	const Report plain = solve(s.bodies, s.points, set);
	const Report rep   = solve(t.bodies, t.points, recorded);
	EXPECT_TRUE(plain.history.empty());
	ASSERT_EQ(rep.history.size(), size_t(rep.sweeps));
	ASSERT_EQ(rep.lawHistory.size(), size_t(rep.sweeps));
	EXPECT_EQ(rep.sweeps, plain.sweeps);
	for (size_t k = 0; k < s.bodies.size(); ++k) EXPECT_EQ(s.bodies[k].v, t.bodies[k].v) << "body " << k;
	// the laws' residual after sweeps 1, 1 + residualEvery, ...; the last entry is what stopped it
	for (size_t k = 0; k < rep.lawHistory.size(); ++k) EXPECT_EQ(rep.lawHistory[k] >= 0, k % size_t(set.residualEvery) == 0) << "sweep " << k + 1;
	EXPECT_DOUBLE_EQ(std::min(rep.history.back(), rep.lawHistory.back() >= 0 ? rep.lawHistory.back() : 1e300), rep.residual);
	EXPECT_GT(rep.history.front(), set.tolerance);
}

TEST(Solvers, AProblemWrittenAndReadBackSolvesBitForBitAsTheOriginal)
{
	Scene    s = clusterOnGround(1.0, 0.05, true);
	Settings set;
	set.tolerance = 1e-8;
	set.maxSweeps = 100000;
	set.measure   = Measure::VelocityOrResidual;
	set.baseOrder.resize(s.points.size());
	for (size_t k = 0; k < s.points.size(); ++k) set.baseOrder[k] = s.points.size() - 1 - k;
	set.andersonRestart = 1.3;
	s.points[0].r = Vec3(0.1, -0.2, 0.3); // a warm start
	const std::string path = ::testing::TempDir() + "bcm_problem_test.txt";
	writeProblem(path, Problem { s.bodies, s.points, set, 42 });
	Problem      read = readProblem(path);
	const Report a    = solve(s.bodies, s.points, set);
	const Report b    = solve(read.bodies, read.points, read.settings);
	EXPECT_EQ(read.step, 42);
	EXPECT_EQ(read.settings.andersonRestart, 1.3);
	EXPECT_EQ(a.sweeps, b.sweeps);
	ASSERT_EQ(s.points.size(), read.points.size());
	for (size_t k = 0; k < s.points.size(); ++k) EXPECT_EQ(s.points[k].r, read.points[k].r) << "point " << k;
	for (size_t k = 0; k < s.bodies.size(); ++k) EXPECT_EQ(s.bodies[k].v, read.bodies[k].v) << "body " << k;
	// a point's Delassus block is read as written (the engine may keep one from an earlier step), not recomputed
	Problem kept = read;
	kept.points[0].W *= 1.01;
	writeProblem(path, kept);
	EXPECT_EQ(readProblem(path).points[0].W, kept.points[0].W);
	// older files: a version-2 file (points without their blocks) recomputes them; a version-1 one (written before
	// andersonRestart, which ended its settings line) is read with that setting's default
	auto older = [&](int version) {
		std::ifstream     in(path);
		std::stringstream text, out;
		text << in.rdbuf();
		std::string line;
		bool        points = false;
		while (std::getline(text, line)) {
			if (line.rfind("bcm-problem", 0) == 0) line.replace(line.find(' ') + 1, 1, std::to_string(version));
			if (version == 1 && line.rfind("settings", 0) == 0) line.erase(line.rfind(' '));
			if (line.rfind("order", 0) == 0) points = false;
			if (points)
				for (int k = 0; k < 9; ++k) line.erase(line.rfind(' ')); // the block: the line's last nine numbers
			if (line.rfind("points", 0) == 0) points = true;
			out << line << '\n';
		}
		std::ofstream(path) << out.str();
	};
	older(2);
	const Problem two = readProblem(path);
	EXPECT_EQ(two.points[0].W, read.points[0].W);
	writeProblem(path, Problem { s.bodies, s.points, set, 42 });
	older(1);
	const Problem old = readProblem(path);
	EXPECT_EQ(old.settings.andersonRestart, Settings().andersonRestart);
	EXPECT_EQ(old.settings.residualEvery, set.residualEvery);
	EXPECT_EQ(old.points.size(), s.points.size());
	std::remove(path.c_str());
	EXPECT_THROW(readProblem(path), std::runtime_error); // gone: the error names the file
}

TEST(Solvers, NewtonAcceptsAStepByNlgsResidualTest)
{
	// A cell pulled off the ground faster than its cap of 0.5 can hold: the law wants r_n = -0.5 (the cell goes on at
	// 0.5). A warm start 10⁻³ short of the cap lets it open at 0.501: the natural residual at ρ_α = testRho / W_nn is
	// 10⁻³ / testRho, so a test at a large proximal step accepts that start, NLGS's (testRho = 1) does not.
	for (double testRho : { 1e4, 1.0 }) {
		std::vector<BodyDofs> bodies { ground(), cube(1, Vec3(0, 0, 1)) };
		Point                 p = fixtures::verticalLink(0, 1);
		p.tensionCap = p.shearCap = 0.5;
		ASSERT_TRUE(computeDelassus(bodies, p));
		p.r = Vec3(-0.499, 0, 0);
		std::vector<Point> points { p };
		NewtonSettings     set;
		set.tolerance = 1e-5;
		set.testRho   = testRho;
		ProximalNewton solver;
		const Report   rep = solver.solve(bodies, points, set);
		EXPECT_TRUE(rep.converged) << "testRho " << testRho;
		if (testRho > 1) {
			EXPECT_EQ(rep.sweeps, 0) << "the warm start accepted";
			EXPECT_NEAR(points[0].r[0], -0.499, 1e-15);
		} else {
			EXPECT_GT(rep.sweeps, 0);
			EXPECT_NEAR(points[0].r[0], -0.5, 1e-9);
			EXPECT_NEAR(bodies[1].v[2], 0.5, 1e-9);
			EXPECT_LT(std::sqrt(squaredLawResidual(bodies, points, 1)), 1e-5);
		}
	}
}

TEST(Solvers, NewtonKeepsBlockedAxes)
{
	Scene s;
	const int g0 = s.add(ground(), Vec3(0, 0, -0.5));
	BodyDofs  c  = cube(1, Vec3(1, 0, -1));
	c.invMass[0] = 0;         // x translation blocked
	c.invInertia.setZero();   // rotations blocked
	const int b  = s.add(c, Vec3(0, 0, 0.5));
	s.squareFace(g0, b, 0, 0.5, Law::SignoriniCoulomb, 0, 0.4);
	ProximalNewton solver;
	EXPECT_TRUE(solver.solve(s.bodies, s.points, tightNewton()).converged);
	EXPECT_DOUBLE_EQ(s.bodies[b].v[0], 1.0);
	EXPECT_NEAR(s.bodies[b].v[2], 0, 1e-12);
	EXPECT_EQ(s.bodies[b].w, Vec3::Zero());
}

TEST(Solvers, DomainsGiveBitIdenticalResultsOnOneAndTwoThreads)
{
	// the corner landing with weak caps (points open and slip), the block cut into slabs along x: as stacked (a slab's
	// part holds its points and those joining it to the next slab: nothing is left for the last part), and shuffled
	// (slabs 0 2 1 3 from x = 0: the faces between x = 0 and 1 and between x = 2 and 3 join slabs two apart, and go
	// to the last part, swept after the others)
	for (const std::vector<int>& slabOfX : { std::vector<int> { 0, 1, 2, 3 }, std::vector<int> { 0, 2, 1, 3 } }) {
		Scene    plain = clusterOnGround(1.0, 0.05, true), one = plain, two = plain;
		Settings set   = tightNlgs();
		set.tolerance     = 1e-10;
		set.andersonDepth = 6;
		set.sweepLayoutAfter = 5; // the parts' points copied side by side during the solve
		const Report rp   = solve(plain.bodies, plain.points, set);
		set.domains       = 4;
		set.bodyDomain.assign(plain.bodies.size(), -1);
		for (size_t k = 1; k < plain.bodies.size(); ++k) set.bodyDomain[k] = slabOfX[size_t(std::lround(plain.centres[k][0]))];
		set.threads     = 1;
		const Report r1 = solve(one.bodies, one.points, set);
		set.threads     = 2;
		const Report r2 = solve(two.bodies, two.points, set);
		EXPECT_TRUE(rp.converged && r1.converged && r2.converged);
		EXPECT_EQ(r1.joiningPoints, slabOfX[1] == 1 ? 0 : 2 * 4 * 2 * 4); // 2 × the faces between two x: 4 × 2 cells, 4 points each
		EXPECT_GT(r1.pairedPoints, 0);
		EXPECT_EQ(r1.sweeps, r2.sweeps);
		for (size_t k = 0; k < plain.bodies.size(); ++k) {
			for (int i = 0; i < 3; ++i) {
				EXPECT_EQ(one.bodies[k].v[i], two.bodies[k].v[i]) << "body " << k; // bit for bit
				EXPECT_EQ(one.bodies[k].w[i], two.bodies[k].w[i]) << "body " << k;
			}
			EXPECT_LT((one.bodies[k].v - plain.bodies[k].v).norm(), 1e-7) << "body " << k; // the same solution as one sweep
		}
		for (size_t k = 0; k < plain.points.size(); ++k) EXPECT_EQ(one.points[k].r, two.points[k].r) << "point " << k;
	}
}

// Points copied into the sweep's order partway through a solve (or at once, or never) give the same iteration to the
// last bit: the sums over all points (Anderson's vectors, the laws' residual, the final V = V_free + M⁻¹Hr) keep the
// caller's order.
// Points of consecutive interfaces that share no moving body are updated in pairs: the same updates, commuted where they
// are independent, so the same iterate to the last bit, in the stored order or a jumbled one, with the points copied
// into sweep order or not, with their memory requested ahead or not.
TEST(Solvers, SlabsByHeightCutEqualWeightsFromTheBottomUp)
{
	// heights 3, 1, 2, 0, 5 (the last has no weight: a fixed body, or one without points), weights 1, 1, 1, 1, 0:
	// stacked 3, 1, 2, 0, the middles of their weights at 0.5, 1.5, 2.5, 3.5 of 4 -> slabs 0, 0, 1, 1 of two
	EXPECT_EQ(slabsByHeight({ 3, 1, 2, 0, 5 }, { 1, 1, 1, 1, 0 }, 2), (std::vector<int> { 1, 0, 1, 0, -1 }));
	// a heavy body takes a slab of its own: weights 1, 6, 1 stacked in that order, middles at 0.5, 4, 7.5 of 8 of three
	EXPECT_EQ(slabsByHeight({ 0, 1, 2 }, { 1, 6, 1 }, 3), (std::vector<int> { 0, 1, 2 }));
	// equal heights are stacked by index; one domain puts every weighted body in slab 0
	EXPECT_EQ(slabsByHeight({ 1, 1, 1, 1 }, { 1, 1, 1, 1 }, 4), (std::vector<int> { 0, 1, 2, 3 }));
	EXPECT_EQ(slabsByHeight({ 2, 1 }, { 1, 0.5 }, 1), (std::vector<int> { 0, 0 }));
}

TEST(Solvers, PairedUpdatesGiveTheSameBitsAsOneAtATime)
{
	const Scene base = clusterOnGround(1.0, 0.05, true);
	std::vector<size_t> jumbled(base.points.size());
	for (size_t k = 0; k < jumbled.size(); ++k) jumbled[k] = (7 * k + 3) % jumbled.size();
	for (const auto& order : { std::vector<size_t>(), jumbled })
		for (int after : { -1, 0, 5 }) {
			Settings set;
			set.tolerance        = 1e-10;
			set.maxSweeps        = 100000;
			set.measure          = Measure::VelocityOrResidual;
			set.baseOrder        = order;
			set.sweepLayoutAfter = after;
			set.pairedUpdates    = false;
			Scene        one     = base;
			const Report r0      = solve(one.bodies, one.points, set);
			ASSERT_TRUE(r0.converged);
			ASSERT_GT(r0.sweeps, 12);
			EXPECT_EQ(r0.pairedPoints, 0);
			set.pairedUpdates = true;
			Scene        two  = base;
			const Report r    = solve(two.bodies, two.points, set);
			EXPECT_GT(r.pairedPoints, int(base.points.size()) / 4) << "jumbled " << !order.empty();
			EXPECT_EQ(r.sweeps, r0.sweeps);
			EXPECT_EQ(r.residual, r0.residual);
			for (size_t k = 0; k < two.points.size(); ++k) EXPECT_EQ(two.points[k].r, one.points[k].r) << "point " << k;
			for (size_t k = 0; k < two.bodies.size(); ++k) EXPECT_EQ(two.bodies[k].v, one.bodies[k].v) << "body " << k;
			// the points' memory requested ahead (as for scenes beyond the caches): nothing else changes
			set.prefetchAbove   = 0;
			Scene        three  = base;
			const Report r3     = solve(three.bodies, three.points, set);
			EXPECT_EQ(r3.sweeps, r0.sweeps);
			EXPECT_EQ(r3.residual, r0.residual);
			for (size_t k = 0; k < three.points.size(); ++k) EXPECT_EQ(three.points[k].r, one.points[k].r) << "point " << k;
		}
}

TEST(Solvers, AndersonsVectorKernelsGiveTheSameBits)
{
	// the widest build of Anderson's passes (AVX2, where this processor has it) and the baseline build: no fused
	// multiply-add in either, so the same sums to the last bit, and the same iteration (on a processor without AVX2 both
	// settings run the baseline, and this holds trivially)
	const Scene base = clusterOnGround(1.0, 0.05, true);
	for (int depth : { 3, 6 }) {
		Settings set;
		set.tolerance     = 1e-10;
		set.maxSweeps     = 100000;
		set.measure       = Measure::VelocityOrResidual;
		set.andersonDepth = depth;
		set.vectorKernels = VectorKernels::Baseline;
		Scene        one  = base;
		const Report r0   = solve(one.bodies, one.points, set);
		ASSERT_TRUE(r0.converged);
		ASSERT_GT(r0.sweeps, 12);
		set.vectorKernels = VectorKernels::Best;
		Scene        two  = base;
		const Report r    = solve(two.bodies, two.points, set);
		EXPECT_EQ(r.sweeps, r0.sweeps);
		EXPECT_EQ(r.residual, r0.residual);
		EXPECT_EQ(r.andersonRestarts, r0.andersonRestarts);
		for (size_t k = 0; k < two.points.size(); ++k) EXPECT_EQ(two.points[k].r, one.points[k].r) << "point " << k;
		for (size_t k = 0; k < two.bodies.size(); ++k) {
			EXPECT_EQ(two.bodies[k].v, one.bodies[k].v) << "body " << k;
			EXPECT_EQ(two.bodies[k].w, one.bodies[k].w) << "body " << k;
		}
	}
}

TEST(Solvers, ThePointsCopiedIntoSweepOrderGiveTheSameBits)
{
	Settings set;
	set.tolerance     = 1e-10;
	set.maxSweeps     = 100000;
	set.measure       = Measure::VelocityOrResidual;
	set.andersonDepth = 6;
	const Scene base  = clusterOnGround(1.0, 0.05, true);
	set.baseOrder.resize(base.points.size());
	for (size_t k = 0; k < base.points.size(); ++k) set.baseOrder[k] = (7 * k + 3) % base.points.size(); // a jumbled order
	ASSERT_EQ(std::set<size_t>(set.baseOrder.begin(), set.baseOrder.end()).size(), base.points.size());
	set.sweepLayoutAfter = -1;
	Scene        never   = base;
	const Report r0      = solve(never.bodies, never.points, set);
	ASSERT_TRUE(r0.converged);
	ASSERT_GT(r0.sweeps, 12);
	for (int after : { 0, 1, 12 }) {
		set.sweepLayoutAfter = after;
		Scene        s       = base;
		const Report r       = solve(s.bodies, s.points, set);
		EXPECT_EQ(r.sweeps, r0.sweeps) << after;
		EXPECT_EQ(r.residual, r0.residual) << after;
		for (size_t k = 0; k < s.points.size(); ++k) EXPECT_EQ(s.points[k].r, never.points[k].r) << "point " << k << " after " << after;
		for (size_t k = 0; k < s.bodies.size(); ++k) EXPECT_EQ(s.bodies[k].v, never.bodies[k].v) << "body " << k << " after " << after;
	}
}

TEST(Solvers, TheLawResidualsFourLaneBuildGivesTheScalarSumsBits)
{
	// cohesive points (inside and outside their caps) and Signorini–Coulomb ones (pressed, pulled: shear 0), random
	// velocities and impulses: the laws' residual test as NLGS runs it (four lanes where the processor has AVX2, the
	// scalar build otherwise) against the sum of the points' own terms, over ranges that start and end inside a block
	Scene            s = clusterOnGround(1.0, 0.05, false);
	std::mt19937     rng(7);
	std::normal_distribution<double> normal;
	for (BodyDofs& b : s.bodies)
		if (!b.fixed) b.v += Vec3(normal(rng), normal(rng), normal(rng)), b.w = Vec3(normal(rng), normal(rng), normal(rng));
	for (Point& p : s.points) {
		p.r     = 0.05 * Vec3(normal(rng), normal(rng), normal(rng));
		p.shift = Vec3(normal(rng), normal(rng), normal(rng));
		p.W(0, 0) *= 1 + 0.1 * std::abs(normal(rng)); // not the cubes' round numbers: ρ = 1/W_nn inexact
	}
	s.points.pop_back(); // the last block partly empty
	const size_t n = s.points.size();
	ASSERT_GT(n % 4, 0u);
	std::vector<double> impulses(3 * n);
	for (size_t i = 0; i < n; ++i)
		for (int c = 0; c < 3; ++c) impulses[3 * i + c] = s.points[i].r[c];
	const LawResidual lanes(n, [&](size_t i) -> const Point& { return s.points[i]; }, true), scalar(n, [&](size_t i) -> const Point& { return s.points[i]; }, false);
	int coulombUnloaded = 0;
	for (const Point& p : s.points) coulombUnloaded += p.law == Law::SignoriniCoulomb && p.r[0] <= 0;
	ASSERT_GT(coulombUnloaded, 0);
	std::vector<double> fromLanes(n), fromScalar(n);
	lanes.terms(s.bodies, impulses.data(), 0, n, fromLanes.data());
	scalar.terms(s.bodies, impulses.data(), 0, n, fromScalar.data());
	for (size_t i = 0; i < n; ++i) {
		const double expected = squaredLawResidual(s.bodies, s.points[i], 1);
		ASSERT_TRUE(std::isfinite(expected));
		EXPECT_EQ(fromScalar[i], expected) << "point " << i;
		EXPECT_EQ(fromLanes[i], expected) << "point " << i;
	}
	for (auto [begin, end] : std::vector<std::pair<size_t, size_t>> { { 0, n }, { 1, n - 2 }, { 3, 9 }, { 5, 6 } }) {
		double expected = 0;
		for (size_t i = begin; i < end; ++i) expected += squaredLawResidual(s.bodies, s.points[i], 1);
		EXPECT_GT(expected, 0);
		EXPECT_EQ(scalar.sum(s.bodies, impulses.data(), begin, end), expected) << begin << ", " << end;
		EXPECT_EQ(lanes.sum(s.bodies, impulses.data(), begin, end), expected) << begin << ", " << end;
	}
}

// A point keeps one factorised block, its law's (ContactProblem.hpp): posing it again under the other law replaces it,
// and the local solves read the right one (the cohesive operator's Schur complement, a contact's W⁻¹).
TEST(ContactProblem, APointHoldsItsOwnLawsFactorisedBlock)
{
	std::vector<BodyDofs> bodies { ground(), cube(1) };
	Point                 p = fixtures::verticalLink(0, 1);
	p.ra                    = Vec3(0.1, -0.2, 0.3); // off the centre: a full 3×3 block
	ASSERT_TRUE(computeDelassus(bodies, p));
	ASSERT_TRUE(std::holds_alternative<bcm::law::CohesiveOperator>(p.factorised));
	EXPECT_DOUBLE_EQ(p.cohesive().Wnn, p.W(0, 0));
	p.law = Law::SignoriniCoulomb;
	ASSERT_TRUE(prepareLocalSolve(p));
	ASSERT_TRUE(std::holds_alternative<Mat3>(p.factorised));
	EXPECT_LT((p.Winv() * p.W - Mat3::Identity()).norm(), 1e-12);
	p.law = Law::Cohesive;
	ASSERT_TRUE(prepareLocalSolve(p));
	EXPECT_TRUE(std::holds_alternative<bcm::law::CohesiveOperator>(p.factorised));
	EXPECT_LT(sizeof(Point), size_t(600)); // one block, not both side by side
}
