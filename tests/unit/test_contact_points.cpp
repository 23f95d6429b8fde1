#include "geometry/CellPairContact.hpp"
#include "geometry/ContactPoints.hpp"
#include "geometry/MassProperties.hpp"
#include "law/InterfaceLaw.hpp"
#include "solver/Nlgs.hpp"
#include "SolverFixtures.hpp"
#include <gtest/gtest.h>
#include <limits>
#include <random>

using namespace bcm::geometry;

TEST(InterfacePoints, ReproduceAreaCentroidAndSecondMoment)
{
	// a 2 × 1 rectangle in the plane z = 0.5: J = diag(b h³/12 ...) about its centroid
	const std::vector<Vec3> rect { Vec3(0, 0, 0.5), Vec3(2, 0, 0.5), Vec3(2, 1, 0.5), Vec3(0, 1, 0.5) };
	for (int n : { 3, 4, 7 }) {
		const WeightedPoints w = interfacePoints(rect, Vec3(0, 0, 1), n);
		ASSERT_EQ(int(w.points.size()), n);
		double area = 0;
		Vec3   c    = Vec3::Zero();
		Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
		for (int k = 0; k < n; ++k) {
			area += w.weights[k];
			c += w.weights[k] * w.points[k];
		}
		c /= area;
		for (int k = 0; k < n; ++k) J += w.weights[k] * (w.points[k] - c) * (w.points[k] - c).transpose();
		EXPECT_NEAR(area, 2.0, 1e-14);
		EXPECT_NEAR((c - Vec3(1, 0.5, 0.5)).norm(), 0, 1e-14);
		EXPECT_NEAR(J(0, 0), 1.0 * 8 / 12, 1e-13); // ∫x² over [-1,1]×[-0.5,0.5]
		EXPECT_NEAR(J(1, 1), 2.0 * 1 / 12, 1e-13);
		EXPECT_NEAR(J(0, 1), 0, 1e-13);
		for (const Vec3& p : w.points) {
			EXPECT_NEAR(p[2], 0.5, 1e-15);
			EXPECT_TRUE(p[0] > 0 && p[0] < 2 && p[1] > 0 && p[1] < 1) << "points lie inside the polygon";
		}
	}
	EXPECT_THROW(interfacePoints(rect, Vec3(0, 0, 1), 2), std::invalid_argument);
}

TEST(VertexPoints, CornersWithEqualSharesOfTheArea)
{
	// a 2 × 1 rectangle with a repeated and a collinear vertex: its 4 corners, each with s/4, centroid exact
	const std::vector<Vec3> rect { Vec3(0, 0, 0.5), Vec3(1, 0, 0.5), Vec3(2, 0, 0.5), Vec3(2, 1, 0.5), Vec3(2, 1, 0.5), Vec3(0, 1, 0.5) };
	const WeightedPoints    w = vertexPoints(rect);
	ASSERT_EQ(w.points.size(), 4u);
	const std::vector<Vec3> corners { Vec3(0, 0, 0.5), Vec3(2, 0, 0.5), Vec3(2, 1, 0.5), Vec3(0, 1, 0.5) };
	Vec3 c = Vec3::Zero();
	for (size_t k = 0; k < 4; ++k) {
		EXPECT_EQ(w.points[k], corners[k]) << "the polygon's corners, in its order";
		EXPECT_NEAR(w.weights[k], 0.5, 1e-15);
		c += w.weights[k] * w.points[k] / 2.0;
	}
	EXPECT_NEAR((c - Vec3(1, 0.5, 0.5)).norm(), 0, 1e-15);
	// a triangle keeps its 3 corners, with s/3 each
	const std::vector<Vec3> tri { Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(0, 3, 0) };
	const WeightedPoints    t = vertexPoints(tri);
	ASSERT_EQ(t.points.size(), 3u);
	for (double s : t.weights) EXPECT_NEAR(s, 1.5, 1e-15);
	// a regular hexagon has no right angle: 4 of its 6 corners, the shares still sum to its area
	std::vector<Vec3> hex;
	for (int k = 0; k < 6; ++k) hex.emplace_back(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3), 0);
	const WeightedPoints h = vertexPoints(hex);
	ASSERT_EQ(h.points.size(), 4u);
	double area = 0;
	for (double s : h.weights) area += s;
	EXPECT_NEAR(area, 1.5 * std::sqrt(3.0), 1e-14);
	// a pentagon with one corner nearer 90° than the others loses its flattest corner first
	const std::vector<Vec3> house { Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(2, 1, 0), Vec3(1, 1.2, 0), Vec3(0, 1, 0) };
	const WeightedPoints    p = vertexPoints(house);
	ASSERT_EQ(p.points.size(), 4u);
	for (const Vec3& x : p.points) EXPECT_NE(x, Vec3(1, 1.2, 0)) << "the ridge (angle ≈ 157°) is dropped";
	EXPECT_THROW(vertexPoints(rect, 2), std::invalid_argument);
	EXPECT_THROW(vertexPoints({ Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0) }), std::invalid_argument);
}

