#include "ExactPolytope.hpp"
#include <map>
#include <stdexcept>
#include <utility>

namespace bcm {
namespace geometry {

	ExactPolytope ExactPolytope::box(const ExactPoint& lo, const ExactPoint& hi, int tag)
	{
		ExactPolytope b;
		for (int k = 0; k < 8; ++k)
			b.points.emplace_back((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
		// vertex k has bits (x, y, z); cycles counter-clockwise seen from outside
		const int cycles[6][4] = { { 0, 4, 6, 2 }, { 1, 3, 7, 5 }, { 0, 1, 5, 4 }, { 2, 6, 7, 3 }, { 0, 2, 3, 1 }, { 4, 5, 7, 6 } };
		const ExactFT zero(0), one(1);
		const ExactPlane planes[6] = { ExactPlane(-one, zero, zero, lo.x()), ExactPlane(one, zero, zero, -hi.x()),
			                       ExactPlane(zero, -one, zero, lo.y()), ExactPlane(zero, one, zero, -hi.y()),
			                       ExactPlane(zero, zero, -one, lo.z()), ExactPlane(zero, zero, one, -hi.z()) };
		for (int f = 0; f < 6; ++f)
			b.faceList.push_back(Face { planes[f], tag, { cycles[f][0], cycles[f][1], cycles[f][2], cycles[f][3] } });
		return b;
	}

	int ExactPolytope::addPoint(const ExactPoint& p)
	{
		points.push_back(p);
		return int(points.size()) - 1;
	}

	bool ExactPolytope::clip(const ExactPlane& plane, int tag)
	{
		if (faceList.empty()) return false;
		std::vector<CGAL::Oriented_side> side(points.size());
		bool                             anyPositive = false, anyNegative = false;
		for (size_t v = 0; v < points.size(); ++v) {
			side[v] = plane.oriented_side(points[v]);
			anyPositive |= side[v] == CGAL::ON_POSITIVE_SIDE;
			anyNegative |= side[v] == CGAL::ON_NEGATIVE_SIDE;
		}
		if (!anyPositive) return true;
		if (!anyNegative) {
			faceList.clear();
			points.clear();
			return false;
		}
		// Which face lies across each directed edge: the crossing point of an edge is the intersection of
		// the cutting plane with the planes of the edge's two faces (depth-one construction).
		std::map<std::pair<int, int>, int> faceOfEdge;
		for (size_t f = 0; f < faceList.size(); ++f) {
			const auto& c = faceList[f].cycle;
			for (size_t k = 0; k < c.size(); ++k)
				faceOfEdge[{ c[k], c[(k + 1) % c.size()] }] = int(f);
		}
		std::map<std::pair<int, int>, int> crossingOfEdge;
		std::vector<bool>                  onPlane(points.size());
		for (size_t v = 0; v < points.size(); ++v)
			onPlane[v] = side[v] == CGAL::ON_ORIENTED_BOUNDARY;
		auto crossing = [&](int a, int b, const ExactPlane& facePlane) {
			const std::pair<int, int> key(std::min(a, b), std::max(a, b));
			auto                      it = crossingOfEdge.find(key);
			if (it != crossingOfEdge.end()) return it->second;
			const ExactPlane& otherPlane = faceList[faceOfEdge.at({ b, a })].plane;
			const auto        result     = CGAL::intersection(facePlane, otherPlane, plane);
			const ExactPoint* p          = result ? boost::get<ExactPoint>(&*result) : nullptr;
			if (!p) throw std::logic_error("ExactPolytope::clip: an edge crossing the plane has no single crossing point");
			const int id = addPoint(*p);
			onPlane.push_back(true);
			crossingOfEdge[key] = id;
			return id;
		};

		std::vector<Face> kept;
		std::map<int, int> nextOnNewFace; // edges of the new face, as successor links
		for (const Face& face : faceList) {
			std::vector<int> cycle;
			const auto&      c = face.cycle;
			for (size_t k = 0; k < c.size(); ++k) {
				const int a = c[k], b = c[(k + 1) % c.size()];
				if (side[a] != CGAL::ON_POSITIVE_SIDE) cycle.push_back(a);
				if ((side[a] == CGAL::ON_NEGATIVE_SIDE && side[b] == CGAL::ON_POSITIVE_SIDE)
				    || (side[a] == CGAL::ON_POSITIVE_SIDE && side[b] == CGAL::ON_NEGATIVE_SIDE))
					cycle.push_back(crossing(a, b, face.plane));
			}
			if (cycle.size() < 3) continue;
			for (size_t k = 0; k < cycle.size(); ++k) {
				const int p = cycle[k], q = cycle[(k + 1) % cycle.size()];
				if (onPlane[p] && onPlane[q]) nextOnNewFace[q] = p; // the new face runs the other way
			}
			kept.push_back(Face { face.plane, face.tag, std::move(cycle) });
		}
		if (nextOnNewFace.size() >= 3) {
			std::vector<int> cycle;
			const int        start = nextOnNewFace.begin()->first;
			int              v     = start;
			do {
				cycle.push_back(v);
				auto it = nextOnNewFace.find(v);
				if (it == nextOnNewFace.end() || cycle.size() > nextOnNewFace.size())
					throw std::logic_error("ExactPolytope::clip: the new face's boundary is not one closed loop");
				v = it->second;
			} while (v != start);
			kept.push_back(Face { plane, tag, std::move(cycle) });
		}
		faceList = std::move(kept);
		dropUnusedPoints();
		return !faceList.empty();
	}

	void ExactPolytope::dropUnusedPoints()
	{
		std::vector<int> newIndex(points.size(), -1);
		std::vector<ExactPoint> used;
		for (Face& f : faceList)
			for (int& v : f.cycle) {
				if (newIndex[v] < 0) {
					newIndex[v] = int(used.size());
					used.push_back(points[v]);
				}
				v = newIndex[v];
			}
		points = std::move(used);
	}

	ExactFT ExactPolytope::volume() const
	{
		ExactFT six(0);
		if (points.empty()) return six;
		const ExactPoint& o = points[0];
		for (const Face& f : faceList)
			for (size_t k = 1; k + 1 < f.cycle.size(); ++k)
				six += CGAL::determinant(points[f.cycle[0]] - o, points[f.cycle[k]] - o, points[f.cycle[k + 1]] - o);
		return six / 6;
	}

} // namespace geometry
} // namespace bcm
