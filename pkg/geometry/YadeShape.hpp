// What YADE's Polyhedra::Initialize will make of a vertex list.  It takes the convex hull and then merges
// facets whose normalised plane equations differ by less than 1e-9 (squared), deleting vertices left with
// fewer than three edges; it then loops over the *input* count of vertices, so a list that loses vertices
// there corrupts memory.  We hand YADE only vertex lists that survive that step unchanged.
#pragma once
#include "Tessellation.hpp"

namespace bcm {
namespace geometry {

	// The subset of `points` (in input order) that YADE's hull-and-simplify step keeps.  Throws
	// std::invalid_argument if the points span no volume.
	std::vector<Vec3> yadeStableVertices(const std::vector<Vec3>& points);

} // namespace geometry
} // namespace bcm