TEST(PlaneContactVertices, VertexEdgeAndFaceLandings)
{
	const std::vector<Vec3> v { Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(0.5, 0.5, 1) };
	const Vec3              n(0, 0, -1);
	auto                    pick = [&](std::vector<double> d, int maxPoints) { return planeContactVertices(d, v, n, 1e-3, maxPoints); };
	EXPECT_EQ(pick({ 0.0, 0.1, 0.2, 0.1, 1 }, 3).size(), 1u);          // vertex landing
	EXPECT_EQ(pick({ 0.0, 0.0, 0.2, 0.1, 1 }, 3).size(), 2u);          // edge
	EXPECT_EQ(pick({ 0.0, 0.0, 0.0, 0.0, 1 }, 0).size(), 4u);          // face, all vertices
	const std::vector<int> three = pick({ 0.0, 0.0, 0.0, 0.0, 1 }, 3); // face, 3 spanning vertices
	ASSERT_EQ(three.size(), 3u);
	EXPECT_TRUE(pick({ 0.1, 0.1, 0.1, 0.1, 1 }, 3).empty()); // beyond the alert distance
	// the previous choice is kept when still valid
	EXPECT_EQ(planeContactVertices({ 0.0, 0.0, 0.0, 0.0, 1 }, v, n, 1e-3, 3, { 3, 1, 2 }), (std::vector<int> { 3, 1, 2 }));
}

TEST(MassProperties, UnitCubeAndRotatedBox)
{
	std::vector<Vec3> cube;
	for (int k = 0; k < 8; ++k) cube.emplace_back(k & 1, (k >> 1) & 1, (k >> 2) & 1);
	const std::vector<std::vector<int>> faces { { 0, 4, 6, 2 }, { 1, 3, 7, 5 }, { 0, 1, 5, 4 }, { 2, 6, 7, 3 }, { 0, 2, 3, 1 }, { 4, 5, 7, 6 } };
	const MassProperties                mp = massProperties(cube, faces);
	EXPECT_NEAR(mp.volume, 1, 1e-15);
	EXPECT_NEAR((mp.centroid - Vec3(0.5, 0.5, 0.5)).norm(), 0, 1e-15);
	for (int k = 0; k < 3; ++k) EXPECT_NEAR(mp.principalMoments[k], 1.0 / 6, 1e-15);
	// a 1 × 2 × 3 box: moments (4+9)/12, (1+9)/12, (1+4)/12 times the volume 6
	std::vector<Vec3> box;
	for (const Vec3& p : cube) box.push_back(Vec3(p[0], 2 * p[1], 3 * p[2]));
	const MassProperties b = massProperties(box, faces);
	EXPECT_NEAR(b.principalMoments[0], 6 * 5.0 / 12, 1e-13);
	EXPECT_NEAR(b.principalMoments[1], 6 * 10.0 / 12, 1e-13);
	EXPECT_NEAR(b.principalMoments[2], 6 * 13.0 / 12, 1e-13);
	// local vertices map back to the world ones
	for (size_t k = 0; k < box.size(); ++k) EXPECT_NEAR((b.centroid + b.orientation * b.localVertices[k] - box[k]).norm(), 0, 1e-14);
}

