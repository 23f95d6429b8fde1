#include "CellPairContact.hpp"
#include <algorithm>
#include <cmath>
#include <limits>
#include "common/Processor.hpp"
#ifdef BCM_AVX2_BUILDS
#include <immintrin.h>
#endif

namespace bcm {
namespace geometry {

	double separationAlong(const ConvexShape& A, const ConvexShape& B, const Vec3& n)
	{
		double maxA = -std::numeric_limits<double>::infinity(), minB = std::numeric_limits<double>::infinity();
		for (const Vec3& v : A.vertices) maxA = std::max(maxA, n.dot(v));
		for (const Vec3& v : B.vertices) minB = std::min(minB, n.dot(v));
		return minB - maxA;
	}

	namespace {
		using Vec2 = Eigen::Vector2d;

		// Faces of a triangulated convex shape (ShapeFaces): triangles grouped by (nearly) equal normals, each face's
		// normal computed from its own vertices (angle-sorted fan from its smallest vertex), and its true edges (the
		// triangulation's diagonals, inside a face, are left out).  The result does not depend on how a face
		// happens to be triangulated (YADE's triangulation is not reproducible run to run).
		using Faces = ShapeFaces;

		// The faces' normals and offsets from the shape's present vertices and its face topology: the same operations
		// in the same order whether the topology was found on these vertices or kept from a rotated copy of them.
		Faces facesFrom(const ConvexShape& s, const FaceTopology& t)
		{
			Faces out;
			out.normals.reserve(t.faces.size());
			out.offsets.reserve(t.faces.size());
			for (const FaceTopology::Face& f : t.faces) {
				Vec3 c = Vec3::Zero();
				for (int v : f.ascending) c += s.vertices[size_t(v)];
				c /= double(f.ascending.size());
				const std::vector<int>& ids  = f.fan;
				Vec3                    area = Vec3::Zero();
				for (size_t k = 1; k + 1 < ids.size(); ++k) area += (s.vertices[ids[k]] - s.vertices[ids[0]]).cross(s.vertices[ids[k + 1]] - s.vertices[ids[0]]);
				const auto& tr = s.triangles[size_t(f.firstTriangle)];
				out.normals.push_back(area.norm() > 0 ? Vec3(area.normalized())
				                                      : Vec3((s.vertices[tr[1]] - s.vertices[tr[0]]).cross(s.vertices[tr[2]] - s.vertices[tr[0]]).normalized()));
				out.offsets.push_back(out.normals.back().dot(c));
			}
			out.edges = t.edges;
			return out;
		}
	}

	FaceTopology faceTopologyOf(const ConvexShape& s)
	{
		// This runs for every cell near contact whose kept topology does not apply: sorted vectors instead of sets and maps,
		// and each vertex's angle computed once instead of in every comparison (the same values, the same order).
		FaceTopology                  out;
		std::vector<int>              faceOfTriangle(s.triangles.size(), -1);
		std::vector<Vec3>             rough;
		std::vector<std::vector<int>> members;
		for (size_t t = 0; t < s.triangles.size(); ++t) {
			const auto& tr = s.triangles[t];
			const Vec3  n  = (s.vertices[tr[1]] - s.vertices[tr[0]]).cross(s.vertices[tr[2]] - s.vertices[tr[0]]).normalized();
			int         f  = -1;
			for (size_t k = 0; k < rough.size() && f < 0; ++k)
				if (rough[k].dot(n) > 1 - 1e-10) f = int(k);
			if (f < 0) {
				f = int(rough.size());
				rough.push_back(n);
				members.emplace_back();
				out.faces.emplace_back();
				out.faces.back().firstTriangle = int(t);
			}
			faceOfTriangle[t] = f;
			members[f].insert(members[f].end(), tr.begin(), tr.end());
		}
		std::vector<double> angle(s.vertices.size());
		for (size_t f = 0; f < rough.size(); ++f) {
			std::vector<int>& ids = members[f];
			std::sort(ids.begin(), ids.end()); // ascending: canonical
			ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
			out.faces[f].ascending = ids;
			Vec3 c = Vec3::Zero();
			for (int v : ids) c += s.vertices[v];
			c /= double(ids.size());
			const Vec3 e1 = (s.vertices[ids[0]] - c).normalized(), e2 = rough[f].cross(e1);
			// angles in [0, 2π) measured from the first vertex: a fan from ids[0] then spans the polygon
			for (size_t k = 1; k < ids.size(); ++k) {
				const Vec3   d = s.vertices[ids[k]] - c;
				const double t = std::atan2(d.dot(e2), d.dot(e1));
				angle[ids[k]]  = t < 0 ? t + 2 * M_PI : t;
			}
			std::sort(ids.begin() + 1, ids.end(), [&](int a, int b) { return angle[a] < angle[b]; });
			out.faces[f].fan = std::move(ids);
		}
		// each triangle side with its face; a side between two triangles of one face is a diagonal
		std::vector<std::array<int, 3>> sides;
		sides.reserve(3 * s.triangles.size());
		for (size_t t = 0; t < s.triangles.size(); ++t)
			for (int k = 0; k < 3; ++k) {
				const int a = s.triangles[t][k], b = s.triangles[t][(k + 1) % 3];
				sides.push_back({ std::min(a, b), std::max(a, b), faceOfTriangle[t] });
			}
		std::sort(sides.begin(), sides.end());
		for (size_t i = 0; i < sides.size();) {
			size_t j = i + 1;
			while (j < sides.size() && sides[j][0] == sides[i][0] && sides[j][1] == sides[i][1]) ++j;
			if (j - i != 2 || sides[i][2] != sides[i + 1][2]) out.edges.push_back({ sides[i][0], sides[i][1] });
			i = j;
		}
		return out;
	}

