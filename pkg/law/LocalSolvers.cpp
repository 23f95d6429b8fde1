#include "LocalSolvers.hpp"
#include <algorithm>
#include <cmath>

namespace bcm {
namespace law {

	DiskOperator::DiskOperator(const Mat2& A)
	    : inverse(A.inverse())
	    , vectors(A)
	{
	}

	void DiskOperator::decompose() const
	{
		Eigen::SelfAdjointEigenSolver<Mat2> eig;
		eig.computeDirect(vectors);
		values     = eig.eigenvalues();
		vectors    = eig.eigenvectors();
		decomposed = true;
	}

	CohesiveOperator::CohesiveOperator(const Mat3& W)
	    : Wnn(W(0, 0))
	    , Wtn(W.block<2, 1>(1, 0))
	    , schur(Mat2(W.block<2, 2>(1, 1) - W.block<2, 1>(1, 0) * W.block<1, 2>(0, 1) / W(0, 0)))
	    , tangential(Mat2(W.block<2, 2>(1, 1)))
	{
	}

	Vec2 minimizeInDisk(const DiskOperator& S, const Vec2& d, double radius, double* hint)
	{
		if (!(radius > 0)) return Vec2::Zero();
		const Vec2 inside = -(S.inverse * d);
		if (inside.squaredNorm() <= radius * radius) {
			if (hint) *hint = 0;
			return inside;
		}
		// S = Q diag(s) Qᵀ; |x(λ)|² = Σ e_i² / (s_i + λ)², e = Qᵀ d
		if (!S.decomposed) S.decompose();
		const Vec2& s = S.values;
		const Vec2  e = S.vectors.transpose() * d;
		// Halley on the concave, increasing φ(λ) = 1/|x(λ)| - 1/radius (φ(0) < 0 here).  |x(λ)| >= |d|/(s_max + λ): the
		// root is above |d|/radius - s_max, the start without a hint.  A step can land below that bound, or below 0:
		// it is clamped there (the bound costs a square root and a division, so from a hint it is computed only then).
		const double inverseRadius = 1 / radius, largest = s.maxCoeff(), smallest = s.minCoeff();
		const bool   fromHint      = hint && *hint > 0;
		double       lower         = fromHint ? -1 : std::max(0., d.norm() * inverseRadius - largest);
		double       lambda        = fromHint ? *hint : lower;
		// With p_i = s_i + λ, A = e₀²p₁², B = e₁²p₀²: |x| = N/D, N² = A + B, D = p₀p₁, φ = D/N - 1/radius, and
		//   Newton's step  δ = φ/φ'  = N²(D - N/radius) / T,   T = A p₁ + B p₀ (> 0),
		//   φ''/φ' = -3AB(s₁ - s₀)² / (D N² T),
		// so that Halley's step δ/(1 - δφ''/2φ') = N²(D - N/radius) D T / (D T² + 1.5 (D - N/radius) AB (s₁ - s₀)²): one square
		// root and one division per iteration, as Newton's (this loop is the sweeps' hot spot), and cubic convergence,
		// which from the last sweep's multiplier most often needs a single step (Newton needed two: docs/benchmarks.md).
		const double anisotropy = 1.5 * (s[1] - s[0]) * (s[1] - s[0]);
		for (int it = 0; it < 100; ++it) {
			const double p0 = s[0] + lambda, p1 = s[1] + lambda;
			const double u = e[0] * p1, v = e[1] * p0;
			const double A = u * u, B = v * v, N2 = A + B, D = p0 * p1, T = A * p1 + B * p0;
			const double gap  = D - std::sqrt(N2) * inverseRadius;
			// far below the root Halley's denominator can fall towards 0 (gap < 0): Newton's step there
			const double halleyDenominator = D * T * T + gap * A * B * anisotropy;
			const bool   halley            = halleyDenominator > 0.5 * D * T * T;
			const double step              = N2 * gap * (halley ? D * T : 1.) / (halley ? halleyDenominator : T);
			if (lower < 0 && lambda - step < 0) lower = std::max(0., d.norm() * inverseRadius - largest);
			lambda = std::max(lower, lambda - step);
			// Cubic convergence: after a step of δ the error is ~δ³/p_min² (φ's derivatives scale with 1/p_min, p_min =
			// s_min + λ): a step below 1e-4 p_min left at most 3e-13 p_min over 3,000 random cases of eigenvalue ratios up
			// to 1000.  The direction of x is then right to ~1e-13, and it is put on the circle exactly below.
			if (std::abs(step) <= 1e-4 * (lambda + smallest)) break;
		}
		if (hint) *hint = lambda;
		// x(λ) = -Q (e_i/p_i) is parallel to -Q (e₀p₁, e₁p₀): put on the circle exactly
		const Vec2 parallel(e[0] * (s[1] + lambda), e[1] * (s[0] + lambda));
		return -S.vectors * parallel * (radius / parallel.norm());
	}

