// Nonlinear Gauss–Seidel for the contact impulses of one Moreau–Jean step (NSCD.md §4).  Pure C++:
// bodies are velocity vectors with inverse masses, points carry their frame, Delassus block, law and
// impulse; the YADE engine (MoreauJeanSolver) fills these and reads the result.
#pragma once
#include "law/LocalSolvers.hpp"
#include <vector>

namespace bcm {
namespace solver {

	using law::Mat3;
	using law::Vec3;

	struct BodyDofs {
		Vec3 v, w;          // velocity and angular velocity (world), updated by the solve
		Vec3 invMass;       // per world axis; 0 for a blocked or non-dynamic axis
		Mat3 invInertia;    // world frame, restricted to the free rotation axes; 0 if non-dynamic
	};

	enum class Law { Cohesive, SignoriniCoulomb };

	struct Point {
		int  a, b;          // body indices (into the BodyDofs array); the impulse acts on b, its opposite on a
		Vec3 ra, rb;        // lever arms: point on a minus a's centre, point on b minus b's centre (world)
		Mat3 frame;         // columns: normal (from a to b), tangent 1, tangent 2
		Mat3 W, Winv;       // Delassus block in the local frame and its inverse
		Vec3 shift;         // law shift added to the local velocity (gap/h, Δ/h, restitution)
		Vec3 r;             // impulse in the local frame (warm start in, solution out)
		Vec3 uRef;          // reference velocity of the point for the Velocity measure (its free velocity)
		Law  law;
		double mu;          // Coulomb coefficient (SignoriniCoulomb)
		double tensionCap, shearCap; // C·s·h (Cohesive)
	};

	enum class SweepOrder { Forward, Alternating, Random };

	// Convergence measures over one sweep (Δr: impulse changes of the sweep):
	//   Velocity: sqrt(Σ|W Δr|² / Σ|u_ref|²), the relative-velocity changes the sweep made, against the
	//             points' free relative velocities u_ref (what the impulses have to correct);
	//   Impulse:  sqrt(Σ|Δr|² / Σ|r|²).  On a statically indeterminate cluster (an intact particle) the
	//             impulses are not unique and drift along self-stress states long after the motion has
	//             converged, so this one is much stricter.
	enum class Measure { Velocity, Impulse };

	struct Settings {
		double     tolerance  = 1e-6;
		Measure    measure    = Measure::Velocity;
		double     velocityFloor = 0; // added to every |u_ref| (Velocity measure), so that round-off-level
		                              // free velocities (a cluster falling as one) do not make the test relative to noise
		int        maxSweeps  = 1000;
		SweepOrder order      = SweepOrder::Forward;
		double     relaxation = 1;    // r ← r + ω (r_local − r)
		unsigned   seed       = 0;    // for SweepOrder::Random
		std::vector<size_t> baseOrder; // the points' order in a forward sweep (empty: as stored)
		int        andersonDepth = 6;   // > 0: Anderson acceleration of the sweep map with this memory
	};

	struct Report {
		int    sweeps    = 0;
		double residual  = 0;
		bool   converged = true;
		long   updates   = 0; // local solves performed
	};

	// Relative velocity of b with respect to a at the point, in the point's frame.
	Vec3 localVelocity(const std::vector<BodyDofs>& bodies, const Point& p);

	// Delassus block W = Rᵀ[Σ M⁻¹ + rotational terms]R for the point (fills W and Winv).
	void computeDelassus(const std::vector<BodyDofs>& bodies, Point& p);

	// Adds the world impulse of local impulse `dr` at point p to the bodies' velocities.
	void applyImpulse(std::vector<BodyDofs>& bodies, const Point& p, const Vec3& dr);

	// Applies the points' current impulses (warm start) and iterates to convergence.
	Report solve(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const Settings& settings);

} // namespace solver
} // namespace bcm
