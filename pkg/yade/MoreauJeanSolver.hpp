// Moreau–Jean non-smooth contact dynamics for rigid cells (NSCD.md): replaces NewtonIntegrator.
#pragma once
#include <core/GlobalEngine.hpp>
#include <algorithm>
#include <map>
#include <memory>
#include <vector>
#include <string>

namespace bcm {
namespace solver {
	class InnerImpulses;
	class ProximalNewton;
}
}

namespace yade {

class BondedInterfacePhys;
class CellContactGeom;

class MoreauJeanSolver : public GlobalEngine {
public:
	void action() override;
	void postLoad(MoreauJeanSolver&);

	void validate() const; // throws std::invalid_argument naming the first setting out of range
	void updateFragments(); // fragmentOf from the intact interfaces
	void chooseRigidFragments(); // rigidOf for the next step (all -1 unless rigidAfter > 0 or rigidIntact)
	void chooseQuietFragments(); // rigidAfter's fragments
	void chooseIntactFragments(); // rigidIntact's, among the others
	// whether bodies a and b move in one rigid fragment this step (chosen at the end of the last), and whether it is
	// a checked one (rigidIntact), whose step may be solved again with its cells free
	bool inOneRigidFragment(int a, int b) const
	{
		return size_t(std::max(a, b)) < rigidOf.size() && rigidOf[a] >= 0 && rigidOf[a] == rigidOf[b];
	}
	bool inOneCheckedFragment(int a, int b) const
	{
		return inOneRigidFragment(a, b) && size_t(rigidOf[a]) < rigidIsChecked.size() && rigidIsChecked[size_t(rigidOf[a])];
	}

private:
	struct StepEnergy; // per-step work terms, filled while stepping
	void addEnergies(const StepEnergy& e);
	// After the solve: the interface's work, and the failure of the interface or of its points.
	void decideFailure(BondedInterfacePhys& phys, const CellContactGeom& geom, StepEnergy& E);
	struct Settings {
		Real        theta, tolerance;
		int         maxSweeps;
		Real        relaxation;
		std::string sweepOrder, convergence, sweepFrom, solver;
		Real        newtonRho, newtonTestRho;
		int         maxIterations, checkEvery, warmStartOrder, domains, threads, rigidAfter;
		Real        rigidWakeSpeed;
		int         compressionPasses;
		Real        velocityFloor, andersonRestart, flightTolerance;
		int         newtonAfter, newtonMaxBodies, delassusEvery;
		Real        impactTolerance;
		int         impactSteps;
		Real        slabsShare;
	};
	Settings lastValid { 0.5, 1e-6, 1000, 1, "forward", "velocity", "gravity", "nlgs", 1e4, 1, 30, 1, 1, 1, 0, 0, 0.05, 0, 0, 1.02, 0, 0, 200, 1, 0, 0, 0.75 };
	std::shared_ptr<bcm::solver::ProximalNewton> newton; // its workspace persists between steps
	// rigidIntact: whether rigid fragment k (rigidOf's label) is to be checked (else it is a rigidAfter one), and
	// the factorised inner problem of each checked fragment, by its members' ids, kept while it stays rigid
	std::vector<char>                                                  rigidIsChecked;
	std::map<std::vector<int>, std::shared_ptr<bcm::solver::InnerImpulses>> innerFactors;
	// rigidIntact: fragments (by their members' ids) whose check was refused, how many times in a row, and the first
	// step to try again: a fragment in motion inside would otherwise cost a refused check at every step
	struct Retry {
		int  refusals;
		long next;
	};
	std::map<std::vector<int>, Retry> refusedFragments;
	// the last step's sweep order: the next step's points, mostly the same at nearly the same heights, start from it
	std::vector<size_t> lastSweepOrder;

public:
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(MoreauJeanSolver, GlobalEngine,
		"Moreau–Jean time stepping with nonlinear Gauss–Seidel (NLGS) for rigid bodies in contact through "
		":yref:`CellContactGeom`/:yref:`CellContactPhys` interactions: cohesive interfaces (:yref:`BondedInterfacePhys`, "
		"rigid-plastic with energy-based failure) and Signorini–Coulomb contacts (failed interfaces, planes). Replaces "
		":yref:`NewtonIntegrator`: per step it computes free velocities from gravity and :yref:`O.forces<ForceContainer>` "
		"(permanent forces included), solves all contact impulses together, updates velocities, then positions and "
		"orientations by the θ-method.\n\n"
		"Rotations keep the angular momentum L = I ω (world frame): a free rigid body conserves L exactly; the kinetic "
		"energy change caused by the world-frame inertia turning with the body is reported as *inertiaRotation*. "
		"Two solvers of a step's contact problem (:yref:`solver<MoreauJeanSolver.solver>`): 'newton', a proximal-point "
		"iteration on the impulses whose subproblems are solved by a semismooth Newton method in the body velocities with a "
		"sparse Cholesky factorisation, meant for rigid bonded clusters (it pays on stuck ones; on fragmenting particles it is "
		"measured slower than NLGS: docs/solver.md); it stops when the natural "
		"residual of every point's law, in velocity units, has an RMS below :yref:`tolerance<MoreauJeanSolver.tolerance>` times "
		"the RMS free relative velocity (floor: |g|·dt), or gives the step to NLGS after :yref:`maxIterations<MoreauJeanSolver.maxIterations>` Newton iterations. "
		"'nlgs' (default): nonlinear Gauss–Seidel, one point at a time; it stops when the measure of a sweep "
		"(:yref:`convergence<MoreauJeanSolver.convergence>`) is below :yref:`tolerance<MoreauJeanSolver.tolerance>`, or after "
		":yref:`maxSweeps<MoreauJeanSolver.maxSweeps>` sweeps.\n\n"
		"Energies (with O.trackEnergy=True; O.energy.total() stays constant): kinetic; gravWork and extForceWork "
		"(minus the work of gravity and of O.forces); interfaceStored (C·s·Δ stored in intact interfaces, recoverable; reversible reading); plastic (work dissipated by the openings and slips of intact interfaces, plastic reading); "
		"fracture (energy consumed by interfaces, or by their points with per-point failure, at the step they failed: stored in them, or dissipated by them in the plastic reading); "
		"frictionPlane and frictionCells (tangential dissipation at cohesionless points against a plane, and between cells); collisionPlane and collisionCells (normal "
		"dissipation at cohesionless points against a plane, and between cells, the latter with the impulse work at intact points that is not stored); "
		"inertiaRotation (minus the kinetic energy change from turning inertia: numerical, vanishes with dt); imposedWork "
		"(minus the work done by prescribed motions: moving walls, blocked DOFs with a velocity).",
		((Vector3r, gravity, Vector3r::Zero(), , "Gravity acceleration [m/s²]."))
		((Real, theta, 0.5, Attr::triggerPostLoad, "θ of the position update x⁺ = x⁻ + h[(1-θ)v⁻ + θv⁺], in (0, 1]."))
		((std::string, solver, "nlgs", Attr::triggerPostLoad, "Solver of each step's contact problem: 'nlgs' (nonlinear Gauss–Seidel) or 'newton' (proximal point + semismooth Newton in body velocities, sparse Cholesky; on a step where it does not converge within :yref:`maxIterations<MoreauJeanSolver.maxIterations>`, NLGS solves the step from the same warm start)."))
		((Real, tolerance, 1e-6, Attr::triggerPostLoad, "Solver tolerance, > 0: for 'newton' on the RMS natural residual of the laws relative to the RMS free relative velocity; for 'nlgs' on the measure chosen by :yref:`convergence<MoreauJeanSolver.convergence>`."))
		((Real, impactTolerance, 0, Attr::triggerPostLoad, "[-], >= 0: the tolerance of the engine's first :yref:`impactSteps<MoreauJeanSolver.impactSteps>` steps (counted from :yref:`firstStep<MoreauJeanSolver.firstStep>`: an impact's first contact when the engine starts with it), if below :yref:`tolerance<MoreauJeanSolver.tolerance>`; those steps are solved on one domain (slabs slow a tight solve). The solver's error in an impact's first steps is what sets which marginal interfaces fail (docs/speed_vs_error.md, 'The impact's first steps'); impact.py sets 3e-6 over 10 steps. 0 (default): :yref:`tolerance<MoreauJeanSolver.tolerance>` from the first step."))
		((int, impactSteps, 0, Attr::triggerPostLoad, "Steps solved to :yref:`impactTolerance<MoreauJeanSolver.impactTolerance>`, >= 0."))
		((long, impactStepsShort, 0, Attr::readonly, "Steps of the first :yref:`impactSteps<MoreauJeanSolver.impactSteps>` that reached :yref:`tolerance<MoreauJeanSolver.tolerance>` but not :yref:`impactTolerance<MoreauJeanSolver.impactTolerance>` (counted in :yref:`unconvergedSteps<MoreauJeanSolver.unconvergedSteps>` too)."))
		((Real, flightTolerance, 0, Attr::triggerPostLoad, "[-], >= 0: the tolerance of a step whose problem has no cohesionless point — nothing touches anything but through intact interfaces: an intact particle or its fragments in flight — if larger than :yref:`tolerance<MoreauJeanSolver.tolerance>`. Such a step's free relative velocities are the flying mechanism's own, far below the velocity floor, and NLGS spends its sweeps hovering at the tolerance (docs/benchmarks.md, 'A tolerance for steps in flight'). 0 (default): :yref:`tolerance<MoreauJeanSolver.tolerance>` in every step."))
		((Real, velocityFloor, 0, Attr::triggerPostLoad, "[m/s], >= 0: the least reference velocity of a point in the convergence measures (added in quadrature to its free relative velocity), so that a step whose free relative velocities are small against the scene's velocity scale (fragments resting or in flight after an impact) is solved to tolerance·velocityFloor, not to a tolerance relative to its own tiny velocities, which NLGS only reaches through a slow mode that hardly changes the solution (docs/benchmarks.md, 'A velocity floor in the convergence measures'). 0 (default): no floor (only round-off guards); impact.py sets 0.1 × the impact velocity."))
		((int, maxIterations, 30, Attr::triggerPostLoad, "'newton': largest number of Newton iterations per step (over all proximal iterations), >= 1; beyond it NLGS solves the step."))
		((int, newtonAfter, 0, Attr::triggerPostLoad, "'nlgs': a step still unsolved after this many sweeps is handed to the proximal Newton solver, started from NLGS's iterate (at most :yref:`maxIterations<MoreauJeanSolver.maxIterations>` iterations); if Newton does not converge, NLGS resumes from that iterate for the sweeps left. Semismooth Newton converges where it starts near the solution, which NLGS's first sweeps provide: on the hard steps of 100-cell impacts, replayed, 17–60 iterations solved every step that NLGS left at its 3000-sweep cap, in 0.3–0.5 of the time (docs/benchmarks.md, 'NLGS, then Newton'). Only for clusters of at most :yref:`newtonMaxBodies<MoreauJeanSolver.newtonMaxBodies>` bodies. 0 (default): never; >= 0."))
		((int, delassusEvery, 1, Attr::triggerPostLoad, "An intact interface's points keep their Delassus blocks (and the blocks' factorised forms) for this many steps before they are computed again; >= 1 (1, the default: every step). The two cells of an intact interface move together: in the flight of a 1 m/s impact a block changes by ~1e-9 of itself per step, 1e-6 over 1,300 steps. Whatever positive definite block a point's local solve uses, NLGS's fixed point is the law's exact solution at the bodies' true velocities (the block only changes how the sweeps approach it), and the step's velocities are V_free + M⁻¹Hr exactly: a kept block costs no accuracy. It is computed again whenever the interface's points or their bodies change (a rigid fragment, a cell made non-dynamic); a mass or inertia changed by a script takes effect at the next recomputation."))
		((int, newtonMaxBodies, 200, Attr::triggerPostLoad, "'nlgs' with :yref:`newtonAfter<MoreauJeanSolver.newtonAfter>`: Newton takes a step over only if no cluster of the step's problem (moving bodies joined by its points) has more bodies than this: its sparse factorisation grows faster than a sweep's cost with a cluster's size (a 1,000-cell cluster: ~0.5 s per Newton iteration, against 0.3–1.5 ms per sweep). >= 1."))
		((long, newtonSteps, 0, Attr::readonly, "'nlgs' with :yref:`newtonAfter<MoreauJeanSolver.newtonAfter>`: steps handed to Newton (each independent part of a step counted: :yref:`independentParts<MoreauJeanSolver.independentParts>`), since the engine was created."))
		((long, newtonSolvedSteps, 0, Attr::readonly, "... and of those, the steps Newton solved (the others NLGS finished)."))
		((Real, newtonRho, 1e4, Attr::triggerPostLoad, "'newton': proximal step of each point in units of its compliance, ρ_α = newtonRho / W_α,nn, > 0. Larger: fewer proximal iterations, stiffer Newton systems."))
		((Real, newtonTestRho, 1, Attr::triggerPostLoad, "'newton', and the steps handed over by :yref:`newtonAfter<MoreauJeanSolver.newtonAfter>`: the laws' natural residual by which Newton accepts a step is taken at ρ_α = newtonTestRho / W_α,nn, > 0. 1 (default): NLGS's residual test (:yref:`convergence<MoreauJeanSolver.convergence>` 'residual'), so that a step Newton accepts would pass NLGS's test. Setting it to :yref:`newtonRho<MoreauJeanSolver.newtonRho>` is the rule before 2026-12-25, more lenient the larger ρ: a point whose bodies move apart while its impulse is still d short of its cap counts for at most d / ρ_α (docs/benchmarks.md, 'Newton's proximal step, and what its test accepts')."))
		((std::string, convergence, "velocityOrResidual", Attr::triggerPostLoad, "Convergence measure of a sweep: 'velocityOrResidual' (default) — the 'velocity' iteration, stopped as soon as either its measure or the 'residual' one (tested after sweeps 1, 9, 17, ...) is below the tolerance: measured over seeds 0-2 of the default impact, 0.35 of the sweeps of 'velocity' and 15 capped steps instead of 168; 'velocity' — sqrt(Σ|W_α Δr_α|² / Σ|u_free,α|²), the relative-velocity corrections the sweep still made against the free relative velocities the impulses correct; or 'impulse' — sqrt(Σ|Δr|²/Σ|r|²), much stricter on intact particles, whose impulses are not unique (statically indeterminate) and drift along self-stress states after the motion has converged; or 'residual' — sqrt(Σ|e_α|² / Σ|u_free,α|²), e_α the natural residual of each point's law at the velocities after the sweep (zero exactly when every law holds; blind to that drift; one more pass over the points per sweep)."))
		((int, maxSweeps, 1000, Attr::triggerPostLoad, "Largest number of NLGS sweeps per step, >= 1."))
		((int, checkEvery, 1, Attr::triggerPostLoad, "NLGS: test convergence every checkEvery sweeps only (LMGC90 checks every 50), >= 1; 1: after every sweep."))
		((bool, warmStart, true, , "Start each point's impulse from its value at the previous step (same interaction and key)."))
		((int, warmStartOrder, 1, Attr::triggerPostLoad, "1: warm start from the last step's impulse; 2: points of intact interfaces start from the linear extrapolation of their last two steps' impulses (2r⁻ - r⁻⁻), projected on their caps, contacts from their last impulse (a contact's impulse rises and falls within a collision: extrapolated past its peak it would start far above the solution). Measured over seeds 0-2 of the default impact: 23 % more sweeps in total than 1 (fewer in quiet steps, many more where fragments keep colliding), so 1 is the default."))
		((std::string, sweepOrder, "forward", Attr::triggerPostLoad, "Order of the points in a sweep: 'forward' (default; measured fastest), 'alternating' (forward then backward) or 'random' (reshuffled every sweep, reproducibly)."))
		((int, domains, 1, Attr::triggerPostLoad, "'forward' sweeps: moving bodies split into this many slabs of equal work along -gravity; slab k's points are those within it and those joining it to slab k + 1. A sweep solves the even slabs' points side by side on :yref:`threads<MoreauJeanSolver.threads>` threads, then the odd slabs', then the points joining slabs further apart (:yref:`joiningPoints<MoreauJeanSolver.joiningPoints>`). The results depend on domains, not on threads; two threads need 4 slabs (measured: the main job in 0.78–0.90 of one domain's wall time, a 1,000-cell impact's first steps in 0.68 of its solver time, docs/benchmarks.md); 1: one sequential sweep, >= 1."))
		((Real, slabsShare, 0.75, Attr::triggerPostLoad, "With :yref:`domains<MoreauJeanSolver.domains>` > 1 and :yref:`independentParts<MoreauJeanSolver.independentParts>`: a step is solved in slabs only if its largest independent part holds at least this share of its points; otherwise its parts are solved side by side on the :yref:`threads<MoreauJeanSolver.threads>`, each on one domain, as with domains = 1 (an assembly of particles, or a particle broken into fragments that no longer touch). Slabs take ~0.75 of one domain's time on two threads, parts side by side about the largest part's share; slabs across an assembly of 8 impacts took 1.6–2.2 times the time of its parts side by side on one domain, in two runs (docs/benchmarks.md, 'Parts or slabs on two threads'). In [0, 1]; 0: always slabs (the rule before 2026-12-25, evening), 1: slabs only for a step that is one part. The choice depends on the problem alone: the results still depend on the domains, not on the threads. Counted in :yref:`slabSteps<MoreauJeanSolver.slabSteps>`."))
		((long, slabSteps, 0, Attr::readonly, "Steps solved in slabs (:yref:`domains<MoreauJeanSolver.domains>` > 1, :yref:`slabsShare<MoreauJeanSolver.slabsShare>`) since the engine was created."))
		((int, threads, 0, Attr::triggerPostLoad, "Threads solving the :yref:`domains<MoreauJeanSolver.domains>` side by side, or with one domain the step's :yref:`independent parts<MoreauJeanSolver.independentParts>` (the largest first; the same bits on any number of threads); 0: OpenMP's setting (yade -jN), >= 0."))
		((int, rigidAfter, 0, Attr::triggerPostLoad, "> 0: a fragment (cells joined by intact interfaces, at least two) none of whose cells has seen an interface or point fail for rigidAfter steps, once at least one has, moves as one rigid body: its momentum is kept, its inner contact problem is not solved, its intact interfaces can no longer fail, and the contacts of failed interfaces between its cells are not recomputed (:yref:`Ig2_Polyhedra_Polyhedra_CellContactGeom`; intact interfaces' points are, cheaply). The kinetic energy of its cells' relative motion when it becomes rigid is dissipated (collisionCells). An intact particle that never failed stays free (unless :yref:`rigidAfterUnbroken<MoreauJeanSolver.rigidAfterUnbroken>`). A cell wedged between two cells of another fragment (contact normals more than 120° apart) joins their fragments into one rigid body, or keeps both free. 0 (default): every cell moves on its own, >= 0."))
		((bool, rigidAfterUnbroken, false, , "With :yref:`rigidAfter<MoreauJeanSolver.rigidAfter>`: a fragment none of whose cells ever saw a failure counts from the engine's first step (:yref:`firstStep<MoreauJeanSolver.firstStep>`) instead of staying free, so that a particle that an impact did not break flies as one rigid body too. For a scene loaded once (an impact: impact.py sets it with --rigid-after); not for a particle loaded slowly later, which a rigid fragment would never let fail (a contact slower than the wake speed does not free it)."))
		((long, firstStep, -1, Attr::readonly, "Iteration of the engine's first step (-1: not run yet); :yref:`rigidAfterUnbroken<MoreauJeanSolver.rigidAfterUnbroken>` counts from it."))
		((Real, rigidWakeSpeed, 0.05, Attr::triggerPostLoad, "A rigid fragment (:yref:`rigidAfter<MoreauJeanSolver.rigidAfter>`) one of whose contacts with another body (a cell outside it, a plane) touches within the next step at a relative speed (normal and tangential) above this [m/s] moves on its own cells in that step, and with :yref:`rigidWakeRestarts<MoreauJeanSolver.rigidWakeRestarts>` for rigidAfter steps after it (a collision can break a quiet fragment; a spinning one landing fails in shear), >= 0."))
		((bool, rigidWakeRestarts, false, , "With :yref:`rigidAfter<MoreauJeanSolver.rigidAfter>`: a wake (:yref:`rigidWakeSpeed<MoreauJeanSolver.rigidWakeSpeed>`) restarts the count like a failure, so that a fragment that collided stays on its own cells for rigidAfter steps after the collision's last closing contact (the cells of a colliding cluster dissipate inside it, a rigid fragment only at its outer contacts). False (default): it is freed for the closing contact's step only."))
		((std::vector<int>, lastWakeIter, , Attr::readonly, "With :yref:`rigidWakeRestarts<MoreauJeanSolver.rigidWakeRestarts>`: iteration of the last wake of each body id's fragment (-1: none)."))
		((bool, independentParts, true, , "'nlgs': the step's problem solved part by part, a part being the points joined through the moving bodies they act on (a fixed body such as the plane joins nothing): two particles of an assembly, or fragments that no longer touch, each stop at the tolerance on their own measure, and a part's solution is, to the bit, the one it would have alone in the scene. Solved together (False, the rule until 2026-12-25), every sweep visits every part until their summed measure is below the tolerance: an assembly of four 100-cell impacts took 2.3 times their four separate runs (docs/benchmarks.md, 'Independent parts'). Counted in :yref:`nParts<MoreauJeanSolver.nParts>`."))
		((bool, rigidIntact, true, , "Solve an intact fragment (cells joined by intact interfaces, at least two, none failed inside it, every one with G_fn, G_ft > 0) as one rigid body, then check it. A rigid motion keeps every inner point's opening and slip Δ, so a point that has opened or slipped (reversible reading) carries exactly its cap there, pulling back along -Δ; the rest of the inner impulses (closed normals, unslipped tangents: all of them in the plastic reading), those of least weighted norm (Σ|ρ|²/s_α) that make every cell follow that motion, must lie strictly inside their caps. Accepted, the rigid motion and those impulses are a solution of the full step (every inner point's law holds with its Δ unchanged): the same model, solved on a few outer points. Refused (a collision, a load beyond some point's strength, cells moving inside the fragment), the step is solved again with that fragment's cells free; a fragment refused in a row is tried again after 1, 2, 4, … steps, then every 256 (an impact's self-stressed fragments are refused at every try: at 1 m/s 330 tries every 16 steps cost 5 % of the run). Unlike :yref:`rigidAfter<MoreauJeanSolver.rigidAfter>` no approximation: it applies to a particle before and without fracture (resting, in flight, very strong) and to the fragments after it. On by default; False: every cell on its own. Counted in :yref:`rigidChecks<MoreauJeanSolver.rigidChecks>`, :yref:`rigidRefused<MoreauJeanSolver.rigidRefused>`."))
		((long, rigidChecks, 0, Attr::readonly, "Rigid-body checks of intact fragments (:yref:`rigidIntact<MoreauJeanSolver.rigidIntact>`) since the engine was created."))
		((long, rigidRefused, 0, Attr::readonly, "Checks refused (the step then solved again with those cells free) since the engine was created."))
		((long, rigidFactorizations, 0, Attr::readonly, "Sparse factorisations of checked fragments' inner problems since the engine was created (one per fragment while it stays rigid)."))
		((std::vector<int>, rigidOf, , Attr::readonly, "Rigid fragment of each body id in the last step (-1: moving on its own); see :yref:`rigidAfter<MoreauJeanSolver.rigidAfter>`."))
		((int, rigidCells, 0, Attr::readonly, "Cells that moved in rigid fragments in the last step."))
		((std::vector<int>, lastFailureIter, , Attr::readonly, "Iteration of the last failure of an interface or point of each body id (-1: none)."))
		((int, nParts, 1, Attr::readonly, "Independent parts of the last step's problem solved one after the other (:yref:`independentParts<MoreauJeanSolver.independentParts>`; 1: solved as one)."))
		((long, partsReused, 0, Attr::readonly, "Parts not solved again when a refused rigid check (:yref:`rigidIntact<MoreauJeanSolver.rigidIntact>`) made the engine solve a step once more: posed unchanged (another particle, another fragment), they keep the solution they had, to the bit. Since the engine was created."))
		((int, joiningPoints, 0, Attr::readonly, "Points joining domains two or more slabs apart in the last step (solved after the domains, on one thread)."))
		((std::string, sweepFrom, "gravity", Attr::triggerPostLoad, "Base order of the points in a forward sweep: 'gravity' (from the lowest point up, along -gravity; +z without gravity) or 'stored' (interaction order)."))
		((int, compressionPasses, 0, Attr::triggerPostLoad, "NLGS (sequential sweeps): after each sweep, this many passes more over the points it left carrying compression — cohesionless contacts (the plane's, failed interfaces') and intact points whose normal is not at its tension cap — in the sweep's order. An impact's load path runs through them, while most of a fragmenting particle's intact points sit at their tension cap. 1: 0.73–0.89 of the solve time on the hard steps of six impacts, replayed (build/bcm_solve_problem), but each sweep costs up to 1.5× where nearly every point carries compression (fragments resting on the plane), and over whole impacts its gain was lost in their chaotic paths (docs/benchmarks.md); 0 (default): plain sweeps. In [0, 100]; not applied with :yref:`domains<MoreauJeanSolver.domains>` > 1."))
		((int, andersonDepth, 6, , "> 0: Anderson acceleration of the NLGS sweep map, combining the last andersonDepth sweeps so as to minimise the combined change (restarted when the residual grows by more than andersonRestart; the last iterate is always a plain sweep's, so impulses stay admissible); 0: plain NLGS. Measured on a 100-cell particle: resting 282 -> 5 sweeps per step, 6 m/s impact 595 -> 326."))
		((Real, andersonRestart, 1.02, Attr::triggerPostLoad, ">= 1: Anderson's memory is dropped when a sweep's measure exceeds the last sweep's by more than this factor. Combined iterates are not monotone: with 1 (every rise restarts it, the rule before 2026-12-18) a stalled step could restart on every other sweep for thousands of sweeps. 1.02 on 241 hard steps of seven impacts, replayed: 0.92 of the sweeps, 4 steps at the sweep cap instead of 9; the default impact's step 12 converges in 0.7 thousand sweeps instead of 7.8 (docs/benchmarks.md)."))
		((Real, relaxation, 1, Attr::triggerPostLoad, "Relaxation ω of the impulse update r ← r + ω(r_local - r), in (0, 2)."))
		((int, sweeps, 0, Attr::readonly, "NLGS sweeps of the last step."))
		((bool, recordHistory, false, , "Keep the NLGS convergence history of each step in :yref:`history<MoreauJeanSolver.history>` and :yref:`lawHistory<MoreauJeanSolver.lawHistory>` (a diagnostic: why a step needs many sweeps)."))
		((std::string, dumpFile, "", , "Non-empty: the contact problem of every NLGS step that needs more than :yref:`dumpSweepsAbove<MoreauJeanSolver.dumpSweepsAbove>` sweeps is written to dumpFile.<iteration> as posed (free velocities, warm start, settings), to be solved again without YADE by build/bcm_solve_problem (docs/solver.md)."))
		((int, dumpSweepsAbove, 1000, , "See :yref:`dumpFile<MoreauJeanSolver.dumpFile>`."))
		((std::vector<Real>, history, , Attr::readonly, "With :yref:`recordHistory<MoreauJeanSolver.recordHistory>`: the convergence measure after each NLGS sweep of the last step (of its last solve, if a rigid fragment's check made it solve again)."))
		((std::vector<Real>, lawHistory, , Attr::readonly, "With :yref:`recordHistory<MoreauJeanSolver.recordHistory>`: the laws' RMS residual (convergence='velocityOrResidual') after each sweep where it was tested, -1 after the others."))
		((int, newtonIterations, 0, Attr::readonly, "'newton': Newton iterations of the last step."))
		((int, outerIterations, 0, Attr::readonly, "'newton': proximal iterations of the last step."))
		((long, totalNewtonIterations, 0, Attr::readonly, "'newton': Newton iterations since the engine was created."))
		((long, fallbackSteps, 0, Attr::readonly, "'newton': steps that Newton did not converge and NLGS solved."))
		((long, totalFactorizations, 0, Attr::readonly, "'newton': sparse Cholesky factorisations since the engine was created."))
		((long, totalLinearIterations, 0, Attr::readonly, "'newton': preconditioned conjugate-gradient iterations since the engine was created."))
		((Real, residual, 0, Attr::readonly, "Final residual of the last step (of the solver that decided it: Newton, or NLGS)."))
		((bool, converged, true, Attr::readonly, "Whether the last step's solve reached the tolerance."))
		((long, totalSweeps, 0, Attr::readonly, "NLGS sweeps since the engine was created."))
		((long, totalUpdates, 0, Attr::readonly, "Local point solves (NLGS) or point evaluations (Newton) since the engine was created."))
		((long, unconvergedSteps, 0, Attr::readonly, "Steps that ended at maxSweeps (or maxIterations) above the tolerance."))
		((Real, solveTime, 0, Attr::readonly, "Wall time spent in the solver proper [s] (for benchmarks)."))
		((Real, newtonTime, 0, Attr::readonly, "The part of :yref:`solveTime<MoreauJeanSolver.solveTime>` spent in Newton's solves [s] (solver 'newton', or steps handed over by :yref:`newtonAfter<MoreauJeanSolver.newtonAfter>`): the rest is NLGS's, so that NLGS's cost per point update is (solveTime - newtonTime) / (totalUpdates - newtonUpdates)."))
		((long, newtonUpdates, 0, Attr::readonly, "The part of :yref:`totalUpdates<MoreauJeanSolver.totalUpdates>` that are Newton's point evaluations."))
		((Real, setupTime, 0, Attr::readonly, "Wall time spent posing the steps' contact problems [s]: each point's Delassus block and its factorised form, shift, caps and warm start, and the sweep order (for benchmarks; with solveTime, lawTime and the rest of the engine's time, the share of each phase)."))
		((Real, lawTime, 0, Attr::readonly, "Wall time spent after the solve on the laws' state (openings, slips), the energy terms and the interfaces' failure [s] (for benchmarks)."))
		((int, nPoints, 0, Attr::readonly, "Contact points in the last step's problem."))
		((int, keptBlocks, 0, Attr::readonly, "Points of the last step's problem whose Delassus block was kept from an earlier step (:yref:`delassusEvery<MoreauJeanSolver.delassusEvery>`)."))
		((int, nStuck, 0, Attr::readonly, "Intact interface points closed and stuck after the last step."))
		((int, nAtThreshold, 0, Attr::readonly, "Intact interface points open or slipping after the last step."))
		((int, nClosed, 0, Attr::readonly, "Cohesionless points pushing (r_n > 0) in the last step."))
		((int, nOpen, 0, Attr::readonly, "Cohesionless points not pushing in the last step."))
		((int, nFailed, 0, Attr::readonly, "Interfaces failed so far."))
		((int, nFailedLastStep, 0, Attr::readonly, "Interfaces that failed in the last step."))
		((int, nFailedPoints, 0, Attr::readonly, "Points that failed on their own so far (per-point failure, :yref:`BondedInterfacePhys.pointFailure`)."))
		((Real, failedArea, 0, Attr::readonly, "Total area of failed interfaces s [m²] (per-point failure: the failed points' shares)."))
		((Real, paperFractureEnergy, 0, Attr::readonly, "Σ s·G_f over failed interfaces, or failed points' shares (G_fn or G_ft after the failure mode) [J]: W_f as the paper defines it."))
		((std::vector<int>, fragmentOf, , Attr::readonly, "Fragment label of each body id (-1: not a cell joined by interfaces): connected components through intact interfaces, labelled by their smallest body id's rank; recomputed on steps where interfaces fail."))
		((Real, collisionStep, 0, , "> 0: the longest step in which a collision is solved [s] (set by :yref:`FlightTimeStepper`): a longer step whose problem has a cohesionless point that can close within it is shortened to collisionStep before it is solved. 0: steps are never shortened."))
		((bool, touching, true, Attr::readonly, "Whether the last step's problem had a cohesionless point (contact, failed interface or point, plane) or an interface failed in it; true before the first step. :yref:`FlightTimeStepper` makes the step after one with touching false longer."))
		((Real, freeFragmentExchange, 0, Attr::readonly, "Energy taken from the motion so far inside fragments that touched no other fragment and no plane in that step (in flight): all of their intact interfaces' share of the collision, stored and plastic terms, and the collision share of their cracks' contacts [J]. impact.py's quiet criterion leaves it out: a flying fragment's self-stressed interfaces are not a contact."))
		((bool, fragmentsTouch, true, Attr::readonly, "Whether in the last step's problem a cohesionless point joined two fragments (:yref:`fragmentOf<MoreauJeanSolver.fragmentOf>`), or a fragment and a body that is not a cell (the plane), or an interface failed; true before the first step. False while every fragment flies free, the cracks inside a fragment not counted: impact.py's end in flight waits for 20 steps of it."))
		((long, longSteps, 0, Attr::readonly, "Steps longer than :yref:`collisionStep<MoreauJeanSolver.collisionStep>` since the engine was created (0 while it is 0)."))
		((long, shortenedSteps, 0, Attr::readonly, "Steps shortened to :yref:`collisionStep<MoreauJeanSolver.collisionStep>` because their problem had a cohesionless point, since the engine was created."))
		((Real, maxPenetration, 0, Attr::readonly, "Largest penetration of a cohesionless point seen at the start of a step [m]."))
		((int, kineticIx, -1, Attr::hidden | Attr::noSave, "energy index")) ((int, gravIx, -1, Attr::hidden | Attr::noSave, "energy index"))
		((int, forceIx, -1, Attr::hidden | Attr::noSave, "energy index")) ((int, storedIx, -1, Attr::hidden | Attr::noSave, "energy index"))
		((int, fractureIx, -1, Attr::hidden | Attr::noSave, "energy index")) ((int, frictionPlaneIx, -1, Attr::hidden | Attr::noSave, "energy index"))
		((int, frictionCellsIx, -1, Attr::hidden | Attr::noSave, "energy index")) ((int, collisionPlaneIx, -1, Attr::hidden | Attr::noSave, "energy index"))
		((int, collisionCellsIx, -1, Attr::hidden | Attr::noSave, "energy index")) ((int, rotationIx, -1, Attr::hidden | Attr::noSave, "energy index"))
		((int, imposedIx, -1, Attr::hidden | Attr::noSave, "energy index")) ((int, plasticIx, -1, Attr::hidden | Attr::noSave, "energy index"))
		,
		/* ctor */
		,
		/* py */
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(MoreauJeanSolver);

} // namespace yade
