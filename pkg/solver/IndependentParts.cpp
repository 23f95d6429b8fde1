#include "IndependentParts.hpp"
#include "common/DisjointSets.hpp"
#include <algorithm>
#include <exception>
#include <numeric>

namespace bcm {
namespace solver {

	namespace {
		// what a part's solve reads of a body and of a point (a cohesive point's factorised block and a contact's
		// inverse follow from W; their lazily made eigen-decompositions do not change a result)
		bool sameBody(const BodyDofs& x, const BodyDofs& y)
		{
			return x.v == y.v && x.w == y.w && x.invMass == y.invMass && x.invInertia == y.invInertia && x.fixed == y.fixed;
		}
		bool samePoint(const Point& x, const Point& y)
		{
			return x.a == y.a && x.b == y.b && x.law == y.law && x.ra == y.ra && x.rb == y.rb && x.frame == y.frame && x.W == y.W && x.shift == y.shift
			       && x.r == y.r && x.uRef == y.uRef && x.mu == y.mu && x.tensionCap == y.tensionCap && x.shearCap == y.shearCap
			       && x.hints.schur == y.hints.schur && x.hints.tangential == y.hints.tangential && x.hints.tensionBound == y.hints.tensionBound;
		}
		bool sameProblem(const SolvedParts::Entry& e, const std::vector<BodyDofs>& bodies, const std::vector<Point>& points, const std::vector<size_t>& order)
		{
			return e.bodiesIn.size() == bodies.size() && e.pointsIn.size() == points.size() && e.order == order
			       && std::equal(bodies.begin(), bodies.end(), e.bodiesIn.begin(), sameBody) && std::equal(points.begin(), points.end(), e.pointsIn.begin(), samePoint);
		}
	}

	std::vector<Part> independentParts(const std::vector<Point>& points, const std::vector<BodyDofs>& bodies)
	{
		DisjointSets sets(bodies.size());
		for (const Point& p : points)
			if (!bodies[size_t(p.a)].fixed && !bodies[size_t(p.b)].fixed) sets.unite(p.a, p.b);
		std::vector<int>  partOf(bodies.size(), -1); // by a moving body's representative
		std::vector<Part> parts;
		for (size_t k = 0; k < points.size(); ++k) {
			const Point& p     = points[k];
			const int    joint = !bodies[size_t(p.a)].fixed ? p.a : p.b; // a point acts on at least one moving body
			int&         part  = partOf[size_t(sets.find(joint))];
			if (part < 0) {
				part = int(parts.size());
				parts.emplace_back();
			}
			parts[size_t(part)].points.push_back(k);
			parts[size_t(part)].bodies.push_back(size_t(p.a));
			parts[size_t(part)].bodies.push_back(size_t(p.b));
		}
		for (Part& part : parts) {
			std::sort(part.bodies.begin(), part.bodies.end());
			part.bodies.erase(std::unique(part.bodies.begin(), part.bodies.end()), part.bodies.end());
		}
		return parts;
	}