TEST(Nlgs, TwoBlocksStackedOnAFixedBaseCarryTheirWeight)
{
	using namespace bcm::solver;
	// bodies: 0 fixed base, 1 and 2 unit masses on a vertical line, points of unit lever arm 0 (pure translation)
	std::vector<BodyDofs> bodies(3);
	for (auto& b : bodies) {
		b.v.setZero();
		b.w.setZero();
		b.invMass.setZero();
		b.invInertia.setZero();
	}
	for (int i = 1; i <= 2; ++i) {
		bodies[i].invMass.setOnes();
		bodies[i].v = Vec3(0, 0, -1); // free velocity after a gravity impulse of 1
	}
	std::vector<Point> pts(2);
	for (int k = 0; k < 2; ++k) {
		Point& p = pts[k];
		p.a      = k;
		p.b      = k + 1;
		p.ra = p.rb = Vec3::Zero();
		p.frame.col(0) = Vec3(0, 0, 1);
		p.frame.col(1) = Vec3(1, 0, 0);
		p.frame.col(2) = Vec3(0, 1, 0);
		p.shift.setZero();
		p.r.setZero();
		p.law = Law::SignoriniCoulomb;
		p.mu  = 0.5;
		p.uRef = Vec3(0, 0, -1);
		computeDelassus(bodies, p);
	}
	Settings s;
	s.tolerance = 1e-14;
	s.maxSweeps = 200;
	const Report rep = solve(bodies, pts, s);
	EXPECT_TRUE(rep.converged);
	EXPECT_NEAR(pts[0].r[0], 2, 1e-12); // the base carries both blocks
	EXPECT_NEAR(pts[1].r[0], 1, 1e-12);
	EXPECT_NEAR(bodies[1].v.norm() + bodies[2].v.norm(), 0, 1e-12);
}

namespace {
// A vertical chain of n unit masses on a fixed base, linked by cohesive points, all given a free
// velocity -1 (one gravity impulse): the links must carry n, n-1, ..., 1.
std::vector<bcm::solver::Point> chain(std::vector<bcm::solver::BodyDofs>& bodies, int n)
{
	using namespace bcm::solver;
	bodies.assign(n + 1, BodyDofs());
	for (int i = 0; i <= n; ++i) {
		bodies[i].w.setZero();
		bodies[i].invInertia.setZero();
		bodies[i].invMass = i == 0 ? Vec3::Zero() : Vec3::Ones();
		bodies[i].v       = i == 0 ? Vec3::Zero() : Vec3(0, 0, -1);
	}
	std::vector<Point> pts;
	for (int k = 0; k < n; ++k) {
		pts.push_back(fixtures::verticalLink(k, k + 1));
		computeDelassus(bodies, pts.back());
	}
	return pts;
}

// The chain of n links solved with settings s: the report and the points' impulses after the solve.
struct ChainSolve {
	bcm::solver::Report             report;
	std::vector<bcm::solver::Point> points;
};
// The scene build(bodies) makes, solved with settings s.
template <class Build> ChainSolve solveScene(Build build, const bcm::solver::Settings& s)
{
	std::vector<bcm::solver::BodyDofs> bodies;
	ChainSolve                         out;
	out.points = build(bodies);
	out.report = bcm::solver::solve(bodies, out.points, s);
	return out;
}
ChainSolve solveChain(int n, const bcm::solver::Settings& s)
{
	return solveScene([n](std::vector<bcm::solver::BodyDofs>& bodies) { return chain(bodies, n); }, s);
}
}

TEST(Nlgs, AndersonAccelerationReachesTheSameSolutionInFewerSweeps)
{
	using namespace bcm::solver;
	Settings s;
	s.tolerance        = 1e-12;
	s.maxSweeps        = 20000;
	s.andersonDepth    = 0;
	const ChainSolve p = solveChain(20, s);
	s.andersonDepth    = 6;
	const ChainSolve f = solveChain(20, s);
	const Report &a = p.report, &b = f.report;
	ASSERT_TRUE(a.converged);
	ASSERT_TRUE(b.converged);
	for (int k = 0; k < 20; ++k) {
		EXPECT_NEAR(p.points[k].r[0], 20 - k, 1e-8);
		EXPECT_NEAR(f.points[k].r[0], 20 - k, 1e-8);
	}
	EXPECT_LT(b.sweeps * 5, a.sweeps) << "plain " << a.sweeps << " accelerated " << b.sweeps;
}

