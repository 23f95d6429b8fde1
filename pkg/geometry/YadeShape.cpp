#include "YadeShape.hpp"
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/convex_hull_3.h>
#include <array>
#include <cmath>
#include <set>
#include <stdexcept>

namespace bcm {
namespace geometry {

	namespace {
		using K          = CGAL::Exact_predicates_inexact_constructions_kernel;
		using Polyhedron = CGAL::Polyhedron_3<K>;

		// YADE's measure (Polyhedra_support.cpp, PlaneDifference): squared distance of normalised (a, b, c, d).
		double planeDifference(const K::Plane_3& p, const K::Plane_3& q)
		{
			const double lp = std::sqrt(p.a() * p.a() + p.b() * p.b() + p.c() * p.c() + p.d() * p.d());
			const double lq = std::sqrt(q.a() * q.a() + q.b() * q.b() + q.c() * q.c() + q.d() * q.d());
			return std::pow(p.a() / lp - q.a() / lq, 2) + std::pow(p.b() / lp - q.b() / lq, 2) + std::pow(p.c() / lp - q.c() / lq, 2)
			        + std::pow(p.d() / lp - q.d() / lq, 2);
		}

		K::Plane_3 facetPlane(Polyhedron::Facet_const_handle f)
		{
			auto h = f->halfedge();
			return K::Plane_3(h->vertex()->point(), h->next()->vertex()->point(), h->next()->next()->vertex()->point());
		}
	}

	namespace {
	std::vector<Vec3> hullAndSimplify(const std::vector<Vec3>& points)
	{
		constexpr double limit = 1e-9; // YADE's Simplify(P, 1E-9) in Polyhedra::Initialize
		std::vector<K::Point_3> pts;
		for (const Vec3& p : points) pts.emplace_back(p[0], p[1], p[2]);
		Polyhedron P;
		CGAL::convex_hull_3(pts.begin(), pts.end(), P);
		if (P.size_of_facets() < 4) throw std::invalid_argument("the cell's vertices span no volume");
		// Same elimination loop as YADE's: merge across an edge whose two facet planes nearly coincide.
		bool eliminated = true;
		while (eliminated) {
			eliminated = false;
			for (auto e = P.edges_begin(); e != P.edges_end(); ++e) {
				if (planeDifference(facetPlane(e->facet()), facetPlane(e->opposite()->facet())) >= limit) continue;
				if (e->vertex()->vertex_degree() < 3) P.erase_center_vertex(e);
				else if (e->opposite()->vertex()->vertex_degree() < 3) P.erase_center_vertex(e->opposite());
				else P.join_facet(e);
				eliminated = true;
				break;
			}
		}
		std::set<std::array<double, 3>> kept;
		for (auto v = P.vertices_begin(); v != P.vertices_end(); ++v) kept.insert({ v->point().x(), v->point().y(), v->point().z() });
		std::vector<Vec3> out;
		for (const Vec3& p : points)
			if (kept.erase({ p[0], p[1], p[2] })) out.push_back(p);
		return out;
	}
	}

	std::vector<Vec3> yadeStableVertices(const std::vector<Vec3>& points)
	{
		std::vector<Vec3> current = points;
		for (int pass = 0; pass < 10; ++pass) { // fewer vertices change the hull's planes: repeat until stable
			std::vector<Vec3> next = hullAndSimplify(current);
			if (next.size() == current.size()) return next;
			current = std::move(next);
		}
		throw std::invalid_argument("the cell's vertex list does not settle under YADE's facet simplification");
	}

} // namespace geometry
} // namespace bcm
