#include "geometry/ExactPolytope.hpp"
#include "geometry/Tessellation.hpp"
#include <gtest/gtest.h>
#include <map>
#include <algorithm>
#include <cmath>
#include <random>

using namespace bcm::geometry;

namespace {
std::vector<Vec3> cubeCorners(double a)
{
	std::vector<Vec3> v;
	for (int k = 0; k < 8; ++k) v.emplace_back((k & 1) * a, ((k >> 1) & 1) * a, ((k >> 2) & 1) * a);
	return v;
}

std::vector<Vec3> randomSeedsInCube(int n, double a, unsigned seed)
{
	std::mt19937_64                        rng(seed);
	std::uniform_real_distribution<double> u(0, a);
	std::vector<Vec3>                      s;
	for (int i = 0; i < n; ++i) s.emplace_back(u(rng), u(rng), u(rng));
	return s;
}

double polygonArea(const std::vector<Vec3>& p)
{
	Vec3 s = Vec3::Zero();
	for (size_t k = 1; k + 1 < p.size(); ++k) s += (p[k] - p[0]).cross(p[k + 1] - p[0]);
	return 0.5 * s.norm();
}

double signedDistanceToFacePlane(const Cell& c, size_t f, const Vec3& x)
{
	const auto& cyc = c.faces[f];
	Vec3        n   = Vec3::Zero();
	for (size_t k = 1; k + 1 < cyc.size(); ++k) n += (c.vertices[cyc[k]] - c.vertices[cyc[0]]).cross(c.vertices[cyc[k + 1]] - c.vertices[cyc[0]]);
	return n.normalized().dot(x - c.vertices[cyc[0]]);
}
}

TEST(ExactPolytope, BoxClippedByDiagonalPlaneHasHalfTheVolume)
{
	ExactPolytope b = ExactPolytope::box(ExactPoint(0, 0, 0), ExactPoint(1, 1, 1), 0);
	EXPECT_EQ(b.volume(), ExactFT(1));
	ASSERT_TRUE(b.clip(ExactPlane(1, 1, 0, -1), 7)); // keeps x + y <= 1
	EXPECT_EQ(b.volume(), ExactFT(1) / 2);
	EXPECT_EQ(b.faces().size(), 5u);
	EXPECT_EQ(b.vertices().size(), 6u);
}

TEST(ExactPolytope, ClipThroughVerticesAndTouchingPlanes)
{
	ExactPolytope b = ExactPolytope::box(ExactPoint(0, 0, 0), ExactPoint(1, 1, 1), 0);
	ASSERT_TRUE(b.clip(ExactPlane(1, 1, 1, -3), 1)); // touches one corner only: unchanged
	EXPECT_EQ(b.faces().size(), 6u);
	ASSERT_TRUE(b.clip(ExactPlane(1, 1, 1, -1), 2)); // through three corners: a tetrahedron
	EXPECT_EQ(b.volume(), ExactFT(1) / 6);
	EXPECT_EQ(b.faces().size(), 4u);
	EXPECT_FALSE(b.clip(ExactPlane(1, 1, 1, 0), 3)); // keeps x+y+z <= 0: only the origin touches
	EXPECT_TRUE(b.empty());
}

TEST(Tessellation, OneCellIsTheWholeRegion)
{
	const Tessellation t = tessellateConvexHull({ Vec3(0.5, 0.5, 0.5) }, cubeCorners(1));
	ASSERT_EQ(t.cells.size(), 1u);
	EXPECT_DOUBLE_EQ(t.cells[0].volume, 1.0);
	EXPECT_TRUE(t.interfaces.empty());
}