namespace {
ConvexShape cubeShape(const Vec3& origin, double a, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity())
{
	ConvexShape s;
	const Vec3  c = origin + Vec3::Constant(a / 2);
	for (int k = 0; k < 8; ++k) s.vertices.push_back(c + R * (Vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1) * a - Vec3::Constant(a / 2)));
	const int quads[6][4] = { { 0, 4, 6, 2 }, { 1, 3, 7, 5 }, { 0, 1, 5, 4 }, { 2, 6, 7, 3 }, { 0, 2, 3, 1 }, { 4, 5, 7, 6 } };
	for (const auto& q : quads) {
		s.triangles.push_back({ q[0], q[1], q[2] });
		s.triangles.push_back({ q[0], q[2], q[3] });
	}
	return s;
}

// `count` Voronoi cells of random seeds (drawn from rng) in the box [-1, 1]³
Tessellation cellsInBox(std::mt19937& rng, int count)
{
	std::uniform_real_distribution<double> unit(-1, 1);
	std::vector<Vec3>                      seeds, box;
	for (int k = 0; k < count; ++k) seeds.push_back(Vec3(unit(rng), unit(rng), unit(rng)));
	for (int k = 0; k < 8; ++k) box.push_back(Vec3(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1));
	return tessellateConvexHull(seeds, box);
}

// a cell turned by R about its centroid and put at `shift`, its faces fanned into triangles
ConvexShape cellShape(const Cell& c, const Eigen::Matrix3d& R, const Vec3& shift)
{
	ConvexShape s;
	for (const Vec3& v : c.vertices) s.vertices.push_back(R * (v - c.centroid) + shift);
	for (const auto& f : c.faces)
		for (size_t k = 1; k + 1 < f.size(); ++k) s.triangles.push_back({ f[0], f[k], f[k + 1] });
	return s;
}
}

TEST(CellPairContact, FaceEdgeAndVertexLandings)
{
	const ConvexShape A = cubeShape(Vec3(0, 0, 0), 1);
	// face to face, 0.01 apart, B shifted sideways by half a side: the overlap is a 0.5 × 1 rectangle
	PairContact c = cellPairContact(A, cubeShape(Vec3(0.5, 0, 1.01), 1), 0.05);
	ASSERT_TRUE(c.touching);
	EXPECT_NEAR((c.normal - Vec3(0, 0, 1)).norm(), 0, 1e-12);
	EXPECT_NEAR(c.separation, 0.01, 1e-12);
	EXPECT_EQ(c.pointsA.size(), 4u);
	for (size_t k = 0; k < c.pointsA.size(); ++k) EXPECT_NEAR((c.pointsB[k] - c.pointsA[k]).dot(c.normal), 0.01, 1e-12);
	// edge on face: B turned 45° about x, its lowest edge 0.01 above A's top face
	const Eigen::Matrix3d Rx = Eigen::AngleAxisd(M_PI / 4, Vec3::UnitX()).toRotationMatrix();
	const double          h  = std::sqrt(0.5);
	c                        = cellPairContact(A, cubeShape(Vec3(0, 0.5 - 0.5, 1.01 + h - 0.5), 1, Rx), 0.05);
	ASSERT_TRUE(c.touching);
	EXPECT_EQ(c.pointsA.size(), 2u);
	EXPECT_NEAR(c.separation, 0.01, 1e-9);
	// vertex on face: B turned so that one corner points down
	const Eigen::Matrix3d Rv = (Eigen::AngleAxisd(std::atan(std::sqrt(2.0)), Vec3(1, -1, 0).normalized()) ).toRotationMatrix();
	ConvexShape           V  = cubeShape(Vec3(0, 0, 0), 1, Rv);
	double                low = 1e9;
	for (const Vec3& v : V.vertices) low = std::min(low, v.z());
	for (Vec3& v : V.vertices) v += Vec3(0, 0, 1.01 - low);
	c = cellPairContact(A, V, 0.05);
	ASSERT_TRUE(c.touching);
	EXPECT_EQ(c.pointsA.size(), 1u);
	EXPECT_NEAR(c.separation, 0.01, 1e-9);
	// apart: nothing
	EXPECT_FALSE(cellPairContact(A, cubeShape(Vec3(0, 0, 1.2), 1), 0.05).touching);
	// a corner beside the face, not above it: no ghost contact
	EXPECT_FALSE(cellPairContact(A, cubeShape(Vec3(1.2, 0, 1.01), 1), 0.05).touching);
}

