// Material points at which the solver enforces a contact law.
#pragma once
#include "Tessellation.hpp"

namespace bcm {
namespace geometry {

	struct WeightedPoints {
		std::vector<Vec3>   points;
		std::vector<double> weights; // area shares, summing to the polygon's area
	};

	// n >= 3 points with equal shares s/n of a planar polygon, placed on its inertia ellipse so that they
	// reproduce the polygon's area, centroid and second moment of area exactly: the interface then
	// resists relative rotation (bending, twisting) as the distributed polygon would.  The first point
	// lies on the ellipse's major axis.
	WeightedPoints interfacePoints(const std::vector<Vec3>& polygon, const Vec3& normal, int n);

	// The points LMGC90 puts on a face-to-face contact: the corners of a convex polygon (repeated and collinear
	// vertices dropped), at most `maxPoints` of them — the ones whose interior angle is nearest a right angle,
	// kept in the polygon's order — each with the share s/n.  The area is reproduced, the centroid and the
	// second moment of area only for symmetric polygons (a corner placement resists bending more than the
	// distributed polygon would).
	WeightedPoints vertexPoints(const std::vector<Vec3>& polygon, int maxPoints = 4);

	// Unit vector orthogonal to `normal`, chosen deterministically (the first tangent of a local frame).
	Vec3 someTangent(const Vec3& normal);

	// Common-plane rule for a convex cell against a plane: the cell's vertices whose distance to the
	// plane is at most `alert` (penetrated ones included); at most `maxPoints` of them
	// (0: no limit): the closest vertex, then the ones that span the largest area (vertex, edge or face
	// landing gives 1, 2 or 3 points).  Returns vertex indices.
	// `previous` (the last step's choice) is preferred among the candidates, so that round-off does not
	// make the choice flicker between equivalent vertices of a resting face (which would lose warm starts).
	std::vector<int> planeContactVertices(
	        const std::vector<double>& distances, const std::vector<Vec3>& vertices, const Vec3& normal, double alert, int maxPoints, const std::vector<int>& previous = {});

	// Identities for contact points recomputed from scratch each step (cell-cell contacts): a new point takes
	// the key of the previous step's point nearest to it if that one is closer than half the spacing of the
	// new points (each old key used once, closest pairs first), else a key not used before.  Warm starts
	// then follow the material points instead of the order in which a polygon clipping lists them.
	std::vector<int> carryKeys(const std::vector<Vec3>& oldPoints, const std::vector<int>& oldKeys, const std::vector<Vec3>& newPoints, int firstKey);

} // namespace geometry
} // namespace bcm
