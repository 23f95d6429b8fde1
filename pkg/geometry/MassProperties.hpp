// Volume, centroid and principal axes of a convex cell, computed deterministically from its exact
// vertices and faces.  (YADE's Polyhedra::Initialize gives the same values to round-off, but its last
// bits vary from run to run, which would make simulations irreproducible.)
#pragma once
#include "Tessellation.hpp"
#include <Eigen/Geometry>

namespace bcm {
namespace geometry {

	struct MassProperties {
		double                      volume;
		Vec3                        centroid;
		Vec3                        principalMoments; // of unit density, ascending [m⁵]
		Eigen::Quaterniond          orientation;      // principal frame -> world
		std::vector<Vec3>           localVertices;    // in the principal frame, relative to the centroid
	};

	MassProperties massProperties(const std::vector<Vec3>& vertices, const std::vector<std::vector<int>>& faces);

} // namespace geometry
} // namespace bcm
