#include "Tessellation.hpp"
#include "ExactPolytope.hpp"
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/convex_hull_3.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

namespace bcm {
namespace geometry {

	namespace {
		using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;

		constexpr int SURFACE_TAG = -1; // faces made by the region's half-spaces

		// Rounds the exact value, not its interval approximation: two constructions of the same point (the
		// shared vertex as seen from two cells) must give the same doubles.
		double toDouble(const ExactFT& x) { return CGAL::to_double(CGAL::exact(x)); }
		Vec3   toVec3(const ExactPoint& p) { return Vec3(toDouble(p.x()), toDouble(p.y()), toDouble(p.z())); }
		ExactPoint toExact(const Vec3& v) { return ExactPoint(v[0], v[1], v[2]); }

		void requireFinite(const std::vector<Vec3>& points, const char* what)
		{
			for (size_t i = 0; i < points.size(); ++i)
				if (!points[i].allFinite()) throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "] has a NaN or infinite coordinate");
		}

		// Pairs of Voronoi neighbours = edges of the Delaunay triangulation (exact predicates).
		std::vector<std::vector<int>> voronoiNeighbours(const std::vector<Vec3>& seeds)
		{
			using Vb = CGAL::Triangulation_vertex_base_with_info_3<int, Epick>;
			using Tds = CGAL::Triangulation_data_structure_3<Vb>;
			using Delaunay = CGAL::Delaunay_triangulation_3<Epick, Tds>;
			std::vector<std::pair<Epick::Point_3, int>> pts;
			for (size_t i = 0; i < seeds.size(); ++i) pts.emplace_back(Epick::Point_3(seeds[i][0], seeds[i][1], seeds[i][2]), int(i));
			Delaunay dt(pts.begin(), pts.end());
			if (dt.number_of_vertices() != seeds.size()) throw std::invalid_argument("seeds must be distinct: two seeds coincide exactly");
			std::vector<std::vector<int>> nb(seeds.size());
			for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
				const int a = e->first->vertex(e->second)->info(), b = e->first->vertex(e->third)->info();
				nb[a].push_back(b);
				nb[b].push_back(a);
			}
			// clipping order fixes vertex and face order: make it independent of the triangulation's internals
			for (auto& list : nb) std::sort(list.begin(), list.end());
			return nb;
		}

		bool spansVolume(const std::vector<ExactPoint>& pts)
		{
			size_t i = 1, j;
			while (i < pts.size() && pts[i] == pts[0]) ++i;
			for (j = i + 1; j < pts.size() && CGAL::collinear(pts[0], pts[i], pts[j]); ++j) {}
			for (size_t k = j + 1; k < pts.size(); ++k)
				if (!CGAL::coplanar(pts[0], pts[i], pts[j], pts[k])) return true;
			return false;
		}

