// Contact between two convex polyhedral cells by the common-plane rule (Cundall): the separating axis
// of largest separation (face normals of either cell, cross products of their edges) is the common
// plane's normal; the support features of both cells within the alert distance of that plane, projected
// on it, overlap in a point (vertex contact), a segment (edge) or a polygon (face), whose vertices are
// the contact points.  Pure geometry, no YADE.
#pragma once
#include "Tessellation.hpp"
#include <array>
#include <memory>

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

	// What of a shape's faces depends on its topology only, not on where it is: its canonical order (the permutation
	// sorting its vertices lexicographically, and the triangles renumbered by it), which triangles make each face, each
	// face's vertices (ascending, and in fan order around it) and the true edges.  Found on one pose of a cell, it holds
	// for any pose its vertices keep the same lexicographic order in: ShapeFaces then need only their normals and offsets
	// computed again, by the same operations (the same bits as from scratch).
	struct FaceTopology {
		struct Face {
			std::vector<int> ascending, fan;
			int              firstTriangle = 0; // the canonical triangle that opened the face: its normal if the fan's area is 0
		};
		std::vector<int>                 order;     // order[k]: the given vertex at canonical place k
		std::vector<std::array<int, 3>>  given;     // the triangles as given (the topology holds for these only)
		std::vector<std::array<int, 3>>  triangles; // canonical
		std::vector<Face>                faces;
		std::vector<std::pair<int, int>> edges;
	};
	// The face topology of a shape already in canonical order (order and triangles left to the caller).
	FaceTopology faceTopologyOf(const ConvexShape& canonical);

	// A cell's shape made ready for contact searches, so that one preparation serves all the searches of a cell
	// against its neighbours in one step: its vertices in canonical order (lexicographic; every loop then runs in an
	// order that does not depend on how the lists were given), their centroid and radius, and its faces (found on
	// first use: a search settled by its hint needs none).  Not for sharing between threads (faces() fills a cache).
	// `known`: the topology of an earlier pose of the same cell, used where it still holds (same triangles, vertices in
	// the same lexicographic order), found again otherwise; topology() gives what the faces used, for the next pose.
	struct PreparedShape {
		explicit PreparedShape(const ConvexShape& shape, std::shared_ptr<const FaceTopology> known = nullptr);
		ConvexShape       shape; // canonical
		Vec3              centroid;
		double            radius;
		const ShapeFaces& faces() const;
		// the topology faces() used or will use (found now if none is held yet), and the one held without finding it
		std::shared_ptr<const FaceTopology> topology() const;
		std::shared_ptr<const FaceTopology> heldTopology() const { return topologyCache; }

	private:
		mutable std::shared_ptr<const FaceTopology> topologyCache;
		mutable ShapeFaces                          facesCache;
		mutable bool                                facesKnown = false;
		std::vector<int>                            order;
		std::vector<std::array<int, 3>>             given;
	};

	// `hint`: the previous step's normal, tried first (a persistent contact keeps its plane).  pruneEdgePairs: the
	// edge pairs' axes whose separation is bounded below the best so far are not evaluated (the same result as
	// evaluating every one, which `false` does: for tests).
	PairContact cellPairContact(const ConvexShape& A, const ConvexShape& B, double alert, const Vec3* hint = nullptr, bool pruneEdgePairs = true);
	// The same search on prepared shapes: the same result, bit for bit.
	PairContact cellPairContact(const PreparedShape& A, const PreparedShape& B, double alert, const Vec3* hint = nullptr, bool pruneEdgePairs = true);

} // namespace geometry
} // namespace bcm