	Report solveByParts(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const Settings& settings, const ProblemSolver& solvePart, SolvedParts* kept)
	{
		if (settings.domains > 1 || points.empty()) return solvePart(bodies, points, settings);
		const std::vector<Part> parts = independentParts(points, bodies);
		if (parts.size() == 1) return solvePart(bodies, points, settings);
		const size_t     n = parts.size();
		std::vector<int> localBody(bodies.size(), -1), localPoint(points.size(), -1), partOfPoint(points.size(), -1);
		for (size_t j = 0; j < n; ++j)
			for (size_t i = 0; i < parts[j].points.size(); ++i) {
				localPoint[parts[j].points[i]]  = int(i);
				partOfPoint[parts[j].points[i]] = int(j);
			}
		// each part as a problem of its own: its bodies in ascending order, its points in their stored order with their
		// bodies' indices into its own, the whole problem's base order restricted to it
		std::vector<std::vector<BodyDofs>> partBodies(n);
		std::vector<std::vector<Point>>    partPoints(n);
		std::vector<Settings>              partSettings(n, settings);
		for (size_t j = 0; j < n; ++j) {
			partSettings[j].baseOrder.clear();
			for (size_t i = 0; i < parts[j].bodies.size(); ++i) {
				localBody[parts[j].bodies[i]] = int(i);
				partBodies[j].push_back(bodies[parts[j].bodies[i]]);
			}
			partPoints[j].reserve(parts[j].points.size());
			for (size_t k : parts[j].points) {
				Point& p = partPoints[j].emplace_back(points[k]);
				p.a      = localBody[size_t(p.a)];
				p.b      = localBody[size_t(p.b)];
			}
		}
		if (settings.baseOrder.size() == points.size())
			for (size_t k : settings.baseOrder) partSettings[size_t(partOfPoint[k])].baseOrder.push_back(size_t(localPoint[k]));
		// side by side on up to settings.threads threads, the largest parts first; each part's solve reads and writes its
		// own copies only, so the results do not depend on the threads
		std::vector<size_t> bySize(n);
		std::iota(bySize.begin(), bySize.end(), 0);
		std::stable_sort(bySize.begin(), bySize.end(), [&](size_t x, size_t y) { return parts[x].points.size() > parts[y].points.size(); });
		std::vector<Report> reports(n);
		std::vector<char>   reused(n, 0);
		size_t              firstNew = 0;
		if (kept) {
			for (size_t j = 0; j < n; ++j)
				for (const SolvedParts::Entry& e : kept->entries)
					if (sameProblem(e, partBodies[j], partPoints[j], partSettings[j].baseOrder)) {
						partBodies[j]  = e.bodiesOut;
						partPoints[j]  = e.pointsOut;
						reports[j]     = e.report;
						reports[j].sweeps = 0;
						reports[j].updates = 0;
						reused[j]      = 1;
						++kept->reused;
						break;
					}
			firstNew = kept->entries.size();
			for (size_t j = 0; j < n; ++j)
				if (!reused[j]) kept->entries.push_back({ partBodies[j], {}, partPoints[j], {}, partSettings[j].baseOrder, {} });
		}
		std::vector<std::exception_ptr> failures(n);
		const int                       threads = int(std::min<size_t>(size_t(std::max(1, settings.threads)), n));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1)
		for (long q = 0; q < long(n); ++q) {
			const size_t j = bySize[size_t(q)];
			if (reused[j]) continue;
			try {
				reports[j] = solvePart(partBodies[j], partPoints[j], partSettings[j]);
			} catch (...) {
				failures[j] = std::current_exception();
			}
		}
		for (const auto& failure : failures)
			if (failure) std::rethrow_exception(failure);
		if (kept)
			for (size_t j = 0, e = firstNew; j < n; ++j)
				if (!reused[j]) {
					SolvedParts::Entry& entry = kept->entries[e++];
					entry.bodiesOut           = partBodies[j];
					entry.pointsOut           = partPoints[j];
					entry.report              = reports[j];
				}
		Report merged;
		merged.parts  = int(n);
		merged.sweeps = -1;
		for (size_t j = 0; j < n; ++j) {
			const Part& part = parts[j];
			for (size_t i = 0; i < part.bodies.size(); ++i)
				if (!partBodies[j][i].fixed) bodies[part.bodies[i]] = partBodies[j][i];
			for (size_t i = 0; i < part.points.size(); ++i) {
				Point&    p = points[part.points[i]];
				const int a = p.a, b = p.b;
				p           = partPoints[j][i];
				p.a         = a;
				p.b         = b;
			}
			Report& r = reports[j];
			addCounts(merged, r);
			if (r.sweeps > merged.sweeps) {
				merged.sweeps     = r.sweeps;
				merged.history    = std::move(r.history);
				merged.lawHistory = std::move(r.lawHistory);
			}
		}
		return merged;
	}

} // namespace solver
} // namespace bcm