	namespace {
		// The few vertices of a shape farthest along sign·n (sign -1: largest n·x first), in a fixed order.
		std::vector<int> nearestAlong(const ConvexShape& s, const Vec3& n, double sign)
		{
			constexpr size_t  few = 3;
			std::vector<int>  ids(s.vertices.size());
			std::vector<double> key(s.vertices.size());
			for (size_t k = 0; k < ids.size(); ++k) ids[k] = int(k), key[k] = sign * n.dot(s.vertices[k]);
			const size_t m = std::min(few, ids.size());
			std::partial_sort(ids.begin(), ids.begin() + long(m), ids.end(), [&](int a, int b) { return key[size_t(a)] < key[size_t(b)] || (key[size_t(a)] == key[size_t(b)] && a < b); });
			ids.resize(m);
			return ids;
		}

		double cross2(const Vec2& o, const Vec2& a, const Vec2& b) { return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x(); }

		// Convex hull (counter-clockwise, no collinear points) of 2-D points; 1 or 2 points for a vertex or
		// an edge.  Points closer than `tol` count as one; `eps` is the collinearity threshold (area).
		std::vector<Vec2> hull2(std::vector<Vec2> p, double tol, double eps)
		{
			std::sort(p.begin(), p.end(), [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
			std::vector<Vec2> unique;
			for (const Vec2& q : p) {
				bool seen = false;
				for (const Vec2& r : unique) seen |= (q - r).norm() <= tol;
				if (!seen) unique.push_back(q);
			}
			if (unique.size() <= 2) return unique;
			std::vector<Vec2> h(2 * unique.size());
			size_t            k = 0;
			for (size_t i = 0; i < unique.size(); ++i) { // lower hull
				while (k >= 2 && cross2(h[k - 2], h[k - 1], unique[i]) <= eps) --k;
				h[k++] = unique[i];
			}
			for (size_t i = unique.size() - 1, t = k + 1; i-- > 0;) { // upper hull
				while (k >= t && cross2(h[k - 2], h[k - 1], unique[i]) <= eps) --k;
				h[k++] = unique[i];
			}
			h.resize(k - 1);
			return h;
		}

		bool inside(const std::vector<Vec2>& poly, const Vec2& q, double eps)
		{
			for (size_t k = 0; k < poly.size(); ++k)
				if (cross2(poly[k], poly[(k + 1) % poly.size()], q) < -eps) return false;
			return true;
		}

		// Part of segment [a, b] inside the convex polygon (Cyrus–Beck).
		std::vector<Vec2> clipSegment(const Vec2& a, const Vec2& b, const std::vector<Vec2>& poly)
		{
			double t0 = 0, t1 = 1;
			for (size_t k = 0; k < poly.size(); ++k) {
				const Vec2   p = poly[k], q = poly[(k + 1) % poly.size()];
				const double fa = cross2(p, q, a), fb = cross2(p, q, b);
				if (fa < 0 && fb < 0) return {};
				if (fa < 0) t0 = std::max(t0, fa / (fa - fb));
				else if (fb < 0) t1 = std::min(t1, fa / (fa - fb));
			}
			if (t0 > t1) return {};
			return { a + t0 * (b - a), a + t1 * (b - a) };
		}

		std::vector<Vec2> clipPolygon(std::vector<Vec2> subject, const std::vector<Vec2>& clip)
		{
			for (size_t k = 0; k < clip.size() && !subject.empty(); ++k) {
				const Vec2        a = clip[k], b = clip[(k + 1) % clip.size()];
				std::vector<Vec2> out;
				for (size_t i = 0; i < subject.size(); ++i) {
					const Vec2   p = subject[i], q = subject[(i + 1) % subject.size()];
					const double dp = cross2(a, b, p), dq = cross2(a, b, q);
					if (dp >= 0) out.push_back(p);
					if ((dp >= 0) != (dq >= 0)) out.push_back(p + (q - p) * (dp / (dp - dq)));
				}
				subject = std::move(out);
			}
			return subject;
		}

		// Closest points of segments [a0,a1] and [b0,b1] in the plane: their midpoint if they cross.
		Vec2 segmentsMeet(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1)
		{
			const Vec2   d1 = a1 - a0, d2 = b1 - b0, r = a0 - b0;
			const double den = d1.x() * d2.y() - d1.y() * d2.x();
			if (std::abs(den) > 0) {
				const double s = (d2.x() * r.y() - d2.y() * r.x()) / den, t = (d1.x() * r.y() - d1.y() * r.x()) / den;
				if (s >= 0 && s <= 1 && t >= 0 && t <= 1) return a0 + s * d1;
			}
			// no crossing: the endpoint closest to the other segment
			auto project = [](const Vec2& p, const Vec2& s0, const Vec2& s1) {
				const Vec2   d = s1 - s0;
				const double t = d.squaredNorm() > 0 ? std::clamp((p - s0).dot(d) / d.squaredNorm(), 0., 1.) : 0.;
				return Vec2(s0 + t * d);
			};
			Vec2   best = a0;
			double bd   = 1e300;
			for (const Vec2& p : { a0, a1 }) {
				const double d = (project(p, b0, b1) - p).norm();
				if (d < bd) bd = d, best = p;
			}
			for (const Vec2& p : { b0, b1 }) {
				const Vec2   q = project(p, a0, a1);
				const double d = (q - p).norm();
				if (d < bd) bd = d, best = q;
			}
			return best;
		}

	}

	namespace {
		// The order that sorts a shape's vertices lexicographically: every loop below then runs in an order that does not
		// depend on how the shape's lists happen to be ordered (YADE's are not reproducible), so that ties between
		// equivalent axes are broken the same way in every run.
		bool lexicographicallyBefore(const Vec3& a, const Vec3& b) { return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3); }
		std::vector<int> canonicalOrder(const ConvexShape& s)
		{
			std::vector<int> order(s.vertices.size());
			for (size_t i = 0; i < order.size(); ++i) order[i] = int(i);
			std::sort(order.begin(), order.end(), [&](int a, int b) { return lexicographicallyBefore(s.vertices[a], s.vertices[b]); });
			return order;
		}
		// the triangles renumbered by `order`, each from its smallest vertex, sorted
		std::vector<std::array<int, 3>> canonicalTriangles(const ConvexShape& s, const std::vector<int>& order)
		{
			std::vector<int> rank(order.size());
			for (size_t k = 0; k < order.size(); ++k) rank[order[k]] = int(k);
			std::vector<std::array<int, 3>> out;
			out.reserve(s.triangles.size());
			for (const auto& t : s.triangles) {
				std::array<int, 3> r { rank[t[0]], rank[t[1]], rank[t[2]] };
				std::rotate(r.begin(), std::min_element(r.begin(), r.end()), r.end());
				out.push_back(r);
			}
			std::sort(out.begin(), out.end());
			return out;
		}
		// whether `order` still sorts the vertices strictly (then it is the order canonicalOrder would find)
		bool stillSorts(const ConvexShape& s, const std::vector<int>& order)
		{
			if (order.size() != s.vertices.size()) return false;
			for (size_t k = 1; k < order.size(); ++k)
				if (!lexicographicallyBefore(s.vertices[size_t(order[k - 1])], s.vertices[size_t(order[k])])) return false;
			return true;
		}
	}