TEST(CellPairContact, EveryOverlappingVertexOfATiltedEdgeIsAPoint)
{
	// B's lowest edge sinks 1e-3 into A's top face and is tilted by 1e-6 rad: its two ends are 1e-6 apart in
	// height, far more than the alert distance, yet both overlap A and must both be contact points
	const ConvexShape A  = cubeShape(Vec3(0, 0, 0), 1);
	const Eigen::Matrix3d R = (Eigen::AngleAxisd(1e-6, Vec3::UnitY()) * Eigen::AngleAxisd(M_PI / 4, Vec3::UnitX())).toRotationMatrix();
	ConvexShape           B = cubeShape(Vec3(0, 0, 0), 1, R);
	double                low = 1e9;
	for (const Vec3& v : B.vertices) low = std::min(low, v.z());
	for (Vec3& v : B.vertices) v += Vec3(0, 0, 1 - 1e-3 - low);
	const PairContact c = cellPairContact(A, B, 1e-12);
	ASSERT_TRUE(c.touching);
	EXPECT_EQ(c.pointsA.size(), 2u);
	for (size_t k = 0; k < c.pointsA.size(); ++k) EXPECT_LT((c.pointsB[k] - c.pointsA[k]).dot(c.normal), -0.9e-3);
}

TEST(CellPairContact, HeightsOnAPolygonalFaceAreExact)
{
	// a hexagonal prism standing 0.01 above a tilted cube face: its many-vertex faces must get outward
	// normals (a fan sorted by angle from the first vertex), so the point heights are on the real faces
	ConvexShape P;
	for (int z = 0; z < 2; ++z)
		for (int k = 0; k < 6; ++k) P.vertices.emplace_back(0.3 * std::cos(k * M_PI / 3), 0.3 * std::sin(k * M_PI / 3), 1.01 + 0.5 * z);
	for (int k = 1; k + 1 < 6; ++k) {
		P.triangles.push_back({ 0, k + 1, k });
		P.triangles.push_back({ 6, 6 + k, 6 + k + 1 });
	}
	for (int k = 0; k < 6; ++k) {
		const int a = k, b = (k + 1) % 6;
		P.triangles.push_back({ a, b, 6 + b });
		P.triangles.push_back({ a, 6 + b, 6 + a });
	}
	const ConvexShape A = cubeShape(Vec3(-0.5, -0.5, 0), 1);
	const PairContact c = cellPairContact(A, P, 0.05);
	ASSERT_TRUE(c.touching);
	EXPECT_EQ(c.pointsA.size(), 6u);
	for (size_t k = 0; k < c.pointsA.size(); ++k) {
		EXPECT_NEAR(c.pointsA[k].z(), 1.0, 1e-12);
		EXPECT_NEAR(c.pointsB[k].z(), 1.01, 1e-12);
	}
}

TEST(CarryKeys, PointsKeepTheirIdentityWhateverTheOrder)
{
	const std::vector<Vec3> old { Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0) };
	const std::vector<int>  oldKeys { 7, 3, 5 };
	// the same points, moved a little and listed in another order, plus a new one
	const std::vector<Vec3> now { Vec3(0.01, 1, 0), Vec3(1, 1, 0), Vec3(0, 0.01, 0), Vec3(1.01, 0, 0) };
	const std::vector<int>  keys = carryKeys(old, oldKeys, now, 0);
	EXPECT_EQ(keys, (std::vector<int> { 5, 0, 7, 3 }));
	// a point that moved farther than half the new spacing gets a fresh key, never an old one
	const std::vector<int> far = carryKeys(old, oldKeys, { Vec3(0.6, 0.6, 0), Vec3(0.6, 0.9, 0) }, 3);
	EXPECT_EQ(far, (std::vector<int> { 4, 6 }));
	EXPECT_EQ(carryKeys({}, {}, { Vec3(0, 0, 0), Vec3(1, 0, 0) }, 2), (std::vector<int> { 2, 3 }));
}

