// The contact problem of one Moreau–Jean step (NSCD.md §1–§3), shared by its solvers: bodies are
// velocity vectors with inverse masses, points carry their frame, Delassus block, law and impulse.
// Pure C++; the YADE engine (MoreauJeanSolver) fills these and reads the result.
#pragma once
#include "law/LocalSolvers.hpp"
#include <algorithm>
#include <cmath>
#include <variant>
#include <vector>

namespace bcm {
namespace solver {

	using law::Mat3;
	using law::Vec2;
	using law::Vec3;

	// The matrix of the cross product with r: skew(r) x = r × x.
	inline Mat3 skew(const Vec3& r)
	{
		Mat3 m;
		m << 0, -r[2], r[1], r[2], 0, -r[0], -r[1], r[0], 0;
		return m;
	}

	// Cache-line aligned: bodies of different domains, updated by different threads, never share a line.
	struct alignas(64) BodyDofs {
		Vec3 v, w;          // velocity and angular velocity (world), updated by the solve
		Vec3 invMass;       // per world axis; 0 for a blocked or non-dynamic axis
		Mat3 invInertia;    // world frame, restricted to the free rotation axes; 0 if non-dynamic
		bool fixed = false; // invMass and invInertia both 0 (set by the caller): never written to, so that
		                    // points of different domains, solved on different threads, may share it (a plane)
	};

	enum class Law { Cohesive, SignoriniCoulomb };

	// A sweep streams every point through memory (at 1,000 cells 20,000 of them, past what the caches hold), so a point
	// keeps only what its law reads: W factorised either way in one storage, not both side by side (536 bytes, not 640).
	struct Point {
		int  a, b;          // body indices (into the BodyDofs array); the impulse acts on b, its opposite on a
		Vec3 ra, rb;        // lever arms: point on a minus a's centre, point on b minus b's centre (world)
		Mat3 frame;         // columns: normal (from a to b), tangent 1, tangent 2
		Mat3 W;             // Delassus block in the local frame
		// W factorised for the local solve (prepareLocalSolve): the cohesive operator (Law::Cohesive) or W⁻¹
		// (Law::SignoriniCoulomb); the accessors read the one the law has
		std::variant<law::CohesiveOperator, Mat3> factorised;
		law::CohesiveOperator&       cohesive() { return *std::get_if<law::CohesiveOperator>(&factorised); }
		const law::CohesiveOperator& cohesive() const { return *std::get_if<law::CohesiveOperator>(&factorised); }
		const Mat3&                  Winv() const { return *std::get_if<Mat3>(&factorised); }
		law::CohesiveHints hints;   // what its last local solve found: the next sweep's start (Law::Cohesive only)
		Vec3 shift;         // law shift added to the local velocity (gap/h, Δ/h, restitution)
		Vec3 r;             // impulse in the local frame (warm start in, solution out)
		Vec3 uRef;          // reference velocity of the point for the convergence measure (its free velocity)
		Law  law;
		double mu;          // Coulomb coefficient (SignoriniCoulomb)
		double tensionCap, shearCap; // C·s·h (Cohesive)
	};

	struct Report {
		int    sweeps    = 0;     // NLGS sweeps, or Newton iterations
		double residual  = 0;
		bool   converged = true;
		long   updates   = 0;     // local solves (NLGS) or point evaluations (Newton)
		int    outer     = 0;     // Newton: proximal (outer) iterations
		int    factorizations = 0; // Newton: sparse Cholesky factorizations
		long   linearIterations = 0; // Newton: preconditioned CG iterations
		int    joiningPoints = 0; // NLGS in domains: points joining two domains
		int    andersonRestarts = 0; // NLGS: times Anderson's memory was dropped (Settings::andersonRestart)
		int    pairedPoints = 0; // NLGS: points a sweep updated in pairs (Settings::pairedUpdates)
		int    parts = 1;        // solveByParts: the independent parts solved one after the other (IndependentParts.hpp)
		std::vector<double> history; // NLGS with Settings::recordHistory: the measure after each sweep
		std::vector<double> lawHistory; // ... and the laws' residual where it was tested (VelocityOrResidual; -1 elsewhere)
	};

	// Adds a part's report to a step's: converged if both are, the larger residual, the counts summed (updates, outer
	// iterations, factorizations, linear iterations, joining and paired points, Anderson's restarts); sweeps and
	// histories are left to the caller (a step's longest part's, or the sum of Newton's iterations).
	void addCounts(Report& into, const Report& part);

	// Relative velocity of b with respect to a at the point, in the point's frame.  Inline, as applyImpulse: with the
	// local solve they are the whole of a point update, the sweeps' hot spot.
	inline Vec3 localVelocity(const std::vector<BodyDofs>& bodies, const Point& p)
	{
		const BodyDofs &A = bodies[p.a], &B = bodies[p.b];
		const Vec3      rel = (B.v + B.w.cross(p.rb)) - (A.v + A.w.cross(p.ra));
		return p.frame.transpose() * rel;
	}

