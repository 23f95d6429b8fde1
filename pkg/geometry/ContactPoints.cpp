#include "ContactPoints.hpp"
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <tuple>
#include <stdexcept>

namespace bcm {
namespace geometry {

	Vec3 someTangent(const Vec3& normal)
	{
		const Vec3 n = normal.normalized();
		// the coordinate axis least aligned with n, made orthogonal to it
		int k = 0;
		if (std::abs(n[1]) < std::abs(n[k])) k = 1;
		if (std::abs(n[2]) < std::abs(n[k])) k = 2;
		Vec3 t  = Vec3::Zero();
		t[k]    = 1;
		return (t - n * n.dot(t)).normalized();
	}

	WeightedPoints interfacePoints(const std::vector<Vec3>& polygon, const Vec3& normal, int n)
	{
		if (n < 3) throw std::invalid_argument("an interface needs at least 3 points to resist relative rotation, got " + std::to_string(n));
		if (polygon.size() < 3) throw std::invalid_argument("an interface polygon needs at least 3 vertices");
		const Vec3   c    = polygonCentroid(polygon);
		const double area = polygonAreaVector(polygon).norm();
		const Vec3   e1   = someTangent(normal), e2 = normal.normalized().cross(e1);
		// second moment of area about the centroid, in (e1, e2): sum over the fan triangles from c
		Eigen::Matrix2d J = Eigen::Matrix2d::Zero();
		for (size_t k = 0; k < polygon.size(); ++k) {
			const Vec3            a = polygon[k] - c, b = polygon[(k + 1) % polygon.size()] - c;
			const Eigen::Vector2d p(a.dot(e1), a.dot(e2)), q(b.dot(e1), b.dot(e2));
			const double          t = 0.5 * std::abs(p[0] * q[1] - p[1] * q[0]);
			// ∫ x xᵀ over the triangle (0, p, q) = t/6 (p pᵀ + q qᵀ + (p qᵀ + q pᵀ)/2)
			J += t / 6 * (p * p.transpose() + q * q.transpose() + 0.5 * (p * q.transpose() + q * p.transpose()));
		}
		// equal weights w = s/n on the ellipse c + A u, u at equal angles: Σ w A u uᵀ Aᵀ = (s/2) A Aᵀ = J
		Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(J);
		const Eigen::Vector2d                          ev = eig.eigenvalues().cwiseMax(0);
		const Eigen::Matrix2d                          Q  = eig.eigenvectors();
		const Eigen::Vector2d major = Q.col(1), minor = Q.col(0);
		const double          amaj = std::sqrt(2 * ev[1] / area), amin = std::sqrt(2 * ev[0] / area);
		WeightedPoints        out;
		for (int k = 0; k < n; ++k) {
			const double          th = 2 * M_PI * k / n;
			const Eigen::Vector2d x  = amaj * std::cos(th) * major + amin * std::sin(th) * minor;
			out.points.push_back(c + x[0] * e1 + x[1] * e2);
			out.weights.push_back(area / n);
		}
		return out;
	}