// The edge pairs' axes are skipped where a bound of their separation cannot beat the best axis so far;
// the contact must be the exhaustive search's, bit for bit, for cells of a real tessellation in any placement
// (overlapping, touching, apart by less than the alert distance, apart).
TEST(CellPairContact, BoundedEdgeAxesGiveTheExhaustiveSearchsContact)
{
	std::mt19937                           rng(7);
	std::uniform_real_distribution<double> unit(-1, 1);
	const Tessellation                     t = cellsInBox(rng, 40);
	int overlapping = 0, touching = 0;
	for (int trial = 0; trial < 3000; ++trial) {
		const Cell& a = t.cells[size_t(trial) % t.cells.size()];
		const Cell& b = t.cells[size_t(trial * 7 + 3) % t.cells.size()];
		const Eigen::Matrix3d Ra = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
		const Eigen::Matrix3d Rb = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
		const ConvexShape     A  = cellShape(a, Ra, Vec3::Zero());
		double                ra = 0, rb = 0;
		for (const Vec3& v : a.vertices) ra = std::max(ra, (v - a.centroid).norm());
		for (const Vec3& v : b.vertices) rb = std::max(rb, (v - b.centroid).norm());
		const Vec3        direction = Vec3(unit(rng), unit(rng), unit(rng)).normalized();
		const ConvexShape B         = cellShape(b, Rb, direction * (ra + rb) * (0.3 + 0.8 * (unit(rng) + 1) / 2));
		const double      alert     = 0.02 * (ra + rb);
		const PairContact pruned = cellPairContact(A, B, alert, nullptr, true), all = cellPairContact(A, B, alert, nullptr, false);
		ASSERT_EQ(pruned.touching, all.touching) << "trial " << trial;
		ASSERT_EQ(pruned.separation, all.separation) << "trial " << trial;
		ASSERT_EQ((pruned.normal - all.normal).norm(), 0) << "trial " << trial;
		ASSERT_EQ(pruned.pointsA.size(), all.pointsA.size()) << "trial " << trial;
		for (size_t k = 0; k < all.pointsA.size(); ++k) ASSERT_EQ((pruned.pointsA[k] - all.pointsA[k]).norm(), 0) << "trial " << trial;
		overlapping += all.separation <= 0;
		touching += all.touching;
	}
	EXPECT_GT(overlapping, 300); // the pruned branch was exercised
	EXPECT_GT(touching, overlapping);
}

// The velocity floor adds F² per point to the measure's denominator, nothing else: the same sweeps, each measured
// 1/sqrt(1 + F²) of the plain measure on a chain whose points' reference velocities are all of norm 1, so the
// iteration stops at the first sweep below tolerance·sqrt(1 + F²).
TEST(Nlgs, TheVelocityFloorScalesTheMeasureAndStopsSooner)
{
	using namespace bcm::solver;
	Settings s;
	s.tolerance     = 1e-6;
	s.maxSweeps     = 20000;
	s.andersonDepth = 0;
	s.recordHistory = true;
	const Report a  = solveChain(20, s).report;
	s.velocityFloor = 3;
	const Report b  = solveChain(20, s).report;
	ASSERT_TRUE(a.converged);
	ASSERT_TRUE(b.converged);
	ASSERT_LT(b.sweeps, a.sweeps);
	for (int k = 0; k < b.sweeps; ++k) EXPECT_NEAR(b.history[size_t(k)], a.history[size_t(k)] / std::sqrt(10.), 1e-12 * a.history[size_t(k)]);
	EXPECT_GT(a.history[size_t(b.sweeps - 2)], s.tolerance * std::sqrt(10.) * (1 - 1e-12)); // not earlier
	EXPECT_LE(a.history[size_t(b.sweeps - 1)], s.tolerance * std::sqrt(10.) * (1 + 1e-12));
}