	// Delassus block W = Rᵀ[Σ M⁻¹ + rotational terms]R for the point (fills W, and what the point's local solve reads:
	// a cohesive point's factorised form, a Signorini–Coulomb point's Winv; set p.law first).  False if W is singular:
	// no free degree of freedom acts on the point along some direction.
	bool computeDelassus(const std::vector<BodyDofs>& bodies, Point& p);
	// What computeDelassus does once p.W is set: the factorised form the point's law reads (a block kept from an earlier
	// step, or read from a file).  False if W is singular.
	bool prepareLocalSolve(Point& p);

	// Adds the world impulse of local impulse `dr` at point p to the bodies' velocities.
	[[gnu::always_inline]] inline void applyImpulse(std::vector<BodyDofs>& bodies, const Point& p, const Vec3& dr)
	{
		const Vec3 P = p.frame * dr;
		BodyDofs & A = bodies[p.a], &B = bodies[p.b];
		if (!A.fixed) {
			A.v -= A.invMass.cwiseProduct(P);
			A.w -= A.invInertia * p.ra.cross(P);
		}
		if (!B.fixed) {
			B.v += B.invMass.cwiseProduct(P);
			B.w += B.invInertia * p.rb.cross(P);
		}
	}

	// Sets the bodies' velocities to `free` plus the effect of every point's impulse: V = V_free + M⁻¹ H r.
	void applyAllImpulses(std::vector<BodyDofs>& bodies, const std::vector<BodyDofs>& free, const std::vector<Point>& points);

	// The admissible impulses of a point for the current iterate, as a box × disk in its frame:
	// r_n >= -tension, |r_t| <= shear.  Cohesive: the caps C·s·h.  Signorini–Coulomb: tension 0 and
	// shear μ·max(r_n, 0) of the given normal impulse (Coulomb's threshold at that r_n).
	struct Caps {
		double tension, shear;
	};
	inline Caps capsOf(const Point& p, double normalImpulse)
	{
		if (p.law == Law::Cohesive) return { p.tensionCap, p.shearCap };
		return { 0., p.mu * (normalImpulse > 0 ? normalImpulse : 0.) };
	}

	// Euclidean projection of z onto the box × disk of `caps`.
	Vec3 projectOnCaps(const Vec3& z, const Caps& caps);

	// The denominator of the velocity measures: Σ (|u_ref,α|² + floor²) over the points, in their order.
	double referenceSquared(const std::vector<Point>& points, double velocityFloor);

	// |e|² for the natural residual e of a point's law at the velocities of its bodies A and B: with u = Rᵀ(relative
	// velocity) + shift and z = r - ρu, e = (r - P(z))/ρ, P the projection on r_n >= -tension, |r_t| <= shear (the caps
	// at r).  In velocity units; zero exactly when the law holds (Signorini, Coulomb or the cohesive caps), independent
	// of ρ > 0 to first order.
	// Written out operation by operation (no branch: where a point lies against its caps changes from point to point):
	// the four-lane build of the laws' residual (LawResidual.hpp) repeats these operations lane by lane, to the bit.
	inline double squaredLawResidual(const BodyDofs& A, const BodyDofs& B, const Vec3& ra, const Vec3& rb, const Mat3& frame, const Vec3& shift,
	                                 const Vec3& r, double rho, double tension, double shear)
	{
		const double relative[3] = { (B.v[0] + (B.w[1] * rb[2] - B.w[2] * rb[1])) - (A.v[0] + (A.w[1] * ra[2] - A.w[2] * ra[1])),
			                     (B.v[1] + (B.w[2] * rb[0] - B.w[0] * rb[2])) - (A.v[1] + (A.w[2] * ra[0] - A.w[0] * ra[2])),
			                     (B.v[2] + (B.w[0] * rb[1] - B.w[1] * rb[0])) - (A.v[2] + (A.w[0] * ra[1] - A.w[1] * ra[0])) };
		double z[3];
		for (int i = 0; i < 3; ++i) {
			const double u = ((frame(0, i) * relative[0] + frame(1, i) * relative[1]) + frame(2, i) * relative[2]) + shift[i];
			z[i]           = r[i] - rho * u;
		}
		const double t     = std::sqrt(z[1] * z[1] + z[2] * z[2]);
		const double scale = std::min(1., shear / std::max(1e-300, t)); // 1 inside the disk, shear/|z_t| outside (0 if shear = 0)
		const double e0 = (r[0] - std::max(-tension, z[0])) / rho, e1 = (r[1] - z[1] * scale) / rho, e2 = (r[2] - z[2] * scale) / rho;
		return (e0 * e0 + e1 * e1) + e2 * e2;
	}
	// The same for point p with ρ = rhoScale / W_nn (its step in units of the point's compliance) and its caps at its
	// impulse (capsOf); and its sum over the points, in their order.
	double squaredLawResidual(const std::vector<BodyDofs>& bodies, const Point& p, double rhoScale);
	double squaredLawResidual(const std::vector<BodyDofs>& bodies, const std::vector<Point>& points, double rhoScale);

} // namespace solver
} // namespace bcm
