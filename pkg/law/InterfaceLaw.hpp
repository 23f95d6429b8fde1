// The bonded-cell interface law around the local solves (MODEL.md §2, NSCD.md §3): what each point
// of an intact interface contributes to the local problem, how its opening and slip accumulate, the
// interface's work per unit area, failure, and the energy it stores.  Pure functions.
#pragma once
#include "LocalSolvers.hpp"
#include <vector>

namespace bcm {
namespace law {

	struct InterfaceParameters {
		double Cn, Ct;   // strengths [Pa]
		double Gfn, Gft; // fracture energies [J/m²]
	};

	// State of one material point of an intact interface.
	struct CohesivePoint {
		double area    = 0; // its share s_α of the interface area [m²]
		double opening = 0; // Δ_n >= 0 [m]
		Vec2   slip    = Vec2::Zero(); // Δ_t [m], in the interface's tangent basis
	};

	// Impulse caps of a point over a step h: C·s_α·h.
	inline double tensionCap(const InterfaceParameters& p, const CohesivePoint& q, double h) { return p.Cn * q.area * h; }
	inline double shearCap(const InterfaceParameters& p, const CohesivePoint& q, double h) { return p.Ct * q.area * h; }

	// The two readings of eqs. (6)–(7) (MODEL.md §2).  Reversible: while Δ ≠ 0 the point pulls back with
	// C·s until Δ is 0 again, and the work C·Δ is stored.  Plastic: Δ is an inelastic displacement, kept
	// when the motion stops or reverses (the point then sticks, its force inside the caps), and the
	// work is dissipated; an opened point does not close again (it carries compression where it is).
	enum class Reading { Reversible, Plastic };

	// Shift of the local problem of an intact point.  Reversible: the law is written on Δ⁺/h = Δ/h + u⁺.
	// Plastic: on u⁺ itself (the opening and slip so far are permanent).
	inline Vec3 cohesiveShift(const CohesivePoint& q, double h, Reading reading = Reading::Reversible)
	{
		if (reading == Reading::Plastic) return Vec3::Zero();
		return Vec3(q.opening / h, q.slip[0] / h, q.slip[1] / h);
	}

	// Whether an impulse is at the tension cap, or at the shear cap (to round-off): the point opens or slips.
	constexpr double capTolerance = 1e-12;
	inline bool atTensionCap(const Vec3& r, double tensionCap) { return r[0] <= -tensionCap * (1 - capTolerance); }
	inline bool atShearCap(const Vec3& r, double shearCap) { return r.tail<2>().norm() >= shearCap * (1 - capTolerance); }

	// After the solve: Δ_n ← max(0, Δ_n + h u_n), Δ_t ← Δ_t + h u_t while the impulse is at its cap.  An
	// impulse strictly inside the caps means the point is stuck: reversible, Δ stays exactly what it was
	// closed to (0), which removes the round-off that would otherwise look like a tiny opening; plastic,
	// Δ stays what it was.
	void accumulate(CohesivePoint& q, const Vec3& r, const Vec3& uPlus, double h, double tensionCap, double shearCap,
	                Reading reading = Reading::Reversible);

	// Work dissipated at a point of the plastic reading between two of its states [J]:
	// s_α (C_n (Δ_n' - Δ_n) + C_t |Δ_t' - Δ_t|) (openings only grow there).
	inline double plasticWork(const CohesivePoint& before, const CohesivePoint& after, const InterfaceParameters& p)
	{
		return after.area * (p.Cn * (after.opening - before.opening) + p.Ct * (after.slip - before.slip).norm());
	}

	// Work per unit area of an interface (eqs. 2–3): G_n = Σ s_α C_n Δ_nα / s, G_t = Σ s_α C_t |Δ_tα| / s.
	struct Work {
		double Gn, Gt;
	};
	Work interfaceWork(const std::vector<CohesivePoint>& points, const InterfaceParameters& p);

	// The work per unit area of one point on its own share (per-point failure, as LMGC90 decides it):
	// C_n Δ_nα and C_t |Δ_tα|.
	inline Work pointWork(const CohesivePoint& q, const InterfaceParameters& p) { return Work { p.Cn * q.opening, p.Ct * q.slip.norm() }; }

	enum class Failure { None, Normal, Tangential };
	// The whole interface fails when G_n >= G_fn or G_t >= G_ft (eqs. 4–5); Normal wins a tie.  Applied to
	// pointWork, the same test decides the failure of one point.
	Failure failureMode(const Work& w, const InterfaceParameters& p);

	// How far along its failure an interface (or a point, from pointWork) is: max(G_n/G_fn, G_t/G_ft), >= 1 exactly
	// when failureMode fails it (a zero fracture energy counts as 1: it fails at once).  An intact interface's largest
	// value over an impact says how near it came to failing (BondedInterfacePhys.peakWork).
	double workFraction(const Work& w, const InterfaceParameters& p);

	// Energy stored at one point, s_α (C_n Δ_nα + C_t |Δ_tα|) [J], and in the whole interface (recoverable
	// until failure).
	inline double storedEnergy(const CohesivePoint& q, const InterfaceParameters& p) { return q.area * (p.Cn * q.opening + p.Ct * q.slip.norm()); }
	double        storedEnergy(const std::vector<CohesivePoint>& points, const InterfaceParameters& p);

	// Whether a point is at its threshold (open or slipping).
	inline bool atThreshold(const CohesivePoint& q) { return q.opening > 0 || q.slip.squaredNorm() > 0; }

	// Whether a motion that keeps Δ (the rigid motion of a fragment, u = 0) holds this component at its cap: an opened
	// normal, a slipped tangent, of the reversible reading (the plastic reading's laws have no shift: none is held).
	inline bool normalHeld(const CohesivePoint& q, Reading reading) { return reading == Reading::Reversible && q.opening > 0; }
	inline bool tangentHeld(const CohesivePoint& q, Reading reading) { return reading == Reading::Reversible && q.slip.squaredNorm() > 0; }

	// Shift of the local problem of a cohesionless point: gap g >= 0 at the start of the step (the point
	// pushes only if the gap would close within h), Moreau's weighted velocity with restitution e_n, e_t
	// (u⁺ + e u⁻ replaces (1+e) ū, so the law keeps its form): c = b + shift.
	inline Vec3 contactShift(double gap, const Vec3& uMinus, double en, double et, double h)
	{
		return Vec3(en * std::min(uMinus[0], 0.) + (1 + en) * std::max(gap, 0.) / h, et * uMinus[1], et * uMinus[2]);
	}

} // namespace law
} // namespace bcm