// With relaxation ω the measure is the correction the laws ask for, not ω times it: a block on a fixed base asks
// the same first correction whatever ω, and ends at the same impulse.
TEST(Nlgs, RelaxedSweepsMeasureTheCorrectionTheLawsAskFor)
{
	using namespace bcm::solver;
	Settings s;
	s.tolerance     = 1e-12;
	s.maxSweeps     = 2000;
	s.andersonDepth = 0;
	s.recordHistory = true;
	const ChainSolve full = solveChain(1, s);
	s.relaxation          = 0.5;
	const ChainSolve half = solveChain(1, s);
	const Report &a = full.report, &b = half.report;
	ASSERT_TRUE(a.converged);
	ASSERT_TRUE(b.converged);
	EXPECT_EQ(b.history[0], a.history[0]);
	EXPECT_GT(b.sweeps, a.sweeps); // half steps: geometric convergence, not one sweep
	EXPECT_NEAR(half.points[0].r[0], 1, 1e-10);
	EXPECT_NEAR(full.points[0].r[0], 1, 1e-12);
	// A point held at its cap ends exactly there, as the law needs to read its opening: the last sweep is a plain one
	// (relaxed sweeps alone approach the cap geometrically and stop ~tolerance short of it).  A mass flying up off the
	// base with 1 unit of momentum, held by a link of tension cap 0.5.
	std::vector<BodyDofs> cappedBodies;
	auto                  capped = chain(cappedBodies, 1);
	capped[0].tensionCap         = 0.5;
	cappedBodies[1].v            = Vec3(0, 0, 1);
	s.tolerance                  = 1e-6;
	ASSERT_TRUE(solve(cappedBodies, capped, s).converged);
	EXPECT_TRUE(bcm::law::atTensionCap(capped[0].r, 0.5)) << capped[0].r.transpose();
	EXPECT_NEAR(cappedBodies[1].v.z(), 0.5, 1e-15);
}

// A random cluster: bodies 1..n (body 0 fixed), each joined to a few others and to the base by cohesive points with
// lever arms and tilted frames, caps low enough that many bind, random free velocities: nonsmooth and coupled.
std::vector<bcm::solver::Point> randomCluster(std::vector<bcm::solver::BodyDofs>& bodies, int n, unsigned seed)
{
	using namespace bcm::solver;
	std::mt19937                           rng(seed);
	std::uniform_real_distribution<double> u(-1, 1);
	bodies.assign(size_t(n) + 1, BodyDofs());
	for (int i = 0; i <= n; ++i) {
		BodyDofs& b  = bodies[size_t(i)];
		b.fixed      = i == 0;
		b.invMass    = b.fixed ? Vec3::Zero() : Vec3::Constant(1 + 0.5 * u(rng));
		b.invInertia = b.fixed ? Mat3::Zero() : Mat3(Vec3::Constant(6 + 2 * u(rng)).asDiagonal());
		b.v          = b.fixed ? Vec3::Zero() : Vec3(u(rng), u(rng), u(rng) - 1);
		b.w          = b.fixed ? Vec3::Zero() : Vec3(u(rng), u(rng), u(rng));
	}
	std::vector<Point> pts;
	for (int i = 1; i <= n; ++i)
		for (int other : { i - 1, (i + 3) % (n + 1) })
			for (int k = 0; k < 3; ++k) {
				Point p;
				p.a  = other;
				p.b  = i;
				p.ra = 0.5 * Vec3(u(rng), u(rng), u(rng));
				p.rb = 0.5 * Vec3(u(rng), u(rng), u(rng));
				const Vec3 normal = Vec3(0.3 * u(rng), 0.3 * u(rng), 1).normalized();
				const Vec3 t1     = normal.unitOrthogonal();
				p.frame.col(0) = normal;
				p.frame.col(1) = t1;
				p.frame.col(2) = normal.cross(t1);
				p.shift.setZero();
				p.r.setZero();
				p.law        = Law::Cohesive;
				p.tensionCap = 0.05 + 0.1 * std::abs(u(rng));
				p.shearCap   = 0.05 + 0.1 * std::abs(u(rng));
				p.mu         = 0;
				p.uRef       = Vec3(1, 0, 0);
				computeDelassus(bodies, p);
				pts.push_back(p);
			}
	return pts;
}