	WeightedPoints vertexPoints(const std::vector<Vec3>& polygon, int maxPoints)
	{
		if (maxPoints < 3) throw std::invalid_argument("a vertex placement needs at least 3 points to resist relative rotation, got " + std::to_string(maxPoints));
		if (polygon.size() < 3) throw std::invalid_argument("an interface polygon needs at least 3 vertices");
		double perimeter = 0;
		for (size_t k = 0; k < polygon.size(); ++k) perimeter += (polygon[(k + 1) % polygon.size()] - polygon[k]).norm();
		// repeated vertices first (a clipped polygon may list a vertex twice), then the corners: the vertices
		// where the boundary turns (a collinear vertex carries none)
		std::vector<Vec3> poly;
		for (const Vec3& x : polygon)
			if (poly.empty() || (x - poly.back()).norm() > 1e-12 * perimeter) poly.push_back(x);
		while (poly.size() > 1 && (poly.back() - poly.front()).norm() <= 1e-12 * perimeter) poly.pop_back();
		const size_t                            n = poly.size();
		std::vector<std::pair<double, size_t>> corners; // (|interior angle - π/2|, index)
		for (size_t k = 0; k < n && n >= 3; ++k) {
			const Vec3 in = poly[k] - poly[(k + n - 1) % n], out = poly[(k + 1) % n] - poly[k];
			if (in.cross(out).norm() <= 1e-9 * in.norm() * out.norm()) continue;
			const double angle = std::acos(std::clamp(-in.dot(out) / (in.norm() * out.norm()), -1., 1.));
			corners.emplace_back(std::abs(angle - M_PI / 2), k);
		}
		if (corners.size() < 3) throw std::invalid_argument("an interface polygon needs at least 3 corners (it is degenerate)");
		if (int(corners.size()) > maxPoints) {
			std::stable_sort(corners.begin(), corners.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
			corners.resize(size_t(maxPoints));
			std::sort(corners.begin(), corners.end(), [](const auto& x, const auto& y) { return x.second < y.second; });
		}
		const double   area = polygonAreaVector(polygon).norm();
		WeightedPoints out;
		for (const auto& c : corners) {
			out.points.push_back(poly[c.second]);
			out.weights.push_back(area / double(corners.size()));
		}
		return out;
	}

	std::vector<int> planeContactVertices(
	        const std::vector<double>& distances, const std::vector<Vec3>& vertices, const Vec3& normal, double alert, int maxPoints, const std::vector<int>& previous)
	{
		std::vector<int> near;
		if (distances.empty()) return near;
		// every vertex that may reach the plane within the alert distance, whatever the deepest one does: a band
		// relative to the deepest vertex would ignore a face swinging down onto the plane around a slightly
		// penetrated vertex until it reached that vertex's depth
		for (size_t i = 0; i < distances.size(); ++i)
			if (distances[i] <= alert) near.push_back(int(i));
		// ties broken by position, not by index: the vertex order of a YADE shape is not reproducible
		std::sort(near.begin(), near.end(), [&](int a, int b) {
			if (distances[a] != distances[b]) return distances[a] < distances[b];
			return std::lexicographical_compare(vertices[a].data(), vertices[a].data() + 3, vertices[b].data(), vertices[b].data() + 3);
		});
		if (maxPoints <= 0 || int(near.size()) <= maxPoints) return near;
		std::vector<int> kept;
		for (int i : previous)
			if (std::find(near.begin(), near.end(), i) != near.end() && int(kept.size()) < maxPoints) kept.push_back(i);
		if (int(kept.size()) == maxPoints) return kept;
		if (kept.empty()) kept.push_back(near[0]);
		// keep the closest, then greedily the vertex farthest (in the plane) from those kept, then the one
		// adding the largest triangle area
		auto inPlane = [&](int i) { return Vec3(vertices[i] - normal * normal.dot(vertices[i])); };
		while (int(kept.size()) < maxPoints) {
			int    best = -1;
			double bestScore = -1;
			for (int i : near) {
				if (std::find(kept.begin(), kept.end(), i) != kept.end()) continue;
				double score;
				if (kept.size() == 1) score = (inPlane(i) - inPlane(kept[0])).norm();
				else {
					score = 0;
					for (size_t a = 0; a + 1 < kept.size(); ++a)
						score = std::max(score, (inPlane(kept[a]) - inPlane(i)).cross(inPlane(kept[a + 1]) - inPlane(i)).norm());
				}
				if (score > bestScore) {
					bestScore = score;
					best      = i;
				}
			}
			if (best < 0) break;
			kept.push_back(best);
		}
		return kept;
	}

	std::vector<int> carryKeys(const std::vector<Vec3>& oldPoints, const std::vector<int>& oldKeys, const std::vector<Vec3>& newPoints, int firstKey)
	{
		const size_t n = newPoints.size(), m = std::min(oldPoints.size(), oldKeys.size());
		double       spacing = std::numeric_limits<double>::infinity();
		for (size_t i = 0; i < n; ++i)
			for (size_t j = i + 1; j < n; ++j) spacing = std::min(spacing, (newPoints[i] - newPoints[j]).norm());
		const double             radius = std::isfinite(spacing) ? 0.5 * spacing : std::numeric_limits<double>::infinity();
		std::vector<std::tuple<double, size_t, size_t>> pairs;
		for (size_t i = 0; i < n; ++i)
			for (size_t j = 0; j < m; ++j) {
				const double d = (newPoints[i] - oldPoints[j]).norm();
				if (d < radius) pairs.emplace_back(d, i, j);
			}
		std::sort(pairs.begin(), pairs.end());
		std::vector<int>  keys(n, -1);
		std::vector<bool> used(m, false);
		for (const auto& [d, i, j] : pairs)
			if (keys[i] < 0 && !used[j]) keys[i] = oldKeys[j], used[j] = true;
		// fresh keys: the smallest ones not carried by any old point (an unmatched old key would hand its
		// impulse to a point elsewhere)
		std::set<int> taken(oldKeys.begin(), oldKeys.begin() + long(m));
		int           next = firstKey;
		for (int& k : keys)
			if (k < 0) {
				while (taken.count(next)) ++next;
				k = next++;
			}
		return keys;
	}

} // namespace geometry
} // namespace bcm
