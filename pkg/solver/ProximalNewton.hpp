// A primal solver for the contact problem of one Moreau–Jean step, whose cost does not grow with the
// rigidity of bonded clusters: a proximal-point (augmented-Lagrangian) iteration on the impulses, each
// of whose subproblems is solved by a semismooth Newton method in the body velocities (6 unknowns per
// body instead of 3 per point), with a sparse Cholesky factorisation.
//
// Proximal subproblem, given impulses r^k and per-point steps ρ_α:
//     find V with  M (V - V_free) = Σ_α H_α P_K(α)(r^k_α - ρ_α u_α(V)),
// u_α = H_αᵀ V + shift_α the law's velocity and K(α) the point's admissible impulses (ContactProblem.hpp:
// the cohesive caps, or Coulomb's disk at r^k_n).  It is the stationarity condition of the convex, C¹
// function  Φ(V) = ½|V - V_free|²_M + Σ_α (|z_α|² - dist²(z_α, K))/(2ρ_α),  z_α = r^k_α - ρ_α u_α, so Newton
// with a line search on Φ converges from anywhere; its Hessian M + Σ ρ_α H_α ∂P_K(z_α) H_αᵀ is sparse,
// symmetric positive definite.  Then r^{k+1} = P_K(z) at the solution: a fixed point is exactly the
// law (Signorini–Coulomb in Alart–Curnier form, the cohesive caps).  For stuck points of an intact
// cluster the subproblem is linear and the outer iteration is the method of multipliers, so a
// cluster's rigidity costs nothing; Coulomb's threshold lags one outer iteration.
//
// Linear algebra: the Newton systems of one step share one sparsity pattern; a factorisation of an
// earlier Hessian preconditions conjugate gradients on the current one, and is renewed when CG needs
// too many iterations.  The final impulses are admissible (projections) and the velocities are
// recomputed from them exactly, V = V_free + M⁻¹ H r, so the step's energy identity holds to round-off.
//
// Known limit (measured on the 100-cell impact, docs/solver.md): where thousands of points sit at their
// caps the active set changes at every Newton iteration, the exact line search takes short steps, and a
// step needs 20–80 iterations or does not converge; an inexact inner solve can then make the proximal
// update diverge, so solve() gives up when the residual grows 100-fold and the caller falls back to NLGS.
#pragma once
#include "ContactProblem.hpp"
#include <memory>
#include <vector>

namespace bcm {
namespace solver {

	struct NewtonSettings {
		double tolerance     = 1e-6; // on sqrt(Σ|e_α|² / Σ(|u_ref,α|² + floor²)), e_α the natural residual
		double velocityFloor = 0;    // as in the NLGS velocity measure
		double rho           = 1e4;  // ρ_α = rho / W_α,nn: the proximal step in units of the point's compliance
		// The acceptance test's laws' residual is taken at ρ_α = testRho / W_α,nn.  1: NLGS's residual test.  A larger one
		// is more lenient: a point whose bodies move apart while its impulse is still d short of its cap counts for at
		// most d/ρ_α.
		double testRho       = 1;
		int    maxIterations = 200;  // Newton iterations per step, over all proximal iterations
		int    maxInner      = 30;   // Newton iterations per proximal iteration
		int    maxCg         = 5;    // CG iterations before the preconditioning factorisation is renewed
	};

	class ProximalNewton {
	public:
		ProximalNewton();
		~ProximalNewton();
		// bodies: free velocities in, end-of-step velocities out; points: warm-start impulses in, solution out.
		Report solve(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const NewtonSettings& settings);


	private:
		struct Workspace;
		std::unique_ptr<Workspace> ws;
	};

} // namespace solver
} // namespace bcm
