// Exact Voronoi tessellation of a convex particle into convex cells, and the cohesive interfaces
// (shared faces) between them.  Pure C++ (Eigen + CGAL), no YADE.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace bcm {
namespace geometry {

	using Vec3 = Eigen::Matrix<double, 3, 1>;

	// Half-space n·x <= offset (n need not be unit).
	struct HalfSpace {
		Vec3   normal;
		double offset;
	};

	struct Cell {
		std::vector<Vec3>             vertices;
		std::vector<std::vector<int>> faces; // vertex indices, counter-clockwise seen from outside
		std::vector<int>              faceNeighbour; // cell index across each face, -1 on the particle's surface
		double                        volume;
		Vec3                          centroid;
	};

	struct Interface {
		int               cellA, cellB; // cellA < cellB
		std::vector<Vec3> polygon;      // ordered counter-clockwise around `normal`
		Vec3              normal;       // unit, from cellA towards cellB
		Vec3              centroid;
		double            area;
	};

	struct Tessellation {
		std::vector<Cell>      cells;
		std::vector<Interface> interfaces;
		double                 hullVolume;
		int                    tinyFacesDropped; // shared faces too small to be interfaces
	};

	// Voronoi cells of `seeds` clipped by the convex region {x : n_k·x <= offset_k}.  Seeds must be
	// distinct and inside the region (the boundary counts as inside).  A face shared by two cells becomes
	// an interface unless its area is below tinyFaceTolerance × (hull volume / number of cells)^(2/3);
	// such a face stays part of both cells' shapes.  Throws std::invalid_argument on bad input.
	Tessellation tessellateHalfSpaces(
	        const std::vector<Vec3>& seeds, const std::vector<HalfSpace>& region, double tinyFaceTolerance = 1e-9);

	// The same, with the region given as the convex hull of `hullPoints` (at least 4, not coplanar).
	Tessellation tessellateConvexHull(const std::vector<Vec3>& seeds, const std::vector<Vec3>& hullPoints, double tinyFaceTolerance = 1e-9);

	// Area vector (unit normal × area, right-hand rule on the vertex order) and area centroid of a planar polygon.
	Vec3 polygonAreaVector(const std::vector<Vec3>& polygon);
	Vec3 polygonCentroid(const std::vector<Vec3>& polygon);
	// Volume and centroid of a closed polyhedron whose faces are counter-clockwise seen from outside.
	void polyhedronVolumeAndCentroid(const std::vector<Vec3>& vertices, const std::vector<std::vector<int>>& faces, double& volume, Vec3& centroid);

	// Half-spaces of the convex hull of `points`, one per hull facet plane (coplanar facets merged).
	std::vector<HalfSpace> convexHullHalfSpaces(const std::vector<Vec3>& points);

} // namespace geometry
} // namespace bcm
