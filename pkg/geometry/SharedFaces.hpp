// Cohesive interfaces of user-made convex cells (from another tessellator, a NEPER file, by hand):
// faces of two cells that lie on a common plane with opposite normals and overlap with positive area.
// Input coordinates come rounded from files, so coplanarity is decided with a tolerance.
#pragma once
#include "Tessellation.hpp"

namespace bcm {
namespace geometry {

	// A convex cell from its vertex list: hull, faces merged across coplanar facets.  Throws
	// std::invalid_argument naming `cellIndex` when the points span no volume or are not in convex
	// position (a point farther than `tolerance` inside the hull of the others).
	Cell convexCell(const std::vector<Vec3>& points, double tolerance, int cellIndex);

	// Shared faces of `cells` (each from convexCell).  Two faces are coplanar when their normals are
	// opposite within `angleTolerance` [rad] and their planes are closer than `tolerance` [m]; the
	// interface is the intersection of the two polygons, kept when its area exceeds `minArea`.
	std::vector<Interface> sharedFaces(const std::vector<Cell>& cells, double tolerance, double angleTolerance, double minArea);

} // namespace geometry
} // namespace bcm