	Vec2 minimizeInDisk(const Mat2& S, const Vec2& d, double radius) { return minimizeInDisk(DiskOperator(S), d, radius); }

	Vec3 solveCohesive(const Mat3& W, const Vec3& c, double tensionCap, double shearCap) { return solveCohesive(CohesiveOperator(W), c, tensionCap, shearCap); }

	Vec3 solveCohesive(const CohesiveOperator& W, const Vec3& c, double tensionCap, double shearCap, CohesiveHints* hints)
	{
		const double atCap = -tensionCap; // r_n when the tension cap binds
		auto tangentialAtCap = [&] { return minimizeInDisk(W.tangential, c.tail<2>() + W.Wtn * atCap, shearCap, hints ? &hints->tangential : nullptr); };
		if (hints && hints->tensionBound) {
			const Vec2 rt = tangentialAtCap();
			// optimal if the normal impulse, free, would go below the cap: its gradient is then >= 0 at the cap
			if (c[0] + W.Wtn.dot(rt) + W.Wnn * atCap >= 0) return Vec3(atCap, rt[0], rt[1]);
		}
		// normal unconstrained: eliminate r_n through its stationarity condition (Schur complement)
		const Vec2 d  = c.tail<2>() - W.Wtn * (c[0] / W.Wnn);
		Vec2       rt = minimizeInDisk(W.schur, d, shearCap, hints ? &hints->schur : nullptr);
		double     rn = -(c[0] + W.Wtn.dot(rt)) / W.Wnn;
		const bool bound = rn < -tensionCap;
		if (bound) { // the tension cap binds (convexity: then it binds at the optimum)
			rn = atCap;
			rt = tangentialAtCap();
		}
		if (hints) hints->tensionBound = bound;
		return Vec3(rn, rt[0], rt[1]);
	}

	namespace {
		struct Slide {
			double rn;
			Vec2   dir;  // unit sliding direction t̂ (r_t = -mu rn t̂)
			double f;    // t̂⊥ · u_t: zero when u_t is parallel to t̂
			double along; // t̂ · u_t: positive for a valid sliding solution
			bool   ok;   // positive denominator (rn > 0)
		};

		Slide evalSlide(const Mat3& W, const Vec3& c, double mu, double phi)
		{
			Slide        s;
			s.dir            = Vec2(std::cos(phi), std::sin(phi));
			const double den = W(0, 0) - mu * W.block<1, 2>(0, 1).dot(s.dir);
			s.ok             = den > 0;
			s.rn             = s.ok ? -c[0] / den : 0;
			const Vec3 r(s.rn, -mu * s.rn * s.dir[0], -mu * s.rn * s.dir[1]);
			const Vec2 ut = (W * r + c).tail<2>();
			s.f           = -s.dir[1] * ut[0] + s.dir[0] * ut[1];
			s.along       = s.dir.dot(ut);
			return s;
		}

		Vec3 slideImpulse(const Slide& s, double mu) { return Vec3(s.rn, -mu * s.rn * s.dir[0], -mu * s.rn * s.dir[1]); }

		// Bisection on the sliding direction between angles a and b where f changes sign.
		bool bisect(const Mat3& W, const Vec3& c, double mu, double a, double b, Slide& out)
		{
			Slide sa = evalSlide(W, c, mu, a);
			for (int it = 0; it < 80; ++it) {
				const double m  = 0.5 * (a + b);
				const Slide  sm = evalSlide(W, c, mu, m);
				if ((sm.f > 0) == (sa.f > 0)) {
					a  = m;
					sa = sm;
				} else b = m;
			}
			out = evalSlide(W, c, mu, 0.5 * (a + b));
			return out.ok && out.rn > 0 && out.along > 0;
		}
	}

