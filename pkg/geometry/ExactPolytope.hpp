// A convex polytope with exact rational geometry (CGAL's lazy exact kernel), built by clipping with
// half-spaces.  Every vertex is the intersection of three face planes, so two cells that share a face
// compute bit-identical shared vertices, and volumes add up exactly.
#pragma once
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <vector>

namespace bcm {
namespace geometry {

	using ExactKernel = CGAL::Exact_predicates_exact_constructions_kernel;
	using ExactPoint  = ExactKernel::Point_3;
	using ExactPlane  = ExactKernel::Plane_3;
	using ExactVector = ExactKernel::Vector_3;
	using ExactFT     = ExactKernel::FT;

	class ExactPolytope {
	public:
		struct Face {
			ExactPlane       plane; // the polytope lies on its negative side
			int              tag;   // who made the face (caller's meaning)
			std::vector<int> cycle; // vertex indices, counter-clockwise seen from outside
		};

		// Axis-aligned box [lo, hi]; its six faces get `tag`.
		static ExactPolytope box(const ExactPoint& lo, const ExactPoint& hi, int tag);

		// Keeps the part on the negative (or zero) side of `plane`; a new face gets `tag`.
		// Returns false when nothing of positive volume is left (the polytope is then empty).
		bool clip(const ExactPlane& plane, int tag);

		const std::vector<ExactPoint>& vertices() const { return points; }
		const std::vector<Face>&       faces() const { return faceList; }
		bool                           empty() const { return faceList.empty(); }

		ExactFT volume() const;

	private:
		std::vector<ExactPoint> points;
		std::vector<Face>       faceList;

		int  addPoint(const ExactPoint& p);
		void dropUnusedPoints();
	};


} // namespace geometry
} // namespace bcm