	namespace {
		// Height t along n of a convex cell's surface above or below the in-plane point q3 (t n + q3 on the
		// surface): the upper surface is the lowest of the planes of the faces facing +n, the lower one the
		// highest of those facing -n (the cell is the intersection of its faces' half-spaces).
		double surfaceHeight(const Faces& f, const Vec3& n, const Vec3& q3, bool upper)
		{
			double h = upper ? 1e300 : -1e300;
			for (size_t k = 0; k < f.normals.size(); ++k) {
				const double c = f.normals[k].dot(n);
				if (upper ? c <= 1e-9 : c >= -1e-9) continue;
				const double t = (f.offsets[k] - f.normals[k].dot(q3)) / c;
				h              = upper ? std::min(h, t) : std::max(h, t);
			}
			return h;
		}
	}

	PreparedShape::PreparedShape(const ConvexShape& s, std::shared_ptr<const FaceTopology> known)
	{
		const bool holds = known && known->given == s.triangles && stillSorts(s, known->order);
		if (holds) {
			order         = known->order;
			topologyCache = std::move(known);
			shape.triangles = topologyCache->triangles;
		} else {
			order           = canonicalOrder(s);
			given           = s.triangles;
			shape.triangles = canonicalTriangles(s, order);
		}
		shape.vertices.reserve(order.size());
		for (int k : order) shape.vertices.push_back(s.vertices[size_t(k)]);
		centroid = Vec3::Zero();
		for (const Vec3& v : shape.vertices) centroid += v;
		centroid /= double(shape.vertices.size());
		radius = 0;
		for (const Vec3& v : shape.vertices) radius = std::max(radius, (v - centroid).norm());
	}