	Vec3 solveSignoriniCoulomb(const Mat3& W, const Mat3& Winv, const Vec3& c, double mu, const Vec3& previous)
	{
		if (c[0] >= 0) return Vec3::Zero(); // separating even without this impulse
		const Vec3 stick = -Winv * c;
		if (stick[0] > 0 && stick.tail<2>().norm() <= mu * stick[0]) return stick;
		if (mu == 0) return Vec3(-c[0] / W(0, 0), 0, 0);
		// Sliding: find t̂ with u_t ∥ t̂.  Start from the previous sliding direction, else from the
		// tangential velocity of the frictionless impulse (exact when W's tangential block is isotropic).
		Vec2 start = (W.block<2, 1>(1, 0) * (-c[0] / W(0, 0)) + c.tail<2>());
		if (previous.tail<2>().squaredNorm() > 0) start = -previous.tail<2>();
		double       phi   = std::atan2(start[1], start[0]);
		const double scale = W.norm() * std::abs(c[0] / W(0, 0)) + c.norm();
		for (int it = 0; it < 30; ++it) {
			const Slide s = evalSlide(W, c, mu, phi);
			if (!s.ok) break;
			if (std::abs(s.f) <= 1e-14 * scale) {
				if (s.rn > 0 && s.along > 0) return slideImpulse(s, mu);
				break;
			}
			const double h  = 1e-7;
			const double df = (evalSlide(W, c, mu, phi + h).f - evalSlide(W, c, mu, phi - h).f) / (2 * h);
			if (!(std::abs(df) > 0)) break;
			phi -= std::max(-0.5, std::min(0.5, s.f / df));
		}
		// Fallback: bracket every sign change of f around the circle, keep the valid root nearest the start.
		const int    n    = 72;
		const double phi0 = std::atan2(start[1], start[0]);
		Slide        best;
		double       bestDistance = 1e300;
		bool         found        = false;
		Slide        prev         = evalSlide(W, c, mu, phi0);
		for (int k = 1; k <= n; ++k) {
			const double a = phi0 + 2 * M_PI * (k - 1) / n, b = phi0 + 2 * M_PI * k / n;
			const Slide  cur = evalSlide(W, c, mu, b);
			if (prev.ok && cur.ok && (prev.f > 0) != (cur.f > 0)) {
				Slide root;
				if (bisect(W, c, mu, a, b, root)) {
					const double dist = std::min(b - phi0, 2 * M_PI - (b - phi0));
					if (dist < bestDistance) {
						best         = root;
						bestDistance = dist;
						found        = true;
					}
				}
			}
			prev = cur;
		}
		if (found) return slideImpulse(best, mu);
		return Vec3(-c[0] / W(0, 0), 0, 0); // no consistent sliding state (degenerate W): frictionless
	}

	double signoriniCoulombResidual(const Vec3& r, const Vec3& u, double mu)
	{
		const double scale = r.norm() + u.norm() + 1e-300;
		double       res   = std::max(0., -r[0]) + std::max(0., -u[0]) + std::abs(r[0] * u[0]) / scale;
		const double rt = r.tail<2>().norm(), ut = u.tail<2>().norm();
		res += std::max(0., rt - mu * r[0]);
		if (ut > 1e-12 * scale) res += (r.tail<2>() + mu * r[0] * u.tail<2>() / ut).norm();
		return res / scale;
	}

	double cohesiveResidual(const Vec3& r, const Vec3& u, double tensionCap, double shearCap)
	{
		const double scale = r.norm() + u.norm() + tensionCap + shearCap + 1e-300;
		double       res   = std::max(0., -(r[0] + tensionCap)) + std::max(0., -u[0]) + std::abs((r[0] + tensionCap) * u[0]) / scale;
		const double rt = r.tail<2>().norm(), ut = u.tail<2>().norm();
		res += std::max(0., rt - shearCap);
		if (ut > 1e-12 * scale) res += (r.tail<2>() + shearCap * u.tail<2>() / ut).norm();
		return res / scale;
	}

} // namespace law
} // namespace bcm