// Anderson's restart rule: its memory is dropped only when the measure grows by more than Settings::andersonRestart.
// On a random cluster held at many of its caps (a nonsmooth problem: the combined iterates' measure rises now and then),
// every rise restarts it with 1, none does with an infinite factor, and the solution is the same.
TEST(Nlgs, AndersonRestartsOnlyOnRisesAboveItsFactor)
{
	using namespace bcm::solver;
	Settings s;
	s.tolerance     = 1e-12;
	s.maxSweeps     = 20000;
	s.andersonDepth = 6;
	s.recordHistory = true;
	auto capped     = [&](double restart) {
		s.andersonRestart = restart;
		return solveScene([](std::vector<BodyDofs>& bodies) { return randomCluster(bodies, 12, 2); }, s);
	};
	// sweeps whose measure exceeds the last one's by more than `factor`
	auto risesAbove = [](const Report& r, double factor) {
		int count = 0;
		for (size_t k = 1; k < r.history.size(); ++k) count += r.history[k] > factor * r.history[k - 1];
		return count;
	};
	const ChainSolve every = capped(1), tolerant = capped(1.02), never = capped(std::numeric_limits<double>::infinity());
	for (const ChainSolve* c : { &every, &tolerant, &never }) ASSERT_TRUE(c->report.converged);
	const int rises = risesAbove(every.report, 1), large = risesAbove(tolerant.report, 1.02);
	ASSERT_GT(rises, 0);
	EXPECT_EQ(every.report.andersonRestarts, rises);
	EXPECT_EQ(tolerant.report.andersonRestarts, large);
	EXPECT_EQ(never.report.andersonRestarts, 0);
	for (size_t k = 0; k < every.points.size(); ++k) {
		EXPECT_LT((tolerant.points[k].r - every.points[k].r).norm(), 1e-8);
		EXPECT_LT((never.points[k].r - every.points[k].r).norm(), 1e-8);
	}
}

TEST(CellPairContact, AKeptFaceTopologyGivesTheFreshSearchsContactBitForBit)
{
	// Voronoi cells turned step by step by small rotations (a cell's poses in an impact): the topology found at one pose
	// serves the next while the vertices keep their lexicographic order, and the faces and contacts are those found from
	// scratch to the bit; where the order changes, or for another shape's triangles, it is found again
	std::mt19937                           rng(11);
	std::uniform_real_distribution<double> unit(-1, 1);
	const Tessellation                     t = cellsInBox(rng, 30);
	int kept = 0, refound = 0, touching = 0;
	for (size_t cell = 0; cell + 1 < t.cells.size(); ++cell) {
		const Cell&       a = t.cells[cell];
		const Cell&       b = t.cells[cell + 1];
		const ConvexShape B = cellShape(b, Eigen::Matrix3d::Identity(), Vec3(0.55, 0.1, 0));
		std::shared_ptr<const FaceTopology> held;
		Eigen::Matrix3d                     R   = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
		const Eigen::Matrix3d               turn = Eigen::AngleAxisd(2e-3, Vec3(unit(rng), unit(rng), unit(rng)).normalized()).toRotationMatrix();
		for (int step = 0; step < 40; ++step, R = turn * R) {
			const ConvexShape   A = cellShape(a, R, Vec3::Zero());
			const PreparedShape fresh(A), reused(A, held);
			const bool          wasKept = held && reused.heldTopology() == held;
			kept += wasKept;
			refound += held && !wasKept;
			const ShapeFaces &f = fresh.faces(), &g = reused.faces();
			ASSERT_EQ(f.normals, g.normals) << "cell " << cell << " step " << step;
			ASSERT_EQ(f.offsets, g.offsets);
			ASSERT_EQ(f.edges, g.edges);
			ASSERT_EQ(fresh.shape.vertices, reused.shape.vertices);
			ASSERT_EQ(fresh.shape.triangles, reused.shape.triangles);
			const PreparedShape other(B);
			const PairContact   c1 = cellPairContact(fresh, other, 0.05), c2 = cellPairContact(reused, other, 0.05);
			ASSERT_EQ(c1.touching, c2.touching);
			ASSERT_EQ(c1.separation, c2.separation);
			ASSERT_EQ((c1.normal - c2.normal).norm(), 0);
			ASSERT_EQ(c1.pointsA, c2.pointsA);
			touching += c1.touching;
			held = reused.topology();
		}
		// another cell's shape is never taken for this one's (its triangles differ)
		const PreparedShape stranger(cellShape(b, R, Vec3::Zero()), held);
		EXPECT_NE(stranger.heldTopology(), held);
	}
	EXPECT_GT(kept, 100);   // most poses kept the topology
	EXPECT_GT(refound, 0);  // and some turned a vertex past another in the order
	EXPECT_GT(touching, 0); // the contacts compared were real ones
}