TEST(Tessellation, TwoSeedsSplitACubeAlongTheBisector)
{
	const Tessellation t = tessellateConvexHull({ Vec3(0.25, 0.5, 0.5), Vec3(0.75, 0.5, 0.5) }, cubeCorners(1));
	ASSERT_EQ(t.interfaces.size(), 1u);
	const Interface& i = t.interfaces[0];
	EXPECT_EQ(i.cellA, 0);
	EXPECT_EQ(i.cellB, 1);
	EXPECT_DOUBLE_EQ(i.area, 1.0);
	EXPECT_NEAR((i.normal - Vec3(1, 0, 0)).norm(), 0, 1e-15);
	EXPECT_NEAR((i.centroid - Vec3(0.5, 0.5, 0.5)).norm(), 0, 1e-15);
	EXPECT_DOUBLE_EQ(t.cells[0].volume, 0.5);
}

class RandomTessellation : public ::testing::TestWithParam<std::pair<int, unsigned>> {};

TEST_P(RandomTessellation, VolumesAddUpAndInterfacesLieOnBothCells)
{
	const auto [n, seed]  = GetParam();
	const double a        = 1e-3;
	const Tessellation t  = tessellateConvexHull(randomSeedsInCube(n, a, seed), cubeCorners(a));
	const double faceScale = std::pow(a * a * a / n, 2. / 3.);
	double       sum      = 0;
	for (const Cell& c : t.cells) {
		EXPECT_GT(c.volume, 0);
		sum += c.volume;
	}
	EXPECT_NEAR(sum / t.hullVolume - 1, 0, 1e-12);
	EXPECT_NEAR(t.hullVolume / (a * a * a) - 1, 0, 1e-14);
	for (const Interface& itf : t.interfaces) {
		EXPECT_NEAR(polygonArea(itf.polygon), itf.area, 1e-13 * faceScale);
		EXPECT_NEAR(itf.normal.norm(), 1, 1e-15);
		// the polygon is a face of both cells, with opposite orientations, and the normal points A -> B
		for (int side = 0; side < 2; ++side) {
			const Cell& c     = t.cells[side ? itf.cellB : itf.cellA];
			const int   other = side ? itf.cellA : itf.cellB;
			int         found = 0;
			for (size_t f = 0; f < c.faces.size(); ++f)
				if (c.faceNeighbour[f] == other) {
					++found;
					std::vector<Vec3> poly;
					for (int v : c.faces[f]) poly.push_back(c.vertices[v]);
					ASSERT_EQ(poly.size(), itf.polygon.size()) << "cells " << itf.cellA << " " << itf.cellB << " side " << side;
					// the same vertices, bit for bit (the geometry is exact), in the opposite order
					auto sorted = [](std::vector<Vec3> v) {
						std::sort(v.begin(), v.end(), [](const Vec3& a, const Vec3& b) { return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3); });
						return v;
					};
					EXPECT_EQ(sorted(poly), sorted(itf.polygon));
					for (const Vec3& p : itf.polygon) EXPECT_NEAR(signedDistanceToFacePlane(c, f, p), 0, 1e-15);
				}
			EXPECT_EQ(found, 1);
		}
		const Vec3 ca = t.cells[itf.cellA].centroid, cb = t.cells[itf.cellB].centroid;
		EXPECT_GT(itf.normal.dot(cb - ca), 0);
	}
	// every cell is convex: all its vertices lie inside each of its face planes
	for (const Cell& c : t.cells)
		for (size_t f = 0; f < c.faces.size(); ++f)
			for (const Vec3& v : c.vertices) EXPECT_LE(signedDistanceToFacePlane(c, f, v), 1e-15);
}

INSTANTIATE_TEST_SUITE_P(SeveralSizes, RandomTessellation,
        ::testing::Values(std::make_pair(2, 1u), std::make_pair(10, 2u), std::make_pair(100, 3u), std::make_pair(100, 4u), std::make_pair(1000, 5u)));

TEST(Tessellation, SameSeedsGiveBitIdenticalAreas)
{
	const auto s  = randomSeedsInCube(50, 1, 9);
	const auto t1 = tessellateConvexHull(s, cubeCorners(1)), t2 = tessellateConvexHull(s, cubeCorners(1));
	ASSERT_EQ(t1.interfaces.size(), t2.interfaces.size());
	for (size_t k = 0; k < t1.interfaces.size(); ++k) EXPECT_EQ(t1.interfaces[k].area, t2.interfaces[k].area);
}