	std::shared_ptr<const FaceTopology> PreparedShape::topology() const
	{
		if (!topologyCache) {
			auto t       = std::make_shared<FaceTopology>(faceTopologyOf(shape));
			t->order     = order;
			t->given     = given;
			t->triangles = shape.triangles;
			topologyCache = std::move(t);
		}
		return topologyCache;
	}

	const ShapeFaces& PreparedShape::faces() const
	{
		if (!facesKnown) {
			facesCache = facesFrom(shape, *topology());
			facesKnown = true;
		}
		return facesCache;
	}

	namespace {
		// cellPairContact's first bound on an edge pair's axis n = e_a × e_b, evaluated four edge pairs at a time.
		struct EdgeBoundInput {
			std::vector<double> edgeB[3]; // B's edge vectors by component, padded to a multiple of four
			size_t              count = 0;
			Vec3                nearA[3], nearB[3];
			size_t              nearACount = 0, nearBCount = 0;
			Vec3                d;
			double              slack = 0, smallest = 0;
		};
#ifdef BCM_AVX2_BUILDS
		// keep[j] = 0 where evaluate() would return at its first bound with this best separation (Eigen's order of
		// operations: a cross product's components as written, a sum of three as e0 + (e1 + e2)); 1 elsewhere
		__attribute__((target("avx2"))) void firstEdgeBoundAvx2(const EdgeBoundInput& in, const Vec3& ea, double bestSep, char* keep)
		{
			const __m256d signBit = _mm256_set1_pd(-0.), slack = _mm256_set1_pd(in.slack), smallest = _mm256_set1_pd(in.smallest);
			const __m256d root3 = _mm256_set1_pd(std::sqrt(3.)), best = _mm256_set1_pd(bestSep), zero = _mm256_setzero_pd();
			const __m256d a0 = _mm256_set1_pd(ea[0]), a1 = _mm256_set1_pd(ea[1]), a2 = _mm256_set1_pd(ea[2]);
			const __m256d d0 = _mm256_set1_pd(in.d[0]), d1 = _mm256_set1_pd(in.d[1]), d2 = _mm256_set1_pd(in.d[2]);
			const size_t  whole = in.count / 4 * 4;
			for (size_t j = 0; j < whole; j += 4) {
				const __m256d b0 = _mm256_loadu_pd(&in.edgeB[0][j]), b1 = _mm256_loadu_pd(&in.edgeB[1][j]), b2 = _mm256_loadu_pd(&in.edgeB[2][j]);
				const __m256d n0 = _mm256_sub_pd(_mm256_mul_pd(a1, b2), _mm256_mul_pd(a2, b1));
				const __m256d n1 = _mm256_sub_pd(_mm256_mul_pd(a2, b0), _mm256_mul_pd(a0, b2));
				const __m256d n2 = _mm256_sub_pd(_mm256_mul_pd(a0, b1), _mm256_mul_pd(a1, b0));
				const __m256d l1 = _mm256_add_pd(_mm256_andnot_pd(signBit, n0), _mm256_add_pd(_mm256_andnot_pd(signBit, n1), _mm256_andnot_pd(signBit, n2)));
				const __m256d towards = _mm256_add_pd(_mm256_mul_pd(n0, d0), _mm256_add_pd(_mm256_mul_pd(n1, d1), _mm256_mul_pd(n2, d2)));
				const __m256d bounded = _mm256_and_pd(_mm256_cmp_pd(_mm256_andnot_pd(signBit, towards), _mm256_mul_pd(slack, l1), _CMP_GT_OQ),
				                                      _mm256_cmp_pd(l1, smallest, _CMP_GT_OQ));
				// towards B: the axis flipped where n·d < 0 (an exact negation)
				const __m256d flip = _mm256_and_pd(_mm256_cmp_pd(towards, zero, _CMP_LT_OQ), signBit);
				const __m256d m0 = _mm256_xor_pd(n0, flip), m1 = _mm256_xor_pd(n1, flip), m2 = _mm256_xor_pd(n2, flip);
				__m256d       maxA = _mm256_set1_pd(-std::numeric_limits<double>::infinity()), minB = _mm256_set1_pd(std::numeric_limits<double>::infinity());
				for (size_t k = 0; k < in.nearACount; ++k) {
					const Vec3&   v = in.nearA[k];
					const __m256d x = _mm256_add_pd(_mm256_mul_pd(m0, _mm256_set1_pd(v[0])),
					                                _mm256_add_pd(_mm256_mul_pd(m1, _mm256_set1_pd(v[1])), _mm256_mul_pd(m2, _mm256_set1_pd(v[2]))));
					maxA = _mm256_max_pd(x, maxA);
				}
				for (size_t k = 0; k < in.nearBCount; ++k) {
					const Vec3&   v = in.nearB[k];
					const __m256d x = _mm256_add_pd(_mm256_mul_pd(m0, _mm256_set1_pd(v[0])),
					                                _mm256_add_pd(_mm256_mul_pd(m1, _mm256_set1_pd(v[1])), _mm256_mul_pd(m2, _mm256_set1_pd(v[2]))));
					minB = _mm256_min_pd(x, minB);
				}
				const __m256d factor    = bestSep >= 0 ? _mm256_div_pd(l1, root3) : l1;
				const __m256d threshold = _mm256_sub_pd(_mm256_mul_pd(best, factor), _mm256_mul_pd(slack, l1));
				const __m256d skip      = _mm256_and_pd(bounded, _mm256_cmp_pd(_mm256_sub_pd(minB, maxA), threshold, _CMP_LT_OQ));
				const int     mask      = _mm256_movemask_pd(skip);
				for (int k = 0; k < 4; ++k) keep[j + size_t(k)] = char(!((mask >> k) & 1));
			}
			for (size_t j = whole; j < in.count; ++j) keep[j] = 1;
		}
#else
		void firstEdgeBoundAvx2(const EdgeBoundInput&, const Vec3&, double, char*) {}
#endif
	}

