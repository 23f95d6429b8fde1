// Contact between two convex polyhedral cells by the common-plane rule (Cundall): the separating axis
// of largest separation (face normals of either cell, cross products of their edges) is the common
// plane's normal; the support features of both cells within the alert distance of that plane, projected
// on it, overlap in a point (vertex contact), a segment (edge) or a polygon (face), whose vertices are
// the contact points.  Pure geometry, no YADE.
#pragma once
#include "Tessellation.hpp"
#include <array>

namespace bcm {
namespace geometry {

	struct ConvexShape {
		std::vector<Vec3>               vertices;  // world
		std::vector<std::array<int, 3>> triangles; // counter-clockwise seen from outside
	};

	struct PairContact {
		bool              touching = false; // the cells are closer than the alert distance
		Vec3              normal   = Vec3::UnitX(); // from A towards B
		double            separation = 0;   // signed distance between the support planes (< 0: overlap)
		std::vector<Vec3> pointsA, pointsB; // facing points on A's and B's surfaces
	};

	// The gap between A and B along the unit axis n (from A towards B): min over B of n·x minus max over A;
	// a lower bound of their distance, whatever the axis.
	double separationAlong(const ConvexShape& A, const ConvexShape& B, const Vec3& n);

	// A convex shape's faces: outward unit normals, offsets (normal·x on the face), true edges (vertex pairs).
	struct ShapeFaces {
		std::vector<Vec3>                normals;
		std::vector<double>              offsets;
		std::vector<std::pair<int, int>> edges;
	};

	// A cell's shape made ready for contact searches, so that one preparation serves all the searches of a cell
	// against its neighbours in one step: its vertices in canonical order (lexicographic; every loop then runs in an
	// order that does not depend on how the lists were given), their centroid and radius, and its faces (found on
	// first use: a search settled by its hint needs none).  Not for sharing between threads (faces() fills a cache).
	struct PreparedShape {
		explicit PreparedShape(const ConvexShape& shape);
		ConvexShape       shape; // canonical
		Vec3              centroid;
		double            radius;
		const ShapeFaces& faces() const;

	private:
		mutable ShapeFaces facesCache;
		mutable bool       facesKnown = false;
	};

	// `hint`: the previous step's normal, tried first (a persistent contact keeps its plane).  pruneEdgePairs: the
	// edge pairs' axes whose separation is bounded below the best so far are not evaluated (the same result as
	// evaluating every one, which `false` does: for tests).
	PairContact cellPairContact(const ConvexShape& A, const ConvexShape& B, double alert, const Vec3* hint = nullptr, bool pruneEdgePairs = true);
	// The same search on prepared shapes: the same result, bit for bit.
	PairContact cellPairContact(const PreparedShape& A, const PreparedShape& B, double alert, const Vec3* hint = nullptr, bool pruneEdgePairs = true);

} // namespace geometry
} // namespace bcm