TEST(Tessellation, DegenerateLatticeSeedsGiveExactCubes)
{
	// 27 seeds on a lattice: every Voronoi vertex is shared by 8 cells (maximally degenerate).
	std::vector<Vec3> s;
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
			for (int k = 0; k < 3; ++k) s.emplace_back((i + 0.5) / 3, (j + 0.5) / 3, (k + 0.5) / 3);
	const Tessellation t = tessellateConvexHull(s, cubeCorners(1));
	for (const Cell& c : t.cells) {
		EXPECT_NEAR(c.volume, 1. / 27, 1e-16);
		EXPECT_EQ(c.faces.size(), 6u);
	}
	// face-sharing pairs of a 3x3x3 grid: 3 directions × 2 × 9; vertex/edge contacts give no interface
	EXPECT_EQ(t.interfaces.size(), 54u);
	for (const Interface& i : t.interfaces) EXPECT_NEAR(i.area, 1. / 9, 1e-16);
}

TEST(Tessellation, NearlyCoincidentSeedsKeepBothCells)
{
	auto s = randomSeedsInCube(20, 1, 11);
	s.push_back(s[0] + Vec3(1e-12, 0, 0));
	const Tessellation t = tessellateConvexHull(s, cubeCorners(1));
	ASSERT_EQ(t.cells.size(), 21u);
	for (const Cell& c : t.cells) EXPECT_GT(c.volume, 0);
}

TEST(Tessellation, SeedsOnTheSurfaceAreAccepted)
{
	const Tessellation t = tessellateConvexHull({ Vec3(0, 0.5, 0.5), Vec3(1, 0.5, 0.5), Vec3(0, 0, 0) }, cubeCorners(1));
	double             sum = 0;
	for (const Cell& c : t.cells) sum += c.volume;
	EXPECT_NEAR(sum, 1, 1e-15);
}

TEST(Tessellation, BadInputIsRejected)
{
	EXPECT_THROW(tessellateConvexHull({}, cubeCorners(1)), std::invalid_argument);
	EXPECT_THROW(tessellateConvexHull({ Vec3(2, 0, 0) }, cubeCorners(1)), std::invalid_argument);
	EXPECT_THROW(tessellateConvexHull({ Vec3(0.5, 0.5, 0.5), Vec3(0.5, 0.5, 0.5) }, cubeCorners(1)), std::invalid_argument);
	EXPECT_THROW(tessellateConvexHull({ Vec3(NAN, 0.5, 0.5) }, cubeCorners(1)), std::invalid_argument);
	EXPECT_THROW(tessellateConvexHull({ Vec3(0.5, 0.5, 0) }, { Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0) }), std::invalid_argument);
	// an unbounded set of half-spaces
	std::vector<HalfSpace> open { { Vec3(1, 0, 0), 1 }, { Vec3(-1, 0, 0), 1 }, { Vec3(0, 1, 0), 1 }, { Vec3(0, -1, 0), 1 } };
	EXPECT_THROW(tessellateHalfSpaces({ Vec3(0, 0, 0) }, open), std::invalid_argument);
}

TEST(Tessellation, HalfSpacesAndPointsGiveTheSameCells)
{
	const auto                   s = randomSeedsInCube(30, 1, 5);
	const std::vector<HalfSpace> h = convexHullHalfSpaces(cubeCorners(1));
	EXPECT_EQ(h.size(), 6u);
	const Tessellation a = tessellateHalfSpaces(s, h), b = tessellateConvexHull(s, cubeCorners(1));
	ASSERT_EQ(a.interfaces.size(), b.interfaces.size());
	for (size_t k = 0; k < a.interfaces.size(); ++k) EXPECT_EQ(a.interfaces[k].area, b.interfaces[k].area);
}
