#include "SharedFaces.hpp"
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/convex_hull_3.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace bcm {
namespace geometry {

	namespace {
		using K          = CGAL::Exact_predicates_inexact_constructions_kernel;
		using Polyhedron = CGAL::Polyhedron_3<K>;

		Vec3 toVec3(const K::Point_3& p) { return Vec3(p.x(), p.y(), p.z()); }

		struct FacePlane {
			Vec3   normal; // unit, outward
			double offset; // normal·x on the face
		};

		std::vector<Vec3> facePolygon(const Cell& c, size_t f)
		{
			std::vector<Vec3> p;
			for (int v : c.faces[f]) p.push_back(c.vertices[v]);
			return p;
		}

		FacePlane planeOf(const Cell& c, size_t f)
		{
			const std::vector<Vec3> polygon = facePolygon(c, f);
			const Vec3              n       = polygonAreaVector(polygon).normalized();
			return FacePlane { n, n.dot(polygonCentroid(polygon)) };
		}

		// Sutherland–Hodgman: the part of convex polygon `subject` inside convex polygon `clip` (both
		// counter-clockwise in 2D).
		std::vector<Eigen::Vector2d> clipConvex(std::vector<Eigen::Vector2d> subject, const std::vector<Eigen::Vector2d>& clip)
		{
			for (size_t k = 0; k < clip.size() && !subject.empty(); ++k) {
				const Eigen::Vector2d a = clip[k], b = clip[(k + 1) % clip.size()];
				auto inside = [&](const Eigen::Vector2d& p) { return (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x() >= 0; };
				std::vector<Eigen::Vector2d> out;
				for (size_t i = 0; i < subject.size(); ++i) {
					const Eigen::Vector2d p = subject[i], q = subject[(i + 1) % subject.size()];
					const bool            pin = inside(p), qin = inside(q);
					if (pin) out.push_back(p);
					if (pin != qin) {
						const double dp = (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x();
						const double dq = (b - a).x() * (q - a).y() - (b - a).y() * (q - a).x();
						out.push_back(p + (q - p) * (dp / (dp - dq)));
					}
				}
				subject = std::move(out);
			}
			return subject;
		}
	}

	Cell convexCell(const std::vector<Vec3>& points, double tolerance, int cellIndex)
	{
		const std::string name = "cell " + std::to_string(cellIndex);
		for (const Vec3& p : points)
			if (!p.allFinite()) throw std::invalid_argument(name + " has a NaN or infinite coordinate");
		if (points.size() < 4) throw std::invalid_argument(name + " has " + std::to_string(points.size()) + " vertices; a cell needs at least 4");
		std::vector<K::Point_3> pts;
		for (const Vec3& p : points) pts.emplace_back(p[0], p[1], p[2]);
		Polyhedron P;
		CGAL::convex_hull_3(pts.begin(), pts.end(), P);
		if (P.size_of_facets() < 4) throw std::invalid_argument(name + ": its vertices are coplanar (no volume)");

		// hull vertices and triangles, then triangles grouped into faces by their plane
		Cell                           c;
		std::map<const void*, int>     index;
		for (auto v = P.vertices_begin(); v != P.vertices_end(); ++v) {
			index[&*v] = int(c.vertices.size());
			c.vertices.push_back(toVec3(v->point()));
		}
		Vec3 lo = c.vertices[0], hi = c.vertices[0];
		for (const Vec3& v : c.vertices) {
			lo = lo.cwiseMin(v);
			hi = hi.cwiseMax(v);
		}
		const double size = (hi - lo).norm();
		struct Group {
			FacePlane        plane;
			std::vector<int> vertices;
		};
		std::vector<Group> groups;
		for (auto f = P.facets_begin(); f != P.facets_end(); ++f) {
			std::vector<int> tri;
			auto             h = f->facet_begin();
			do tri.push_back(index[&*h->vertex()]);
			while (++h != f->facet_begin());
			const Vec3 n = (c.vertices[tri[1]] - c.vertices[tri[0]]).cross(c.vertices[tri[2]] - c.vertices[tri[0]]).normalized();
			const FacePlane plane { n, n.dot(c.vertices[tri[0]]) };
			Group* g = nullptr;
			for (Group& candidate : groups)
				if (candidate.plane.normal.dot(n) > 1 - 1e-12 && std::abs(candidate.plane.offset - plane.offset) <= tolerance) g = &candidate;
			if (!g) {
				groups.push_back(Group { plane, {} });
				g = &groups.back();
			}
			for (int v : tri)
				if (std::find(g->vertices.begin(), g->vertices.end(), v) == g->vertices.end()) g->vertices.push_back(v);
		}
		for (Group& g : groups) {
			Vec3 centre = Vec3::Zero();
			for (int v : g.vertices) centre += c.vertices[v];
			centre /= double(g.vertices.size());
			const Vec3 u = (c.vertices[g.vertices[0]] - centre).normalized(), w = g.plane.normal.cross(u);
			std::sort(g.vertices.begin(), g.vertices.end(), [&](int a, int b) {
				const Vec3 da = c.vertices[a] - centre, db = c.vertices[b] - centre;
				return std::atan2(da.dot(w), da.dot(u)) < std::atan2(db.dot(w), db.dot(u));
			});
			c.faces.push_back(g.vertices);
			c.faceNeighbour.push_back(-1);
		}
		polyhedronVolumeAndCentroid(c.vertices, c.faces, c.volume, c.centroid);
		if (!(c.volume > 0)) throw std::invalid_argument(name + " has no volume");

		// convex position: every input point lies on the hull's boundary (within tolerance)
		for (size_t i = 0; i < points.size(); ++i) {
			double depth = std::numeric_limits<double>::infinity();
			for (size_t f = 0; f < c.faces.size(); ++f) {
				const FacePlane pl = planeOf(c, f);
				depth              = std::min(depth, pl.offset - pl.normal.dot(points[i]));
			}
			if (depth > tolerance + 1e-12 * size)
				throw std::invalid_argument(name + " is not convex: its vertex " + std::to_string(i) + " lies " + std::to_string(depth)
				                            + " m inside the hull of the others (tolerance " + std::to_string(tolerance) + " m)");
		}
		return c;
	}

	std::vector<Interface> sharedFaces(const std::vector<Cell>& cells, double tolerance, double angleTolerance, double minArea)
	{
		struct Box {
			Vec3 lo, hi;
			int  cell;
		};
		std::vector<Box> boxes;
		for (size_t i = 0; i < cells.size(); ++i) {
			Box b { cells[i].vertices[0], cells[i].vertices[0], int(i) };
			for (const Vec3& v : cells[i].vertices) {
				b.lo = b.lo.cwiseMin(v);
				b.hi = b.hi.cwiseMax(v);
			}
			b.lo.array() -= tolerance;
			b.hi.array() += tolerance;
			boxes.push_back(b);
		}
		std::sort(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) { return a.lo.x() < b.lo.x(); });
		const double           cosLimit = -std::cos(angleTolerance);
		std::vector<Interface> out;
		for (size_t p = 0; p < boxes.size(); ++p)
			for (size_t q = p + 1; q < boxes.size() && boxes[q].lo.x() <= boxes[p].hi.x(); ++q) {
				if ((boxes[q].lo.array() > boxes[p].hi.array()).any() || (boxes[p].lo.array() > boxes[q].hi.array()).any()) continue;
				const int   ia = std::min(boxes[p].cell, boxes[q].cell), ib = std::max(boxes[p].cell, boxes[q].cell);
				const Cell &A = cells[ia], &B = cells[ib];
				for (size_t fa = 0; fa < A.faces.size(); ++fa) {
					const FacePlane pa = planeOf(A, fa);
					for (size_t fb = 0; fb < B.faces.size(); ++fb) {
						const FacePlane pb = planeOf(B, fb);
						if (pa.normal.dot(pb.normal) > cosLimit || std::abs(pa.offset + pb.offset) > tolerance) continue;
						// both polygons in a 2D frame of A's face; B's face runs the other way round
						const Vec3 origin = pa.normal * pa.offset;
						const Vec3 u      = (A.vertices[A.faces[fa][1]] - A.vertices[A.faces[fa][0]]).normalized();
						const Vec3 w      = pa.normal.cross(u);
						std::vector<Eigen::Vector2d> polyA, polyB;
						for (int v : A.faces[fa]) polyA.emplace_back((A.vertices[v] - origin).dot(u), (A.vertices[v] - origin).dot(w));
						for (auto it = B.faces[fb].rbegin(); it != B.faces[fb].rend(); ++it)
							polyB.emplace_back((B.vertices[*it] - origin).dot(u), (B.vertices[*it] - origin).dot(w));
						const std::vector<Eigen::Vector2d> common = clipConvex(polyA, polyB);
						if (common.size() < 3) continue;
						Interface itf;
						for (const auto& x : common) itf.polygon.push_back(origin + x.x() * u + x.y() * w);
						itf.area = polygonAreaVector(itf.polygon).norm();
						if (!(itf.area > minArea)) continue;
						itf.cellA    = ia;
						itf.cellB    = ib;
						itf.normal   = pa.normal;
						itf.centroid = polygonCentroid(itf.polygon);
						out.push_back(std::move(itf));
					}
				}
			}
		std::sort(out.begin(), out.end(), [](const Interface& a, const Interface& b) { return std::make_pair(a.cellA, a.cellB) < std::make_pair(b.cellA, b.cellB); });
		return out;
	}

} // namespace geometry
} // namespace bcm