		Vec3 unit(const ExactVector& v)
		{
			const Vec3 d(CGAL::to_double(v.x()), CGAL::to_double(v.y()), CGAL::to_double(v.z()));
			return d / d.norm();
		}
	}

	namespace {
		std::vector<ExactPlane> exactHullPlanes(const std::vector<Vec3>& points)
	{
		requireFinite(points, "hull point");
		if (points.size() < 4) throw std::invalid_argument("a convex hull needs at least 4 points, got " + std::to_string(points.size()));
		std::vector<ExactPoint> pts;
		for (const Vec3& p : points) pts.push_back(toExact(p));
		if (!spansVolume(pts)) throw std::invalid_argument("the hull points are coplanar (a flat hull has no volume)");
		CGAL::Surface_mesh<ExactPoint> mesh;
		CGAL::convex_hull_3(pts.begin(), pts.end(), mesh);
		ExactVector sum(0, 0, 0);
		for (auto v : mesh.vertices()) sum = sum + (mesh.point(v) - CGAL::ORIGIN);
		const ExactPoint inside = CGAL::ORIGIN + sum / ExactFT(int(mesh.number_of_vertices()));
		std::vector<ExactPlane> planes;
		for (auto f : mesh.faces()) {
			std::vector<ExactPoint> tri;
			for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) tri.push_back(mesh.point(v));
			ExactPlane p(tri[0], tri[1], tri[2]);
			if (p.oriented_side(inside) == CGAL::ON_POSITIVE_SIDE) p = p.opposite();
			bool duplicate = false;
			for (const ExactPlane& q : planes) duplicate |= (q == p);
			if (!duplicate) planes.push_back(p);
		}
		return planes;
	}
	}

	Vec3 polygonAreaVector(const std::vector<Vec3>& polygon)
	{
		Vec3 sum = Vec3::Zero();
		for (size_t k = 1; k + 1 < polygon.size(); ++k) sum += (polygon[k] - polygon[0]).cross(polygon[k + 1] - polygon[0]);
		return sum / 2;
	}

	Vec3 polygonCentroid(const std::vector<Vec3>& polygon)
	{
		const Vec3 n = polygonAreaVector(polygon);
		double     weight = 0;
		Vec3       moment = Vec3::Zero();
		for (size_t k = 1; k + 1 < polygon.size(); ++k) {
			const Vec3   a = polygon[k] - polygon[0], b = polygon[k + 1] - polygon[0];
			const double w = a.cross(b).dot(n);
			weight += w;
			moment += w * (a + b) / 3;
		}
		return weight > 0 ? Vec3(polygon[0] + moment / weight) : polygon[0];
	}

	void polyhedronVolumeAndCentroid(const std::vector<Vec3>& vertices, const std::vector<std::vector<int>>& faces, double& volume, Vec3& centroid)
	{
		// tetrahedra from a vertex: all terms are small where the body is small, so the sum is accurate
		const Vec3 o         = vertices.at(0);
		double     sixVolume = 0;
		Vec3       moment    = Vec3::Zero();
		for (const auto& f : faces)
			for (size_t k = 1; k + 1 < f.size(); ++k) {
				const Vec3   a = vertices[f[0]] - o, b = vertices[f[k]] - o, c = vertices[f[k + 1]] - o;
				const double d = a.dot(b.cross(c));
				sixVolume += d;
				moment += d * (a + b + c) / 4;
			}
		volume   = sixVolume / 6;
		centroid = sixVolume > 0 ? Vec3(o + moment / sixVolume) : o;
	}

	std::vector<HalfSpace> convexHullHalfSpaces(const std::vector<Vec3>& points)
	{
		std::vector<HalfSpace> result;
		const std::vector<ExactPlane> planes = exactHullPlanes(points);
		for (const ExactPlane& p : planes)
			result.push_back(HalfSpace { Vec3(CGAL::to_double(p.a()), CGAL::to_double(p.b()), CGAL::to_double(p.c())), -CGAL::to_double(p.d()) });
		return result;
	}

	namespace {
	Tessellation tessellateExact(const std::vector<Vec3>& seeds, const std::vector<ExactPlane>& planes, double tinyFaceTolerance)
	{
		if (seeds.empty()) throw std::invalid_argument("at least one seed is needed");
		requireFinite(seeds, "seed");
		if (!(tinyFaceTolerance >= 0 && tinyFaceTolerance < 1))
			throw std::invalid_argument("tinyFaceTolerance = " + std::to_string(tinyFaceTolerance) + " must lie in [0, 1)");
		if (planes.size() < 4) throw std::invalid_argument("a bounded convex region needs at least 4 half-spaces");
		double scale = 0;
		for (const ExactPlane& p : planes) {
			const double a = CGAL::to_double(p.a()), b = CGAL::to_double(p.b()), c = CGAL::to_double(p.c());
			scale = std::max(scale, std::abs(CGAL::to_double(p.d())) / std::sqrt(a * a + b * b + c * c));
		}
		for (const Vec3& s : seeds) scale = std::max(scale, s.cwiseAbs().maxCoeff());

		// The region itself, exactly; a face of the enclosing box left over means it is unbounded.
		const double  L        = 4 * scale + 1;
		constexpr int BOX_TAG  = -2;
		ExactPolytope hull     = ExactPolytope::box(ExactPoint(-L, -L, -L), ExactPoint(L, L, L), BOX_TAG);
		bool          nonEmpty = true;
		for (const ExactPlane& p : planes) nonEmpty = nonEmpty && hull.clip(p, SURFACE_TAG);
		if (!nonEmpty) throw std::invalid_argument("the half-spaces have an empty (or flat) intersection");
		for (const auto& f : hull.faces())
			if (f.tag == BOX_TAG) throw std::invalid_argument("the half-spaces do not bound a finite region");

		for (size_t i = 0; i < seeds.size(); ++i)
			for (const ExactPlane& p : planes)
				if (p.oriented_side(toExact(seeds[i])) == CGAL::ON_POSITIVE_SIDE)
					throw std::invalid_argument("seed " + std::to_string(i) + " lies outside the particle");

		const std::vector<std::vector<int>> neighbours = voronoiNeighbours(seeds);
		Tessellation                        out;
		{
			std::vector<Vec3>             v;
			std::vector<std::vector<int>> f;
			for (const ExactPoint& p : hull.vertices()) v.push_back(toVec3(p));
			for (const auto& face : hull.faces()) f.push_back(face.cycle);
			Vec3 centroid;
			polyhedronVolumeAndCentroid(v, f, out.hullVolume, centroid);
		}
		out.tinyFacesDropped = 0;
		std::vector<ExactPolytope> exactCells(seeds.size());
		for (size_t i = 0; i < seeds.size(); ++i) {
			ExactPolytope    cell = hull;
			const ExactPoint p    = toExact(seeds[i]);
			for (int j : neighbours[i]) {
				const ExactPoint q = toExact(seeds[j]);
				// bisector, oriented so that seed i is on its negative side
				const ExactPlane bisector(CGAL::midpoint(p, q), q - p);
				if (!cell.clip(bisector, j)) throw std::logic_error("a Voronoi cell vanished (seed " + std::to_string(i) + ")");
			}
			exactCells[i] = std::move(cell);
		}

		const double tinyArea = tinyFaceTolerance * std::pow(out.hullVolume / double(seeds.size()), 2. / 3.);
		for (size_t i = 0; i < seeds.size(); ++i) {
			const ExactPolytope& ec = exactCells[i];
			Cell                 c;
			for (const ExactPoint& v : ec.vertices()) c.vertices.push_back(toVec3(v));
			for (const auto& f : ec.faces()) {
				c.faces.push_back(f.cycle);
				c.faceNeighbour.push_back(f.tag >= 0 ? f.tag : -1);
				if (f.tag > int(i)) {
					Interface itf;
					for (int v : f.cycle) itf.polygon.push_back(c.vertices[v]);
					const Vec3 areaVector = polygonAreaVector(itf.polygon);
					itf.cellA    = int(i);
					itf.cellB    = f.tag;
					itf.area     = areaVector.norm();
					itf.normal   = unit(f.plane.orthogonal_vector());
					itf.centroid = polygonCentroid(itf.polygon);
					if (itf.area <= tinyArea) ++out.tinyFacesDropped;
					else out.interfaces.push_back(std::move(itf));
				}
			}
			polyhedronVolumeAndCentroid(c.vertices, c.faces, c.volume, c.centroid);
			out.cells.push_back(std::move(c));
		}
		return out;
	}
	}

	Tessellation tessellateHalfSpaces(const std::vector<Vec3>& seeds, const std::vector<HalfSpace>& region, double tinyFaceTolerance)
	{
		std::vector<ExactPlane> planes;
		for (size_t k = 0; k < region.size(); ++k) {
			const HalfSpace& h = region[k];
			if (!h.normal.allFinite() || !std::isfinite(h.offset) || h.normal.squaredNorm() == 0)
				throw std::invalid_argument("half-space " + std::to_string(k) + " has a zero, NaN or infinite normal or offset");
			planes.emplace_back(h.normal[0], h.normal[1], h.normal[2], -h.offset);
		}
		return tessellateExact(seeds, planes, tinyFaceTolerance);
	}

	Tessellation tessellateConvexHull(const std::vector<Vec3>& seeds, const std::vector<Vec3>& hullPoints, double tinyFaceTolerance)
	{
		return tessellateExact(seeds, exactHullPlanes(hullPoints), tinyFaceTolerance);
	}

} // namespace geometry
} // namespace bcm