	PairContact cellPairContact(const ConvexShape& shapeA, const ConvexShape& shapeB, double alert, const Vec3* hint, bool pruneEdgePairs)
	{
		return cellPairContact(PreparedShape(shapeA), PreparedShape(shapeB), alert, hint, pruneEdgePairs);
	}

	PairContact cellPairContact(const PreparedShape& preparedA, const PreparedShape& preparedB, double alert, const Vec3* hint, bool pruneEdgePairs)
	{
		const ConvexShape &A = preparedA.shape, &B = preparedB.shape;
		PairContact        out;
		const Vec3         ca = preparedA.centroid, cb = preparedB.centroid;
		const double       size = std::max(preparedA.radius, preparedB.radius);

		Vec3   best    = (cb - ca).normalized();
		double bestSep = separationAlong(A, B, best);
		auto   tryAxis = [&](Vec3 n) {
			const double len = n.norm();
			if (!(len > 1e-12 * size * size)) return;
			n /= len;
			if (n.dot(cb - ca) < 0) n = -n;
			const double s = separationAlong(A, B, n);
			if (s > bestSep) bestSep = s, best = n;
		};
		if (hint) {
			tryAxis(*hint);
			if (bestSep > alert) { // the old plane still separates them by more than the alert distance
				out.normal     = best;
				out.separation = bestSep;
				return out;
			}
		}
		const Faces &fA = preparedA.faces(), &fB = preparedB.faces();
		for (const Faces* f : { &fA, &fB })
			for (const Vec3& n : f->normals) tryAxis(n);
		if (bestSep <= alert) {
			// The edge pairs' axes (~1,500 per pair of cells, the bulk of a contact's detection) are evaluated in full only
			// where the separation along them of a few vertices could beat the best axis so far: those of each cell
			// nearest the other along that axis.  Any subset of the vertices bounds the separation from above (min over B
			// only grows, max over A only shrinks, and so do their rounded values, computed as separationAlong's), so
			// no axis the exhaustive search would have taken is skipped: the same contact, bit for bit.
			// Before that, the same bound on the unnormalised axis m, without its square root and division: skipped only
			// where it clears the best by far more than the rounding of either form (|m|₁/√3 <= |m| <= |m|₁).
			const std::vector<int> nearA = nearestAlong(A, best, -1), nearB = nearestAlong(B, best, +1);
			auto                   nearGap = [&](const Vec3& n) { // min over nearB minus max over nearA of n·x
				double maxA = -std::numeric_limits<double>::infinity(), minB = std::numeric_limits<double>::infinity();
				for (int k : nearA) maxA = std::max(maxA, n.dot(A.vertices[size_t(k)]));
				for (int k : nearB) minB = std::min(minB, n.dot(B.vertices[size_t(k)]));
				return minB - maxA;
			};
			const Vec3 d = cb - ca;
			double                 scale = size;
			for (const ConvexShape* c : { &A, &B })
				for (const Vec3& v : c->vertices) scale = std::max(scale, v.cwiseAbs().maxCoeff());
			const double slack = 1e-9 * scale;
			auto         evaluate = [&](const std::pair<int, int>& a, const std::pair<int, int>& b) {
                                Vec3 n = (A.vertices[a.second] - A.vertices[a.first]).cross(B.vertices[b.second] - B.vertices[b.first]);
                                if (pruneEdgePairs) {
                                        const double l1 = n.cwiseAbs().sum(), towards = n.dot(d);
                                        if (std::abs(towards) > slack * l1 && l1 > 2e-12 * size * size) {
                                                // towards B: −n·x is −(n·x) exactly, so the flip changes no rounding
                                                if (nearGap(towards < 0 ? Vec3(-n) : n) < bestSep * (bestSep >= 0 ? l1 / std::sqrt(3.) : l1) - slack * l1) return;
                                        }
                                }
                                const double len = n.norm();
                                if (!(len > 1e-12 * size * size)) return;
                                n /= len;
                                if (n.dot(d) < 0) n = -n;
                                if (pruneEdgePairs && nearGap(n) <= bestSep) return;
                                const double sep = separationAlong(A, B, n);
                                if (sep > bestSep) bestSep = sep, best = n;
			};
			if (pruneEdgePairs && processorHasAvx2()) {
				// The first bound of A's edge against B's, four at a time, with the best separation at the row's start: a pair
				// it skips, evaluate() would skip too (the same operations, and the best only grows along the row); the others
				// go through evaluate() in their order, as before.
				EdgeBoundInput in;
				in.count = fB.edges.size();
				for (int c = 0; c < 3; ++c) in.edgeB[c].resize(in.count + 3, 0.);
				for (size_t j = 0; j < in.count; ++j)
					for (int c = 0; c < 3; ++c) in.edgeB[c][j] = B.vertices[size_t(fB.edges[j].second)][c] - B.vertices[size_t(fB.edges[j].first)][c];
				for (size_t k = 0; k < nearA.size(); ++k) in.nearA[k] = A.vertices[size_t(nearA[k])];
				for (size_t k = 0; k < nearB.size(); ++k) in.nearB[k] = B.vertices[size_t(nearB[k])];
				in.nearACount = nearA.size();
				in.nearBCount = nearB.size();
				in.d          = d;
				in.slack      = slack;
				in.smallest   = 2e-12 * size * size;
				std::vector<char> keep(in.count + 3);
				for (const auto& a : fA.edges) {
					const Vec3 ea = A.vertices[a.second] - A.vertices[a.first];
					firstEdgeBoundAvx2(in, ea, bestSep, keep.data());
					for (size_t j = 0; j < in.count; ++j)
						if (keep[j]) evaluate(a, fB.edges[j]);
				}
			} else
				for (const auto& a : fA.edges)
					for (const auto& b : fB.edges) evaluate(a, b);
		}
		out.normal     = best;
		out.separation = bestSep;
		if (bestSep > alert) return out;

		// support features within the alert distance of each cell's support plane, in the plane's frame
		const Vec3 n = best;
		Vec3       u = (std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY());
		u            = (u - n * n.dot(u)).normalized();
		const Vec3 w = n.cross(u);
		double     maxA = -1e300, minB = 1e300;
		for (const Vec3& v : A.vertices) maxA = std::max(maxA, n.dot(v));
		for (const Vec3& v : B.vertices) minB = std::min(minB, n.dot(v));
		// A vertex belongs to a support feature if it is within the alert distance of the other cell's support
		// plane, or beyond it: when the cells overlap (after an impact step) every overlapping vertex must stay a
		// point, not only those level with the deepest one, or the contact flickers between features.
		const double band = std::max(alert, 1e-9 * size);
		const double topA = std::min(maxA, minB), bottomB = std::max(minB, maxA);
		std::vector<Vec2> pa, pb;
		for (const Vec3& v : A.vertices)
			if (n.dot(v) >= topA - band) {
				pa.emplace_back(u.dot(v), w.dot(v));
			}
		for (const Vec3& v : B.vertices)
			if (n.dot(v) <= bottomB + band) {
				pb.emplace_back(u.dot(v), w.dot(v));
			}
		const double eps = 1e-12 * size * size;
		const std::vector<Vec2> ha = hull2(pa, 1e-9 * size, eps), hb = hull2(pb, 1e-9 * size, eps);
		std::vector<Vec2>       q;
		if (ha.size() >= 3 && hb.size() >= 3) q = clipPolygon(ha, hb);
		else if (ha.size() == 1 || hb.size() == 1) { // vertex against anything: the vertex
			const Vec2 p = ha.size() == 1 ? ha[0] : hb[0];
			const auto& other = ha.size() == 1 ? hb : ha;
			if (other.size() < 3 || inside(other, p, eps)) q.push_back(p);
		} else if (ha.size() == 2 && hb.size() == 2) q.push_back(segmentsMeet(ha[0], ha[1], hb[0], hb[1]));
		else q = ha.size() == 2 ? clipSegment(ha[0], ha[1], hb) : clipSegment(hb[0], hb[1], ha);
		for (const Vec2& p : q) {
			// the points on the cells' actual surfaces above and below p (exact for convex cells), not on
			// an approximating plane through the support vertices
			const Vec3 base = p.x() * u + p.y() * w;
			out.pointsA.push_back(base + surfaceHeight(fA, n, base, true) * n);
			out.pointsB.push_back(base + surfaceHeight(fB, n, base, false) * n);
		}
		out.touching = !q.empty();
		return out;
	}

} // namespace geometry
} // namespace bcm
