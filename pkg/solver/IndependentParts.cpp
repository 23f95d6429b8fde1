#include "IndependentParts.hpp"
#include "common/DisjointSets.hpp"
#include <algorithm>

namespace bcm {
namespace solver {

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

	Report solveByParts(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const Settings& settings, const ProblemSolver& solvePart)
	{
		if (settings.domains > 1 || points.empty()) return solvePart(bodies, points, settings);
		const std::vector<Part> parts = independentParts(points, bodies);
		if (parts.size() == 1) return solvePart(bodies, points, settings);
		const bool          ordered = settings.baseOrder.size() == points.size();
		std::vector<int>    localBody(bodies.size(), -1), localPoint(points.size(), -1), partOfPoint(points.size(), -1);
		for (size_t j = 0; j < parts.size(); ++j)
			for (size_t i = 0; i < parts[j].points.size(); ++i) {
				localPoint[parts[j].points[i]]  = int(i);
				partOfPoint[parts[j].points[i]] = int(j);
			}
		// each part's base order: the whole problem's, restricted to it
		std::vector<std::vector<size_t>> orders(parts.size());
		if (ordered)
			for (size_t k : settings.baseOrder) orders[size_t(partOfPoint[k])].push_back(size_t(localPoint[k]));
		Report merged;
		merged.parts = int(parts.size());
		merged.sweeps = -1;
		std::vector<BodyDofs> partBodies;
		std::vector<Point>    partPoints;
		Settings              partSettings = settings;
		for (size_t j = 0; j < parts.size(); ++j) {
			const Part& part = parts[j];
			partBodies.clear();
			for (size_t i = 0; i < part.bodies.size(); ++i) {
				localBody[part.bodies[i]] = int(i);
				partBodies.push_back(bodies[part.bodies[i]]);
			}
			partPoints.clear();
			for (size_t k : part.points) {
				Point& p = partPoints.emplace_back(points[k]);
				p.a      = localBody[size_t(p.a)];
				p.b      = localBody[size_t(p.b)];
			}
			partSettings.baseOrder = std::move(orders[j]);
			Report r               = solvePart(partBodies, partPoints, partSettings);
			for (size_t i = 0; i < part.bodies.size(); ++i)
				if (!partBodies[i].fixed) bodies[part.bodies[i]] = partBodies[i];
			for (size_t i = 0; i < part.points.size(); ++i) {
				Point& p = points[part.points[i]];
				const int a = p.a, b = p.b;
				p           = partPoints[i];
				p.a         = a;
				p.b         = b;
			}
			merged.converged = merged.converged && r.converged;
			merged.residual  = std::max(merged.residual, r.residual);
			merged.updates += r.updates;
			merged.outer += r.outer;
			merged.factorizations += r.factorizations;
			merged.linearIterations += r.linearIterations;
			merged.joiningPoints += r.joiningPoints;
			merged.andersonRestarts += r.andersonRestarts;
			merged.pairedPoints += r.pairedPoints;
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
