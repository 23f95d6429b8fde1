// Nonlinear Gauss–Seidel for the contact impulses of one Moreau–Jean step (NSCD.md §4): one point at
// a time, each solved exactly, sweep after sweep.  Pure C++ (see ContactProblem.hpp).
#pragma once
#include "ContactProblem.hpp"
#include <vector>

namespace bcm {
namespace solver {

	enum class SweepOrder { Forward, Alternating, Random };

	// Convergence measures over one sweep (Δr: impulse changes of the sweep):
	//   Velocity: sqrt(Σ|W Δr|² / Σ|u_ref|²), the relative-velocity changes the sweep made, against the
	//             points' free relative velocities u_ref (what the impulses have to correct);
	//   Impulse:  sqrt(Σ|Δr|² / Σ|r|²).  On a statically indeterminate cluster (an intact particle) the
	//             impulses are not unique and drift along self-stress states long after the motion has
	//             converged, so this one is much stricter.
	//   Residual: sqrt(Σ|e_α|² / Σ|u_ref|²) with e_α the natural residual of each point's law at the bodies'
	//             velocities after the sweep (ContactProblem.hpp, ρ_α = 1/W_α,nn): zero exactly when every law
	//             holds, and blind to the drift of the impulses along self-stress states, which changes no
	//             velocity but keeps the Velocity measure above zero on a cluster under self-stress.
	//   VelocityOrResidual: stops when the Velocity measure is below the tolerance, or when the Residual one is
	//             (tested every residualEvery sweeps, from the first): the same iteration as Velocity (its measure
	//             restarts Anderson), ended as soon as every law holds.
	enum class Measure { Velocity, Impulse, Residual, VelocityOrResidual };

	// Anderson's vector work: the widest build the processor runs (AVX2 on x86-64 where it has it), or the baseline
	// build.  The same bits either way (no fused multiply-add in either); Baseline is for tests and measurements.
	enum class VectorKernels { Best, Baseline };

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
		// Forward sweeps: before this sweep (counted from 0; < 0: never) the points are copied into the sweep's order (in
		// domains: each domain's points side by side) for the rest of the solve, so that a sweep reads memory in sequence.
		// The same iteration to the last bit; it pays on steps that take many sweeps and on large scenes.
		int        sweepLayoutAfter = 30;
		// Forward sweeps without compression passes: consecutive interfaces that share no moving body have their points
		// updated in pairs (the same updates, commuted where independent: the same bits), 0.9 of the time.  In domains,
		// within each domain's points.
		bool       pairedUpdates = true;
		// Paired sweeps over more points than this (< 0: never) request each point's memory a few pairs before its update:
		// the same bits.  10,000 points are 6.4 MB, past what the caches of the measured machine hold with the rest.
		long       prefetchAbove = 10000;
		int        andersonDepth = 6;   // > 0: Anderson acceleration of the sweep map with this memory
		VectorKernels vectorKernels = VectorKernels::Best;
		// Anderson's memory is dropped when a sweep's measure exceeds the last sweep's by more than this factor (>= 1).
		// Combined iterates are not monotone: with 1 every rise of a fraction of a percent restarted it, and a step could
		// spend thousands of sweeps restarting on every other one (docs/benchmarks.md, "Anderson's restart").
		double     andersonRestart = 1.02;
		int        checkEvery    = 1;   // the convergence test after every checkEvery-th sweep only (LMGC90: 50)
		bool       recordHistory = false; // Report::history, Report::lawHistory
		// > 0: after each sequential sweep, this many passes more over the points the sweep left carrying compression
		// (cohesionless contacts, and intact points whose normal is not at its tension cap), in the sweep's order.
		// The load path of an impact runs through those points (the plane's, the contacts of failed interfaces, closed
		// interfaces); the points at their tension cap, most of a fragmenting particle's, carry a constant pull and
		// are left to the next sweep.  Not applied to sweeps in domains.
		int        compressionPasses = 0;
		int        residualEvery = 8;   // VelocityOrResidual: the laws' residual tested after sweeps 1, 1 + residualEvery, ...
		// Forward sweeps in domains (slabs, numbered in order): bodyDomain[id] in [0, domains) for every moving body (empty:
		// one domain).  Domain d's points are those whose moving bodies lie in d, or in d and d + 1; a sweep solves the
		// even domains' points side by side on up to `threads` threads (they share no moving body), then the odd ones',
		// then the points left (joining domains further apart).  The same updates as domains 0, 2, 4, ..., 1, 3, ... in
		// sequence: the result depends on the domains, not on the threads (Anderson's sums and the laws' residual are
		// then taken in fixed chunks, shared by the threads where the scene is large enough to pay).
		std::vector<int> bodyDomain;
		int              domains = 1;
		int              threads = 1;
	};

	// Settings::bodyDomain for sweeps in domains: the bodies of positive weight stacked by height (ties by index) and cut into
	// `domains` slabs of equal total weight, each body in the slab where the middle of its weight falls; -1 for the others.
	// The engine weighs a body by its points (half a point for each side of one) at its centre's height along -gravity; a
	// replay, which keeps no positions, by the same weights at its points' mean place in the sweep's base order.
	std::vector<int> slabsByHeight(const std::vector<double>& height, const std::vector<double>& weight, int domains);
	// The weights slabsByHeight cuts by: each body's points, half a point for each side of one; 0 for fixed bodies.
	std::vector<double> slabWeights(const std::vector<Point>& points, const std::vector<BodyDofs>& bodies);

	// Applies the points' current impulses (warm start) and iterates to convergence.
	Report solve(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const Settings& settings);

} // namespace solver
} // namespace bcm
