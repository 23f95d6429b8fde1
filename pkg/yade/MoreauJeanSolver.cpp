#include "MoreauJeanSolver.hpp"
#include "CellContactGeom.hpp"
#include "CellContactPhys.hpp"
#include "common/DisjointSets.hpp"
#include "common/Validation.hpp"
#include "law/InterfaceLaw.hpp"
#include "solver/IndependentParts.hpp"
#include "solver/InnerImpulses.hpp"
#include "solver/Nlgs.hpp"
#include "solver/ProblemFile.hpp"
#include "solver/ProximalNewton.hpp"
#include "solver/RigidAggregate.hpp"
#include <core/Body.hpp>
#include <core/BodyContainer.hpp>
#include <core/Interaction.hpp>
#include <core/InteractionContainer.hpp>
#include <core/Scene.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <stdexcept>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace yade {

YADE_PLUGIN((MoreauJeanSolver));

using bcm::solver::BodyDofs;
using bcm::solver::Point;

struct MoreauJeanSolver::StepEnergy {
	Real kinetic = 0, gravity = 0, force = 0, stored = 0, plastic = 0, fracture = 0, rotation = 0, imposed = 0;
	// dissipation where it happens: at the plane, or between cells (failed interfaces, new contacts, intact points)
	Real frictionPlane = 0, frictionCells = 0, collisionPlane = 0, collisionCells = 0;
	Real dissipated() const { return frictionPlane + frictionCells + collisionPlane + collisionCells; }
};

void MoreauJeanSolver::postLoad(MoreauJeanSolver&)
{
	try {
		validate();
	} catch (const std::invalid_argument&) {
		// a rejected assignment from Python must not stay in the engine
		theta       = lastValid.theta;
		tolerance   = lastValid.tolerance;
		maxSweeps   = lastValid.maxSweeps;
		relaxation  = lastValid.relaxation;
		sweepOrder  = lastValid.sweepOrder;
		convergence = lastValid.convergence;
		sweepFrom   = lastValid.sweepFrom;
		solver      = lastValid.solver;
		newtonRho   = lastValid.newtonRho;
		newtonTestRho = lastValid.newtonTestRho;
		maxIterations = lastValid.maxIterations;
		checkEvery    = lastValid.checkEvery;
		warmStartOrder = lastValid.warmStartOrder;
		domains        = lastValid.domains;
		threads        = lastValid.threads;
		rigidAfter     = lastValid.rigidAfter;
		rigidWakeSpeed = lastValid.rigidWakeSpeed;
		compressionPasses = lastValid.compressionPasses;
		velocityFloor     = lastValid.velocityFloor;
		andersonRestart   = lastValid.andersonRestart;
		flightTolerance   = lastValid.flightTolerance;
		newtonAfter       = lastValid.newtonAfter;
		newtonMaxBodies   = lastValid.newtonMaxBodies;
		delassusEvery     = lastValid.delassusEvery;
		impactTolerance   = lastValid.impactTolerance;
		impactSteps       = lastValid.impactSteps;
		slabsShare        = lastValid.slabsShare;
		throw;
	}
	lastValid = Settings { theta, tolerance, maxSweeps, relaxation, sweepOrder, convergence, sweepFrom, solver, newtonRho, newtonTestRho, maxIterations, checkEvery, warmStartOrder, domains, threads, rigidAfter, rigidWakeSpeed, compressionPasses, velocityFloor, andersonRestart, flightTolerance, newtonAfter, newtonMaxBodies, delassusEvery, impactTolerance, impactSteps, slabsShare };
}

void MoreauJeanSolver::validate() const
{
	using bcm::Range;
	bcm::requireInRange("MoreauJeanSolver.theta", theta, Range { 0, 1, true, false }, "θ");
	bcm::requireInRange("MoreauJeanSolver.tolerance", tolerance, Range::positive(), "NLGS tolerance");
	bcm::requireInRange("MoreauJeanSolver.maxSweeps", maxSweeps, Range { 1, 1e9, false, false }, "largest number of sweeps");
	bcm::requireInRange("MoreauJeanSolver.relaxation", relaxation, Range { 0, 2, true, true }, "relaxation");
	bcm::requireInRange("MoreauJeanSolver.maxIterations", maxIterations, Range { 1, 1e9, false, false }, "largest number of Newton iterations");
	bcm::requireInRange("MoreauJeanSolver.newtonRho", newtonRho, Range { 0, 1e12, true, false }, "proximal step");
	bcm::requireInRange("MoreauJeanSolver.newtonTestRho", newtonTestRho, Range { 0, 1e12, true, false }, "proximal step of Newton's acceptance test");
	bcm::requireInRange("MoreauJeanSolver.warmStartOrder", warmStartOrder, Range { 1, 2, false, false }, "order of the warm start");
	bcm::requireInRange("MoreauJeanSolver.checkEvery", checkEvery, Range { 1, 1e9, false, false }, "sweeps between convergence checks");
	bcm::requireInRange("MoreauJeanSolver.compressionPasses", compressionPasses, Range { 0, 100, false, false }, "passes over the points carrying compression after each sweep");
	bcm::requireInRange("MoreauJeanSolver.newtonAfter", newtonAfter, Range { 0, 1e9, false, false }, "NLGS sweeps before Newton takes an unsolved step over (0: never)");
	bcm::requireInRange("MoreauJeanSolver.newtonMaxBodies", newtonMaxBodies, Range { 1, 1e9, false, false }, "largest cluster Newton takes over");
	bcm::requireInRange("MoreauJeanSolver.delassusEvery", delassusEvery, Range { 1, 1e9, false, false }, "steps an intact interface keeps its Delassus blocks");
	bcm::requireInRange("MoreauJeanSolver.flightTolerance", flightTolerance, Range::nonNegative(), "tolerance of steps without cohesionless points (0: tolerance)");
	bcm::requireInRange("MoreauJeanSolver.impactTolerance", impactTolerance, Range::nonNegative(), "tolerance of the first impactSteps steps (0: tolerance)");
	bcm::requireInRange("MoreauJeanSolver.impactSteps", impactSteps, Range { 0, 1e9, false, false }, "steps solved to impactTolerance");
	bcm::requireInRange("MoreauJeanSolver.slabsShare", slabsShare, Range::closed(0, 1), "share of a step's points its largest independent part needs for slabs");
	bcm::requireInRange("MoreauJeanSolver.velocityFloor", velocityFloor, Range::nonNegative(), "least reference velocity of the convergence measures [m/s]");
	bcm::requireInRange("MoreauJeanSolver.andersonRestart", andersonRestart, Range { 1, std::numeric_limits<double>::infinity(), false, true }, "growth of the measure that restarts Anderson's memory");
	if (solver != "newton" && solver != "nlgs")
		throw std::invalid_argument("MoreauJeanSolver.solver = '" + solver + "' is invalid: must be 'newton' or 'nlgs'");
	if (sweepOrder != "forward" && sweepOrder != "alternating" && sweepOrder != "random")
		throw std::invalid_argument("MoreauJeanSolver.sweepOrder = '" + sweepOrder + "' is invalid: must be 'forward', 'alternating' or 'random'");
	bcm::requireInRange("MoreauJeanSolver.domains", domains, Range { 1, 1024, false, false }, "number of domains of the forward sweeps");
	bcm::requireInRange("MoreauJeanSolver.threads", threads, Range { 0, 1024, false, false }, "threads solving the domains (0: OpenMP's setting, yade -jN)");
	bcm::requireInRange("MoreauJeanSolver.rigidWakeSpeed", rigidWakeSpeed, Range::nonNegative(), "approach speed that frees a rigid fragment [m/s]");
	bcm::requireInRange("MoreauJeanSolver.collisionStep", collisionStep, Range::nonNegative(), "longest step of a collision [s] (0: never shortened)");
	bcm::requireInRange("MoreauJeanSolver.rigidAfter", rigidAfter, Range { 0, 1e9, false, false }, "steps without failure before a fragment moves as one rigid body (0: never)");
	if (convergence != "velocity" && convergence != "impulse" && convergence != "residual" && convergence != "velocityOrResidual")
		throw std::invalid_argument("MoreauJeanSolver.convergence = '" + convergence
		                            + "' is invalid: must be 'velocity', 'impulse', 'residual' or 'velocityOrResidual'");
	if (sweepFrom != "gravity" && sweepFrom != "stored")
		throw std::invalid_argument("MoreauJeanSolver.sweepFrom = '" + sweepFrom + "' is invalid: must be 'gravity' or 'stored'");
}

namespace {
	using bcm::law::Mat3;
	using bcm::law::Vec3;

	int availableThreads()
	{
#ifdef _OPENMP
		return omp_get_max_threads();
#else
		return 1;
#endif
	}

	// Per-body data of one step.
	struct BodyStep {
		bool     moves = false;  // dynamic, or prescribed velocity
		bool     dynamic = false;
		bool     rotationBlocked = false;
		Real     mass = 0;
		Mat3     inertia = Mat3::Zero(); // world frame, at the start of the step
		Vector3r v0, w0;                 // velocities at the start of the step
		Vector3r vFree, wFree;
	};

	// Inverse of the world inertia restricted to the free rotation axes (blocked axes: rows/cols 0).
	Mat3 restrictedInverse(const Mat3& I, unsigned blocked)
	{
		int free[3], n = 0;
		for (int k = 0; k < 3; ++k)
			if (!(blocked & State::axisDOF(k, true))) free[n++] = k;
		Mat3 out = Mat3::Zero();
		if (n == 3) return I.inverse();
		if (n == 2) {
			Eigen::Matrix2d s;
			s << I(free[0], free[0]), I(free[0], free[1]), I(free[1], free[0]), I(free[1], free[1]);
			const Eigen::Matrix2d inv = s.inverse();
			for (int a = 0; a < 2; ++a)
				for (int b = 0; b < 2; ++b) out(free[a], free[b]) = inv(a, b);
		} else if (n == 1) out(free[0], free[0]) = 1 / I(free[0], free[0]);
		return out;
	}

	Real kineticEnergy(const BodyStep& s, const Vector3r& v, const Vector3r& w) { return 0.5 * s.mass * v.squaredNorm() + 0.5 * w.dot(s.inertia * w); }

	Mat3 frameOf(const CellContactGeom& g)
	{
		Mat3 f;
		f.col(0) = g.normal;
		f.col(1) = g.tangent;
		f.col(2) = g.normal.cross(g.tangent);
		return f;
	}

	// Where an interaction's points sit in the point list.
	struct Group {
		CellContactGeom*     geom;
		CellContactPhys*     phys;
		BondedInterfacePhys* bonded; // non-null while the interface is intact
		bool                 plane;  // a cell-plane contact (where its dissipation is booked)
		size_t               first, count;
		std::vector<int>     keys;
		Body::id_t           id1, id2;
	};

	// A fragment moving as one rigid body this step: one more entry of the solver's bodies, after the scene's.
	struct RigidFragment {
		std::vector<Body::id_t>           ids;
		std::vector<bcm::solver::Member>  members; // at the start of the step
		bcm::solver::RigidAggregate       body;
		bcm::solver::Twist                start;   // the rigid motion of the members' start velocities (θ-method's v⁻)
		bool                              checked = false; // rigidIntact: its motion is checked against its inner points' laws
	};

	// An intact interface inside a checked rigid fragment.
	struct InnerInterface {
		size_t               fragment;
		CellContactGeom*     geom;
		BondedInterfacePhys* phys;
		Body::id_t           id1, id2;
	};

	// A failed interface inside a checked rigid fragment.  Its points are Signorini–Coulomb points whose gap the law
	// does not push out (its shift is max(g, 0)/h, with restitution e_n min(u⁻_n, 0) added): at u = 0 an impulse 0 is
	// their law, unless restitution makes the shift negative (the cells must part).
	struct Crack {
		size_t           fragment;
		CellContactGeom* geom;
		CellContactPhys* phys;
		bool             still; // a rigid motion (u = 0) with r = 0 satisfies its law
	};

	// The law's view of point k of an intact interface.
	bcm::law::CohesivePoint cohesivePoint(const CellContactGeom& geom, const BondedInterfacePhys& phys, size_t k)
	{
		bcm::law::CohesivePoint q;
		q.area    = geom.weights[k];
		q.opening = phys.openings[k];
		q.slip    = phys.slips[k];
		return q;
	}

	bcm::law::InterfaceParameters parametersOf(const BondedInterfacePhys& phys) { return { phys.Cn, phys.Ct, phys.Gfn, phys.Gft }; }

	bcm::law::Reading readingOf(const BondedInterfacePhys& phys) { return phys.plastic ? bcm::law::Reading::Plastic : bcm::law::Reading::Reversible; }

	// rigidIntact: is each checked fragment's rigid motion a solution of the full step?  Its members need from the
	// inner points their momentum change less what the outer points gave them; opened or slipped components carry
	// their caps, cracks nothing, and the rest's impulses of least weighted norm that do it (in the frame of its
	// first member, where the factorised problem stays valid while it moves rigidly) must lie strictly inside their
	// caps.  Returns the refused fragments; the accepted ones' interfaces keep those impulses (the warm start of a
	// later free step).
	using InnerFactors = std::map<std::vector<int>, std::shared_ptr<bcm::solver::InnerImpulses>>;
	std::vector<size_t> checkRigidFragments(const std::vector<RigidFragment>& rigid, const std::vector<InnerInterface>& inner, const std::vector<Crack>& cracks, const std::vector<Group>& groups,
	                                        const std::vector<Point>& points, const std::vector<BodyDofs>& dofs, const std::vector<BodyStep>& steps,
	                                        const std::vector<int>& solverIndex, const BodyContainer& bodies, Real h, InnerFactors& factors, long& checks, long& factorizations)
	{
		const size_t        nb = steps.size();
		std::vector<size_t> refused;
		InnerFactors        kept; // only the fragments still rigid keep their factorisation
		std::vector<int>    memberOf(nb, -1); // body id -> its index among fragment k's members (only theirs are read)
		for (size_t k = 0; k < rigid.size(); ++k) {
			if (!rigid[k].checked) continue;
			++checks;
			const RigidFragment&        f = rigid[k];
			for (size_t m = 0; m < f.ids.size(); ++m) memberOf[size_t(f.ids[m])] = int(m);
			const Mat3                  toFrame = bodies[f.ids[0]]->state->ori.toRotationMatrix().transpose();
			auto                        pos     = [&](Body::id_t id) -> const Vector3r& { return bodies[id]->state->pos; };
			// what the inner points must give each member
			std::vector<bcm::solver::MemberLoad> loads(f.ids.size());
			for (size_t m = 0; m < f.ids.size(); ++m) {
				const Body::id_t id = f.ids[m];
				const BodyStep&  s  = steps[id];
				loads[m].force      = s.mass * (dofs[id].v - s.vFree);
				loads[m].moment     = s.inertia * (dofs[id].w - s.wFree);
			}
			for (const Group& g : groups)
				for (int side = 0; side < 2; ++side) {
					const Body::id_t id = side == 0 ? g.id1 : g.id2;
					if (solverIndex[id] != int(nb + k)) continue;
					const int m = memberOf[size_t(id)];
					for (size_t j = g.first; j < g.first + g.count; ++j) {
						const Point&   p      = points[j];
						const Vector3r onBody = (side == 0 ? -1. : 1.) * (p.frame * p.r);
						const Vector3r x      = f.body.centre + (side == 0 ? p.ra : p.rb);
						loads[size_t(m)].force -= onBody;
						loads[size_t(m)].moment -= (x - pos(id)).cross(onBody);
					}
				}
			for (auto& l : loads) {
				l.force  = toFrame * l.force;
				l.moment = toFrame * l.moment;
			}
			// A point that has opened or slipped (reversible reading) keeps its Δ under a rigid motion, so its law has
			// it carry exactly its cap there, pulling back along -Δ: that part of its impulse is fixed, and only the
			// rest (a closed normal, an unslipped tangent) is solved for and checked.
			std::vector<bcm::solver::InnerPoint> pts;
			std::vector<Vec3>                    fixed; // in the fragment's frame
			struct Cap {
				Mat3 frame;
				Real tension, shear;
				bool normalFree, tangentFree;
			};
			std::vector<Cap> caps;
			for (const InnerInterface& i : inner) {
				if (i.fragment != k) continue;
				const Mat3                          frame = toFrame * frameOf(*i.geom);
				const bcm::law::InterfaceParameters par   = parametersOf(*i.phys);
				const bcm::law::Reading             reading = readingOf(*i.phys);
				for (size_t q = 0; q < i.geom->points1.size(); ++q) {
					const Vector3r&               x = i.geom->points1[q];
					const bcm::law::CohesivePoint c = cohesivePoint(*i.geom, *i.phys, q);
					Cap cap { frame, bcm::law::tensionCap(par, c, h), bcm::law::shearCap(par, c, h), !bcm::law::normalHeld(c, reading),
						      !bcm::law::tangentHeld(c, reading) };
					Vec3 held = Vec3::Zero();
					if (!cap.normalFree) held[0] = -cap.tension;
					if (!cap.tangentFree) held.tail<2>() = -cap.shear * c.slip.normalized();
					const Vec3 w(cap.normalFree ? c.area : 0., cap.tangentFree ? c.area : 0., cap.tangentFree ? c.area : 0.);
					pts.push_back({ memberOf[size_t(i.id1)], memberOf[size_t(i.id2)], toFrame * (x - pos(i.id1)), toFrame * (x - pos(i.id2)),
					                frame * w.asDiagonal() * frame.transpose() });
					fixed.push_back(frame * held);
					caps.push_back(cap);
				}
			}
			{
				const auto held = bcm::solver::loadsOf(int(f.ids.size()), pts, fixed);
				for (size_t m = 0; m < loads.size(); ++m) {
					loads[m].force -= held[m].force;
					loads[m].moment -= held[m].moment;
				}
			}
			auto& factor = factors[f.ids];
			Real arm = 0;
			for (const auto& p : pts) arm = std::max({ arm, p.ra.norm(), p.rb.norm() });
			auto solved = [&](bool refactor) -> std::vector<Vec3> {
				if (refactor || !factor) {
					factor = std::make_shared<bcm::solver::InnerImpulses>();
					++factorizations;
					if (!factor->factorize(int(f.ids.size()), pts)) return {};
				}
				std::vector<Vec3> rho = factor->solve(pts, loads);
				// the factorised lever arms may have drifted from these (a free step in between): check H ρ
				const auto back  = bcm::solver::loadsOf(int(f.ids.size()), pts, rho);
				Real       scale = 0, error = 0;
				for (size_t q = 0; q < pts.size(); ++q) scale = std::max(scale, 1e-3 * caps[q].tension);
				for (size_t m = 0; m < loads.size(); ++m) scale = std::max({ scale, loads[m].force.norm(), loads[m].moment.norm() / arm });
				for (size_t m = 0; m < loads.size(); ++m)
					error = std::max({ error, (back[m].force - loads[m].force).norm(), (back[m].moment - loads[m].moment).norm() / arm });
				return error <= 1e-9 * scale ? rho : std::vector<Vec3>();
			};
			std::vector<Vec3> rho = factor && factor->factorized() ? solved(false) : std::vector<Vec3>();
			if (rho.empty()) rho = solved(true);
			bool inside = !rho.empty();
			for (const Crack& c : cracks) inside &= c.fragment != k || c.still;
			std::vector<Vec3> local(pts.size());
			for (size_t q = 0; inside && q < pts.size(); ++q) {
				local[q] = caps[q].frame.transpose() * (rho[q] + fixed[q]);
				inside   = (!caps[q].normalFree || !bcm::law::atTensionCap(local[q], caps[q].tension))
				         && (!caps[q].tangentFree || !bcm::law::atShearCap(local[q], caps[q].shear));
			}
			if (!inside) {
				refused.push_back(k);
				continue;
			}
			kept[f.ids] = factor;
			for (const Crack& c : cracks)
				if (c.fragment == k) {
					c.phys->impulses.assign(c.geom->points1.size(), Vector3r::Zero());
					c.phys->impulseKeys = c.geom->keys;
					c.phys->olderImpulses.clear();
				}
			size_t q    = 0;
			for (const InnerInterface& i : inner) {
				if (i.fragment != k) continue;
				i.phys->impulses.clear();
				i.phys->impulseKeys.clear();
				i.phys->olderImpulses.clear();
				for (size_t j = 0; j < i.geom->points1.size(); ++j, ++q) {
					i.phys->impulses.push_back(local[q]);
					i.phys->impulseKeys.push_back(i.geom->keys[j]);
				}
			}
		}
		if (refused.empty()) factors = std::move(kept);
		return refused;
	}

	// The points' indices by increasing height, ties by index: what a stable sort by height gives, from `order` as a
	// start when it holds as many points (the last step's order: nearly sorted, an insertion sort is then a pass over
	// it, where a full sort cost ~0.1 ms per step), else, or when the start is far off, by a full sort.  The result is
	// the one order of that total order, whatever the start.
	void sortByHeight(const std::vector<Real>& height, std::vector<size_t>& order)
	{
		auto below = [&](size_t x, size_t y) { return height[x] < height[y] || (height[x] == height[y] && x < y); };
		const size_t n = height.size();
		if (order.size() == n) {
			size_t moves = 0;
			for (size_t i = 1; i < n && moves <= 8 * n; ++i)
				for (size_t j = i; j > 0 && below(order[j], order[j - 1]); --j, ++moves) std::swap(order[j], order[j - 1]);
			if (moves <= 8 * n) return;
		}
		order.resize(n);
		std::iota(order.begin(), order.end(), 0);
		std::sort(order.begin(), order.end(), below);
	}

	// The most moving bodies joined into one cluster by the problem's points (fixed bodies join nothing).
	int largestCluster(const std::vector<Point>& points, const std::vector<BodyDofs>& dofs)
	{
		bcm::DisjointSets sets(dofs.size());
		for (const Point& p : points)
			if (!dofs[size_t(p.a)].fixed && !dofs[size_t(p.b)].fixed) sets.unite(p.a, p.b);
		std::vector<int> size(dofs.size(), 0);
		int              largest = 0;
		for (size_t i = 0; i < dofs.size(); ++i)
			if (!dofs[i].fixed) largest = std::max(largest, ++size[size_t(sets.find(int(i)))]);
		return largest;
	}

	// Newton from the points' impulses and the free velocities in `dofs`; if it does not converge, NLGS with `set` from
	// Newton's last impulses (admissible: projections), or from the impulses Newton started from if those are not
	// finite; NLGS's report in `nlgs`.  Returns whether NLGS solved the step.  Newton's last iterate, though its residual
	// may be above the one it started from, is the better start: over the 117 hand-overs of fifteen 1–10 m/s impacts,
	// replayed with ρ = 2000, NLGS then finished 109 instead of 99 (docs/benchmarks.md, "Newton's proximal step, and what
	// its test accepts").
	bool newtonElseNlgs(std::vector<BodyDofs>& dofs, std::vector<Point>& points, const bcm::solver::Settings& set, const bcm::solver::NewtonSettings& ns,
	                    std::shared_ptr<bcm::solver::ProximalNewton>& newton, bcm::solver::Report& newtonReport, bcm::solver::Report& nlgs, Real& newtonSeconds)
	{
		if (!newton) newton = std::make_shared<bcm::solver::ProximalNewton>();
		const std::vector<BodyDofs> free = dofs;
		std::vector<Vector3r>       start(points.size());
		for (size_t k = 0; k < points.size(); ++k) start[k] = points[k].r;
		const auto started = std::chrono::steady_clock::now();
		newtonReport       = newton->solve(dofs, points, ns);
		newtonSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
		if (newtonReport.converged) return false;
		if (!std::isfinite(newtonReport.residual))
			for (size_t k = 0; k < points.size(); ++k) points[k].r = start[k];
		dofs = free;
		nlgs = bcm::solver::solve(dofs, points, set);
		return true;
	}

	// newtonAfter: NLGS up to that many sweeps, then Newton from its iterate, then, if Newton does not converge, NLGS from
	// the same iterate for the sweeps left.  Returns the NLGS report (both parts' sweeps; converged and residual those of
	// the step's final solve), Newton's in newtonReport; counts the steps handed over and those Newton solved.
	bcm::solver::Report nlgsThenNewton(std::vector<BodyDofs>& dofs, std::vector<Point>& points, const bcm::solver::Settings& set, int newtonAfter,
	                                   const bcm::solver::NewtonSettings& ns, std::shared_ptr<bcm::solver::ProximalNewton>& newton,
	                                   bcm::solver::Report& newtonReport, long& handed, long& solved, Real& newtonSeconds)
	{
		const std::vector<BodyDofs> free  = dofs;
		bcm::solver::Settings       first = set;
		first.maxSweeps                   = newtonAfter;
		bcm::solver::Report nlgs          = bcm::solver::solve(dofs, points, first);
		if (nlgs.converged) return nlgs;
		++handed;
		dofs                       = free;
		bcm::solver::Settings rest = set;
		rest.maxSweeps             = set.maxSweeps - nlgs.sweeps;
		bcm::solver::Report finish;
		if (!newtonElseNlgs(dofs, points, rest, ns, newton, newtonReport, finish, newtonSeconds)) {
			++solved;
			nlgs.converged = true;
			nlgs.residual  = newtonReport.residual;
			return nlgs;
		}
		finish.sweeps += nlgs.sweeps;
		finish.updates += nlgs.updates;
		return finish;
	}

	// The stored impulses of the points with these keys, in their order; empty if one of them has none.
	std::vector<Vector3r> impulsesFor(const CellContactPhys& phys, const std::vector<int>& keys)
	{
		std::vector<Vector3r> out;
		for (int key : keys) {
			size_t k = 0;
			while (k < phys.impulseKeys.size() && phys.impulseKeys[k] != key) ++k;
			if (k >= phys.impulses.size()) return {};
			out.push_back(phys.impulses[k]);
		}
		return out;
	}
}

void MoreauJeanSolver::action()
{
	const Real h = scene->dt;
	if (!(h > 0) || !std::isfinite(h)) throw std::invalid_argument("MoreauJeanSolver: O.dt = " + std::to_string(h) + " is invalid: must be a finite number > 0");
	validate();
	scene->forces.sync();
	const auto nb = scene->bodies->size();
	if (lastFailureIter.size() != nb) lastFailureIter.resize(nb, -1);
	if (firstStep < 0) firstStep = long(scene->iter);
	// the impact's first steps, solved tighter and on one domain
	const bool tightened  = impactTolerance > 0 && impactTolerance < tolerance && long(scene->iter) - firstStep < impactSteps;
	const Real solveTolerance = tightened ? impactTolerance : tolerance;
	const int  solveDomains   = tightened ? 1 : domains;
	if (fragmentOf.size() != nb && (rigidIntact || rigidAfter > 0)) {
		// the first step (or bodies added): the fragments, so that an intact particle is a rigid body from the start
		updateFragments();
		chooseRigidFragments();
	} else if (!rigidOf.empty() && *std::max_element(rigidOf.begin(), rigidOf.end()) >= int(rigidIsChecked.size())) {
		// a loaded scene: rigidOf was saved, which of its fragments are to be checked was not
		chooseRigidFragments();
	}

	// ---------------------------------------------------------------- free velocities
	std::vector<BodyStep> steps(nb);
	std::vector<BodyDofs> dofs(nb);
	StepEnergy            E;
	for (const auto& b : *scene->bodies) {
		if (!b) continue;
		if (b->isClump()) throw std::runtime_error("MoreauJeanSolver: clumps are not supported (body " + std::to_string(b->id) + ")");
		State&    st = *b->state;
		BodyStep& s  = steps[b->id];
		BodyDofs& d  = dofs[b->id];
		s.v0 = st.vel;
		s.w0 = st.angVel;
		d.v  = st.vel;
		d.w  = st.angVel;
		d.invMass.setZero();
		d.invInertia.setZero();
		s.moves   = b->isDynamic() || st.vel.squaredNorm() > 0 || st.angVel.squaredNorm() > 0;
		s.dynamic = b->isDynamic();
		if (!s.dynamic) {
			s.vFree = st.vel;
			s.wFree = st.angVel;
			d.fixed = true;
			continue;
		}
		const Mat3 R = st.ori.toRotationMatrix();
		s.mass       = st.mass;
		s.inertia    = R * st.inertia.asDiagonal() * R.transpose();
		for (int k = 0; k < 3; ++k)
			if (!(st.blockedDOFs & State::axisDOF(k, false))) d.invMass[k] = 1 / st.mass;
		s.rotationBlocked = (st.blockedDOFs & State::DOF_RXRYRZ) != 0;
		d.invInertia      = restrictedInverse(s.inertia, st.blockedDOFs);
		d.fixed           = d.invMass.squaredNorm() == 0 && d.invInertia.squaredNorm() == 0;
		const Vector3r f  = scene->forces.getForce(b->id), t = scene->forces.getTorque(b->id);
		const Vector3r gravityImpulse = h * d.invMass.cwiseProduct(st.mass * gravity);
		const Vector3r forceImpulse   = h * d.invMass.cwiseProduct(f);
		s.vFree = st.vel + gravityImpulse + forceImpulse;
		s.wFree = st.angVel + d.invInertia * (h * t);
		// exact kinetic-energy change of each part of the free step (the mass matrix is diagonal in translation)
		E.gravity += 0.5 * st.mass * gravityImpulse.dot(st.vel + s.vFree);
		E.force += 0.5 * st.mass * forceImpulse.dot(st.vel + s.vFree);
		// rotation: the exact kinetic-energy change (equal to h T·(ω⁻ + ω_free)/2 unless rotations are blocked)
		E.force += kineticEnergy(s, Vector3r::Zero(), s.wFree) - kineticEnergy(s, Vector3r::Zero(), st.angVel);
		d.v = s.vFree;
		d.w = s.wFree;
	}

	// ---------------------------------------------------------------- rigid fragments
	// Each one is a body of the contact problem (index nb + k) standing for its cells, whose own entries are
	// then fixed: points between a member and anything else act on the fragment, points inside it are dropped.
	// chosen at the end of the last step, and kept for this one whatever rigidAfter says now: the geometry
	// between their cells was not recomputed at its start.  A checked one (rigidIntact) that its check refuses
	// is freed and the step solved again from its free state.
	if (rigidOf.size() != nb) rigidOf.assign(nb, -1);
	const std::vector<BodyDofs> freeDofs   = dofs;
	const StepEnergy            freeEnergy = E;
	std::vector<RigidFragment>  rigid;
	std::vector<int>            solverIndex(nb);
	std::vector<Point>          points;
	points.reserve(size_t(nPoints) + size_t(nPoints) / 4 + 16); // about last step's: no regrowth of 536-byte points
	std::vector<Group>          groups;
	std::vector<Vec3>           uFree; // local velocities at the free state, for the impulses' work
	std::vector<InnerInterface> inner; // intact interfaces inside checked rigid fragments
	std::vector<Crack>          cracks; // and their failed ones
	sweeps = 0;
	bool hasContactPoint = false; // a cohesionless point in the problem solved (its last pose, after refused checks)
	bool contactBetweenFragments = false; // ... of it between two fragments, or a fragment and a body that is no cell
	std::vector<char> touchesOthers;       // by fragment label: such a contact of it
	auto fragmentLabel = [&](Body::id_t id) { return size_t(id) < fragmentOf.size() ? fragmentOf[size_t(id)] : -1; };
	bcm::solver::SolvedParts solvedParts; // a step solved again after a refused check reuses the parts it left unchanged
	for (;;) { // once, or again without the rigid fragments a check refused
		dofs = freeDofs;
		E    = freeEnergy;
		rigid.clear();
		points.clear();
		groups.clear();
		uFree.clear();
		inner.clear();
		cracks.clear();
		std::iota(solverIndex.begin(), solverIndex.end(), 0);
		rigidCells = 0;
		keptBlocks = 0;
		{
			std::map<int, std::vector<Body::id_t>> members;
			for (const auto& b : *scene->bodies) {
				const int k = b && size_t(b->id) < rigidOf.size() ? rigidOf[b->id] : -1;
				if (k >= 0 && steps[b->id].dynamic && b->state->blockedDOFs == 0) members[k].push_back(b->id); // else made non-dynamic since
			}
			for (auto& [k, ids] : members) {
				rigid.emplace_back();
				rigid.back().ids     = std::move(ids);
				rigid.back().checked = size_t(k) < rigidIsChecked.size() && rigidIsChecked[size_t(k)];
			}
		}
		for (size_t k = 0; k < rigid.size(); ++k) {
			RigidFragment&                  f = rigid[k];
			std::vector<bcm::solver::Twist> free, start;
			for (Body::id_t id : f.ids) {
				const BodyStep& s = steps[id];
				f.members.push_back({ s.mass, (*scene->bodies)[id]->state->pos, s.inertia });
				free.push_back({ s.vFree, s.wFree });
				start.push_back({ s.v0, s.w0 });
				dofs[id].invMass.setZero();
				dofs[id].invInertia.setZero();
				dofs[id].fixed  = true;
				solverIndex[id] = int(nb + k);
			}
			f.body                         = bcm::solver::combine(f.members);
			f.start                        = bcm::solver::rigidMotion(f.body, f.members, start);
			const bcm::solver::Twist motion = bcm::solver::rigidMotion(f.body, f.members, free);
			// the cells' relative motion stops: the impulses inside the fragment take that energy
			E.collisionCells += bcm::solver::kineticEnergy(f.members, free) - bcm::solver::kineticEnergy(f.body, motion);
			BodyDofs d;
			d.v          = motion.v;
			d.w          = motion.w;
			d.invMass    = Vec3::Constant(1 / f.body.mass);
			d.invInertia = f.body.inertia.inverse();
			dofs.push_back(d);
			rigidCells += int(f.ids.size());
		}
		auto centreOf = [&](int i) -> Vector3r { return size_t(i) < nb ? (*scene->bodies)[i]->state->pos : rigid[size_t(i) - nb].body.centre; };
		auto startVelocity = [&](int i, const Vector3r& arm) -> Vector3r {
			if (size_t(i) < nb) return steps[i].v0 + steps[i].w0.cross(arm);
			const bcm::solver::Twist& t = rigid[size_t(i) - nb].start;
			return t.v + t.w.cross(arm);
		};

		// ---------------------------------------------------------------- contact points
		const auto setupStart = std::chrono::steady_clock::now();
		// The container's order depends on the (parallel) collider: sort, so that results are reproducible bit for bit.
		std::vector<shared_ptr<Interaction>> interactions;
		for (const auto& I : *scene->interactions)
			if (I->isReal()) interactions.push_back(I);
		std::sort(interactions.begin(), interactions.end(), [](const shared_ptr<Interaction>& x, const shared_ptr<Interaction>& y) {
			return std::make_pair(x->getId1(), x->getId2()) < std::make_pair(y->getId1(), y->getId2());
		});
		for (const auto& I : interactions) {
			auto* geom = asCellContactGeom(I->geom.get());
			auto* phys = asCellContactPhys(I->phys.get());
			if (!geom || !phys || geom->points1.empty()) continue;
			const Body::id_t a = I->getId1(), b = I->getId2();
			if (!steps[a].dynamic && !steps[b].dynamic) continue;
			const int sa = solverIndex[a], sb = solverIndex[b];
			auto* bonded = asBondedInterfacePhys(phys);
			if (bonded && bonded->failed) bonded = nullptr;
			if (bonded && bonded->openings.size() != geom->points1.size()) { // a new interface: its points' state
				bonded->openings.assign(geom->points1.size(), 0);
				bonded->slips.assign(geom->points1.size(), Vector2r::Zero());
				bonded->failedPoints.assign(geom->points1.size(), 0);
				bonded->pointWork.assign(geom->points1.size(), 0);
			}
			if (sa == sb) { // inside a rigid fragment
				if (size_t(sa) >= nb && rigid[size_t(sa) - nb].checked) {
					if (bonded) inner.push_back({ size_t(sa) - nb, geom, bonded, a, b });
					else { // a crack: r = 0 is its law at u = 0 if the shift at each point (gap, restitution) is >= 0
						bool       still   = true;
						const Mat3 toLocal = frameOf(*geom).transpose();
						for (size_t k = 0; still && k < geom->points1.size(); ++k) {
							const Vector3r ua = steps[a].v0 + steps[a].w0.cross(geom->points1[k] - (*scene->bodies)[a]->state->pos);
							const Vector3r ub = steps[b].v0 + steps[b].w0.cross(geom->points2[k] - (*scene->bodies)[b]->state->pos);
							still = bcm::law::contactShift(geom->gap(k), toLocal * (ub - ua), phys->en, phys->et, h)[0] >= 0;
						}
						cracks.push_back({ size_t(sa) - nb, geom, phys, still });
					}
				}
				continue;
			}
			Group grp { geom, phys, bonded, isCellPlaneGeom(geom), points.size(), 0, {}, a, b };
			const bool   extrapolate = bonded && warmStartOrder == 2 && phys->olderImpulses.size() == phys->impulses.size();
			const size_t known       = warmStart ? std::min(phys->impulses.size(), phys->impulseKeys.size()) : 0;
			// last step's impulse of the point with this key (the last one stored under it), -1 if none: a few points per
			// interaction, so a scan (a map per interaction and step was a few allocations each)
			auto lastStep = [&](int key) {
				int found = -1;
				for (size_t j = 0; j < known; ++j)
					if (phys->impulseKeys[j] == key) found = int(j);
				return found;
			};
			const Mat3 frame = frameOf(*geom);
			// an intact interface between two cells keeps its points' Delassus blocks for delassusEvery steps
			BondedInterfacePhys::DelassusCache* cache = delassusEvery > 1 && bonded && size_t(sa) < nb && size_t(sb) < nb ? &bonded->delassusCache : nullptr;
			if (cache
			    && !(cache->a == sa && cache->b == sb && cache->fixedA == dofs[sa].fixed && cache->fixedB == dofs[sb].fixed
			         && cache->kept.size() == geom->points1.size() && scene->iter - cache->step < delassusEvery)) {
				const size_t n = geom->points1.size();
				*cache = { std::vector<Mat3>(n), std::vector<bcm::law::CohesiveOperator>(n), std::vector<char>(n, 0), sa, sb, dofs[sa].fixed, dofs[sb].fixed, long(scene->iter) };
			}
			for (size_t k = 0; k < geom->points1.size(); ++k) {
				// made in place (a point is 536 bytes): dropped again if it needs no unknown
				Point& p = points.emplace_back();
				p.a     = sa;
				p.b     = sb;
				p.ra    = geom->points1[k] - centreOf(sa);
				p.rb    = geom->points2[k] - centreOf(sb);
				p.frame = frame;
				// a failed point of a still intact interface (per-point failure) is a contact like any other
				const bool cohesive = bonded && !bonded->failedPoints[k];
				p.law               = cohesive ? bcm::solver::Law::Cohesive : bcm::solver::Law::SignoriniCoulomb;
				if (cohesive && cache && cache->kept[k]) {
					p.W        = cache->blocks[k];
					p.factorised = cache->operators[k];
					++keptBlocks;
				} else {
					if (!bcm::solver::computeDelassus(dofs, p)) { // no free DOF can act on this point
						points.pop_back();
						continue;
					}
					if (cohesive && cache) {
						cache->blocks[k]    = p.W;
						cache->operators[k] = p.cohesive();
						cache->kept[k]      = 1;
					}
				}
				const Vec3 uf = bcm::solver::localVelocity(dofs, p);
				// velocity before the free step, with the same lever arms
				const Vec3 um = frame.transpose() * (startVelocity(sb, p.rb) - startVelocity(sa, p.ra));
				const int  last = lastStep(geom->keys[k]);
				p.r             = last >= 0 ? Vec3(phys->impulses[size_t(last)]) : Vec3::Zero();
				if (cohesive) {
					const bcm::law::CohesivePoint       q   = cohesivePoint(*geom, *bonded, k);
					const bcm::law::InterfaceParameters par = parametersOf(*bonded);
					p.tensionCap = bcm::law::tensionCap(par, q, h);
					p.shearCap   = bcm::law::shearCap(par, q, h);
					p.mu         = 0;
					p.shift      = bcm::law::cohesiveShift(q, h, readingOf(*bonded));
					// intact points only: a contact's impulse rises and falls within a collision, and past the peak the
					// extrapolation would start NLGS far above the solution; an intact point's stays within its caps
					if (last >= 0 && extrapolate)
						p.r = bcm::solver::projectOnCaps(Vec3(2 * phys->impulses[size_t(last)] - phys->olderImpulses[size_t(last)]), bcm::solver::capsOf(p, 0));
				} else {
					const Real gap = geom->gap(k);
					if (gap < 0) maxPenetration = std::max(maxPenetration, -gap);
					// a point whose gap cannot close within this step needs no unknown
					const Real reach = h * (uf.norm() + um.norm()) * 2;
					if (gap > reach) {
						points.pop_back();
						continue;
					}
					p.mu         = phys->mu;
					p.tensionCap = p.shearCap = 0;
					p.shift      = bcm::law::contactShift(gap, um, phys->en, phys->et, h);
					// a tensile warm start (interface just failed) is outside the cone
					if (p.r[0] <= 0) p.r.setZero();
					else if (p.r.tail<2>().norm() > p.mu * p.r[0]) p.r.tail<2>() *= p.mu * p.r[0] / p.r.tail<2>().norm();
				}
				p.uRef = uf;
				uFree.push_back(uf);
				grp.keys.push_back(geom->keys[k]);
			}
			grp.count = points.size() - grp.first;
			groups.push_back(std::move(grp));
		}

		// a step longer than a collision may last (FlightTimeStepper) in which a contact can close: taken again as one
		// every point is in a group; a contact of a fragment with something else (another fragment, the plane) is one
		// between fragments, a crack inside a fragment is not
		hasContactPoint = contactBetweenFragments = false;
		touchesOthers.assign(fragmentOf.empty() ? 0 : size_t(*std::max_element(fragmentOf.begin(), fragmentOf.end()) + 1), 0);
		for (const Group& g : groups) {
			const bool contact = std::any_of(points.begin() + long(g.first), points.begin() + long(g.first + g.count), [](const Point& p) { return p.law == bcm::solver::Law::SignoriniCoulomb; });
			if (!contact) continue;
			hasContactPoint = true;
			const int fa = fragmentLabel(g.id1), fb = fragmentLabel(g.id2);
			if (fa >= 0 && fa == fb) continue;
			contactBetweenFragments = true;
			for (int f : { fa, fb })
				if (f >= 0) touchesOthers[size_t(f)] = 1;
		}
		if (collisionStep > 0 && h > collisionStep && hasContactPoint) {
			++shortenedSteps;
			scene->dt = collisionStep;
			action();
			return;
		}

		// ---------------------------------------------------------------- NLGS
		bcm::solver::Settings set;
		const Real stepTolerance = hasContactPoint ? solveTolerance : std::max(solveTolerance, flightTolerance);
		set.tolerance  = stepTolerance;
		set.maxSweeps  = maxSweeps;
		set.relaxation = relaxation;
		set.andersonDepth = andersonDepth;
		set.andersonRestart = andersonRestart;
		set.checkEvery    = checkEvery;
		set.recordHistory = recordHistory;
		set.compressionPasses = compressionPasses;
		set.measure    = convergence == "impulse"              ? bcm::solver::Measure::Impulse
		                 : convergence == "residual"           ? bcm::solver::Measure::Residual
		                 : convergence == "velocityOrResidual" ? bcm::solver::Measure::VelocityOrResidual
		                                                       : bcm::solver::Measure::Velocity;
		{
			Real fastest = 0;
			for (const auto& b : *scene->bodies)
				if (b && steps[b->id].dynamic) fastest = std::max(fastest, steps[b->id].vFree.norm());
			set.velocityFloor = std::max(Real(1e-9 * fastest), velocityFloor);
		}
		set.order      = sweepOrder == "forward" ? bcm::solver::SweepOrder::Forward
		                                         : (sweepOrder == "random" ? bcm::solver::SweepOrder::Random : bcm::solver::SweepOrder::Alternating);
		set.seed       = unsigned(scene->iter);
		const Vector3r up = gravity.squaredNorm() > 0 ? Vector3r(-gravity.normalized()) : Vector3r::UnitZ();
		// Slabs pay where one part carries the step; parts of comparable size (an assembly, a particle broken into
		// fragments that no longer touch) go faster side by side, each stopping on its own measure
		int stepDomains = points.empty() ? 1 : solveDomains;
		if (stepDomains > 1 && independentParts && solver == "nlgs") {
			size_t largest = 0;
			for (const auto& part : bcm::solver::independentParts(points, dofs)) largest = std::max(largest, part.points.size());
			if (Real(largest) < slabsShare * Real(points.size())) stepDomains = 1;
		}
		if (stepDomains > 1) {
			++slabSteps;
			// slabs stacked along `up`, of equal work: each body weighs its points (a joining point counts half on each side)
			const std::vector<double> weight = bcm::solver::slabWeights(points, dofs);
			std::vector<double>       height(dofs.size(), 0);
			for (size_t i = 0; i < dofs.size(); ++i)
				if (weight[i] > 0) height[i] = centreOf(int(i)).dot(up);
			set.bodyDomain = bcm::solver::slabsByHeight(height, weight, stepDomains);
			set.domains = stepDomains;
			set.threads = threads > 0 ? threads : availableThreads();
		}
		if (sweepFrom != "stored") {
			// sweep from the supports upwards: the load path then carries information through the cluster
			// in the first sweeps instead of one cell per sweep
			std::vector<Real> height(points.size());
			for (size_t k = 0; k < points.size(); ++k) height[k] = (centreOf(points[k].a) + points[k].ra).dot(up);
			sortByHeight(height, lastSweepOrder);
			set.baseOrder = lastSweepOrder;
		}
		const auto          t0 = std::chrono::steady_clock::now();
		setupTime += std::chrono::duration<double>(t0 - setupStart).count();
		bcm::solver::Report rep, fallback;
		bool                fellBack = false;
		bcm::solver::NewtonSettings ns;
		ns.tolerance = stepTolerance;
		// The smallest velocity a step has to resolve: what gravity adds in one step (resting contacts correct
		// exactly that), else the NLGS floor.  Below it the residual would be judged against round-off: an
		// intact fragment in flight has zero free relative velocities at its points.
		ns.velocityFloor = std::max(gravity.norm() * h, set.velocityFloor);
		ns.rho           = newtonRho;
		ns.testRho       = newtonTestRho;
		ns.maxIterations = maxIterations;
		if (solver == "newton") fellBack = newtonElseNlgs(dofs, points, set, ns, newton, rep, fallback, newtonTime);
		else {
			bcm::solver::Problem before; // dumpFile: the problem as posed, kept until the solve says whether it was hard
			if (!dumpFile.empty()) before = { dofs, points, set, long(scene->iter) };
			// One part of the step's problem, or all of it.  A hand-over to Newton gets a Newton solver of its own (none of
			// an earlier step's factorisations as a preconditioner), so that a part's result depends neither on the other
			// parts nor on the threads solving them, nor on what was handed over before (parts may be solved side by side:
			// counters under a lock, in sums and maxima, whose order does not matter).
			std::mutex merging;
			auto solvePart = [&](std::vector<BodyDofs>& partDofs, std::vector<Point>& partPoints, const bcm::solver::Settings& partSet) {
				const bool handOver = newtonAfter > 0 && newtonAfter < partSet.maxSweeps && largestCluster(partPoints, partDofs) <= newtonMaxBodies;
				if (!handOver) return bcm::solver::solve(partDofs, partPoints, partSet);
				std::shared_ptr<bcm::solver::ProximalNewton> own;
				bcm::solver::Report                          newtonPart;
				long                                         handed = 0, solved = 0;
				Real                                         seconds = 0;
				const bcm::solver::Report nlgs = nlgsThenNewton(partDofs, partPoints, partSet, newtonAfter, ns, own, newtonPart, handed, solved, seconds);
				const std::lock_guard<std::mutex> lock(merging);
				newtonSteps += handed;
				newtonSolvedSteps += solved;
				newtonTime += seconds;
				rep.sweeps += newtonPart.sweeps;
				bcm::solver::addCounts(rep, newtonPart);
				return nlgs;
			};
			if (stepDomains <= 1) set.threads = threads > 0 ? threads : availableThreads(); // independent parts side by side
			// the parts are kept where a check may refuse the step (and solve it again), or for that second solve
			const bool mayRetry = std::any_of(rigid.begin(), rigid.end(), [](const RigidFragment& f) { return f.checked; }) || !solvedParts.entries.empty();
			fallback = independentParts ? bcm::solver::solveByParts(dofs, points, set, solvePart, mayRetry ? &solvedParts : nullptr) : solvePart(dofs, points, set);
			if (!dumpFile.empty() && fallback.sweeps > dumpSweepsAbove) bcm::solver::writeProblem(dumpFile + "." + std::to_string(scene->iter), before);
		}
		solveTime += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
		const bool nlgsDecides = solver == "nlgs" || fellBack;
		newtonIterations       = rep.sweeps;
		outerIterations        = rep.outer;
		totalNewtonIterations += rep.sweeps;
		totalFactorizations += rep.factorizations;
		totalLinearIterations += rep.linearIterations;
		if (fellBack) ++fallbackSteps;
		sweeps += fallback.sweeps;
		history    = fallback.history;
		lawHistory = fallback.lawHistory;
		residual  = nlgsDecides ? fallback.residual : rep.residual;
		converged = nlgsDecides ? fallback.converged : rep.converged;
		totalSweeps += fallback.sweeps;
		totalUpdates += rep.updates + fallback.updates;
		newtonUpdates += rep.updates;
		nPoints = int(points.size());
		joiningPoints = fallback.joiningPoints;
		nParts        = fallback.parts;
		for (size_t k = 0; k < rigid.size(); ++k) // the members' velocities in their fragment's motion
			for (size_t m = 0; m < rigid[k].ids.size(); ++m) {
				const bcm::solver::Twist t = bcm::solver::memberMotion(rigid[k].body, { dofs[nb + k].v, dofs[nb + k].w }, rigid[k].members[m].position);
				dofs[rigid[k].ids[m]].v = t.v;
				dofs[rigid[k].ids[m]].w = t.w;
			}
		const std::vector<size_t> refused = checkRigidFragments(rigid, inner, cracks, groups, points, dofs, steps, solverIndex, *scene->bodies, h, innerFactors, rigidChecks, rigidFactorizations);
		if (refused.empty()) break;
		rigidRefused += long(refused.size());
		for (size_t k : refused) {
			for (Body::id_t id : rigid[k].ids) rigidOf[id] = -1;
			Retry& retry = refusedFragments.emplace(rigid[k].ids, Retry { 0, 0 }).first->second;
			retry.next   = scene->iter + (1 << std::min(retry.refusals, 8)); // 1, 2, 4, …, then every 256 steps
			++retry.refusals;
		}
	}
	for (const RigidFragment& f : rigid)
		if (f.checked) refusedFragments.erase(f.ids);
	partsReused += solvedParts.reused;
	if (!converged) {
		++unconvergedSteps;
		if (tightened && residual <= tolerance) ++impactStepsShort;
	}

	// ---------------------------------------------------------------- laws' state, energy split
	const auto lawStart = std::chrono::steady_clock::now();
	nStuck = nAtThreshold = nClosed = nOpen = 0;
	for (const InnerInterface& i : inner)
		for (size_t k = 0; k < i.geom->points1.size(); ++k) {
			const bcm::law::CohesivePoint c = cohesivePoint(*i.geom, *i.phys, k);
			const bcm::law::Reading       r = readingOf(*i.phys);
			++(bcm::law::normalHeld(c, r) || bcm::law::tangentHeld(c, r) ? nAtThreshold : nStuck);
		}
	nFailedLastStep                         = 0;
	for (Group& g : groups) {
		// inside a fragment that touches nothing else (in flight): what its interfaces and cracks take from its motion
		const int  label = fragmentLabel(g.id1);
		const bool free  = label >= 0 && label == fragmentLabel(g.id2) && size_t(label) < touchesOthers.size() && !touchesOthers[size_t(label)];
		// the impulses being replaced, in the new points' order, for the next step's extrapolated warm start
		if (warmStartOrder == 2 && g.bonded) g.phys->olderImpulses = impulsesFor(*g.phys, g.keys);
		else g.phys->olderImpulses.clear();
		g.phys->impulses.clear();
		g.phys->impulseKeys.clear();
		for (size_t k = 0; k < g.count; ++k) {
			const Point& p  = points[g.first + k];
			const Vec3   up = bcm::solver::localVelocity(dofs, p);
			const Vec3&  uf = uFree[g.first + k];
			const Real   wn = 0.5 * p.r[0] * (uf[0] + up[0]);
			const Real   wt = 0.5 * p.r.tail<2>().dot(uf.tail<2>() + up.tail<2>());
			// the quiet criterion's share (impact.py): all a cohesive point takes, a contact's collision, not its friction
			if (free) freeFragmentExchange += p.law == bcm::solver::Law::Cohesive ? -(wn + wt) : -wn;
			g.phys->impulses.push_back(p.r);
			g.phys->impulseKeys.push_back(g.keys[k]);
			if (p.law == bcm::solver::Law::Cohesive) {
				// key = point index for interfaces
				const int                           idx    = g.keys[k];
				BondedInterfacePhys::DelassusCache& cache  = g.bonded->delassusCache;
				// the disk operators' eigen-decompositions this step's sweeps made, kept with the blocks (a decomposition is
				// made once and never changed: only one the kept operator lacks is copied back)
				if (delassusEvery > 1 && cache.a == p.a && cache.b == p.b && size_t(idx) < cache.kept.size() && cache.kept[size_t(idx)]) {
					bcm::law::CohesiveOperator& kept = cache.operators[size_t(idx)];
					if (p.cohesive().schur.decomposed != kept.schur.decomposed || p.cohesive().tangential.decomposed != kept.tangential.decomposed)
						kept = p.cohesive();
				}
				const bcm::law::InterfaceParameters par    = parametersOf(*g.bonded);
				bcm::law::CohesivePoint             q      = cohesivePoint(*g.geom, *g.bonded, idx);
				const bcm::law::CohesivePoint       was    = q;
				bcm::law::accumulate(q, p.r, up, h, p.tensionCap, p.shearCap, readingOf(*g.bonded));
				g.bonded->openings[idx] = q.opening;
				g.bonded->slips[idx]    = q.slip;
				if (g.bonded->plastic) { // the work on the opening and slip is dissipated as it happens
					const Real work = bcm::law::plasticWork(was, q, par);
					g.bonded->plasticWork += work;
					g.bonded->pointWork[idx] += work;
					E.plastic += work;
					E.collisionCells += -(wn + wt) - work;
					if (bcm::law::atTensionCap(p.r, p.tensionCap) || bcm::law::atShearCap(p.r, p.shearCap)) ++nAtThreshold;
					else ++nStuck;
				} else { // stored, recoverable until failure
					const Real change = bcm::law::storedEnergy(q, par) - bcm::law::storedEnergy(was, par);
					E.collisionCells += -(wn + wt) - change;
					E.stored += change;
					if (bcm::law::atThreshold(q)) ++nAtThreshold;
					else ++nStuck;
				}
			} else {
				(g.plane ? E.frictionPlane : E.frictionCells) += -wt;
				(g.plane ? E.collisionPlane : E.collisionCells) += -wn;
				if (p.r[0] > 0) ++nClosed;
				else ++nOpen;
			}
		}
		if (g.bonded) {
			const int before = nFailed + nFailedPoints;
			decideFailure(*g.bonded, *g.geom, E);
			if (nFailed + nFailedPoints != before) lastFailureIter[g.id1] = lastFailureIter[g.id2] = int(scene->iter);
		}
	}

	lawTime += std::chrono::duration<double>(std::chrono::steady_clock::now() - lawStart).count();

	// ---------------------------------------------------------------- prescribed motions
	// Σ r·(u_free + u⁺)/2 is the kinetic-energy change the impulses cause, plus the work they do on
	// prescribed velocities (moving walls, blocked DOFs).  Only when such motions take part is that
	// work computed, as the difference; otherwise the budget's closure measures round-off honestly.
	bool prescribed = false;
	for (const Point& p : points)
		for (int id : { p.a, p.b }) {
			if (size_t(id) >= nb) continue; // a rigid fragment: dynamic, no blocked DOF
			const Body& body = *(*scene->bodies)[id];
			prescribed |= steps[id].dynamic ? body.state->blockedDOFs != 0 : steps[id].moves;
		}
	if (prescribed) {
		Real kineticChange = 0;
		for (const auto& b : *scene->bodies)
			if (b && steps[b->id].dynamic)
				kineticChange += kineticEnergy(steps[b->id], dofs[b->id].v, dofs[b->id].w) - kineticEnergy(steps[b->id], steps[b->id].vFree, steps[b->id].wFree);
		E.imposed = kineticChange + (E.dissipated() + E.stored + E.plastic + E.fracture);
	}

	// ---------------------------------------------------------------- positions, orientations, velocities
	for (const auto& b : *scene->bodies) {
		if (!b || !steps[b->id].moves || solverIndex[b->id] != b->id) continue;
		State&          st = *b->state;
		const BodyStep& s  = steps[b->id];
		const BodyDofs& d  = dofs[b->id];
		st.pos += h * ((1 - theta) * s.v0 + theta * d.v);
		const Vector3r rot   = h * ((1 - theta) * s.w0 + theta * d.w);
		const Real     angle = rot.norm();
		if (angle > 0) st.ori = (Quaternionr(Eigen::AngleAxis<Real>(angle, rot / angle)) * st.ori).normalized();
		st.vel = d.v;
		if (!s.dynamic) {
			st.angVel = d.w;
			continue;
		}
		const Real     before = kineticEnergy(s, Vector3r::Zero(), d.w);
		const Vector3r L      = s.inertia * d.w;
		BodyStep       after  = s;
		const Mat3     R      = st.ori.toRotationMatrix();
		after.inertia         = R * st.inertia.asDiagonal() * R.transpose();
		st.angVel             = s.rotationBlocked ? Vector3r(d.w) : Vector3r(after.inertia.inverse() * L);
		st.angMom             = after.inertia * st.angVel;
		E.rotation += kineticEnergy(after, Vector3r::Zero(), st.angVel) - before;
		E.kinetic += kineticEnergy(after, st.vel, st.angVel);
	}
	for (size_t k = 0; k < rigid.size(); ++k) {
		// one rigid motion for all members; the fragment keeps its angular momentum as its inertia turns
		const RigidFragment& f      = rigid[k];
		const BodyDofs&      d      = dofs[nb + k];
		const Vector3r       centre = f.body.centre + h * ((1 - theta) * f.start.v + theta * d.v);
		const Vector3r       rot    = h * ((1 - theta) * f.start.w + theta * d.w);
		const Real           angle  = rot.norm();
		const Quaternionr    q      = angle > 0 ? Quaternionr(Eigen::AngleAxis<Real>(angle, rot / angle)) : Quaternionr::Identity();
		const Mat3           R      = q.toRotationMatrix();
		bcm::solver::RigidAggregate turned = f.body;
		turned.centre                      = centre;
		turned.inertia                     = R * f.body.inertia * R.transpose();
		const Vector3r w                   = turned.inertia.inverse() * (f.body.inertia * d.w);
		E.rotation += bcm::solver::kineticEnergy(turned, { Vec3::Zero(), w }) - bcm::solver::kineticEnergy(f.body, { Vec3::Zero(), d.w });
		for (Body::id_t id : f.ids) {
			State& st = *(*scene->bodies)[id]->state;
			st.pos    = centre + R * (st.pos - f.body.centre);
			st.ori    = (q * st.ori).normalized();
			st.vel    = d.v + w.cross(st.pos - centre);
			st.angVel = w;
			BodyStep   after = steps[id];
			const Mat3 Ri    = st.ori.toRotationMatrix();
			after.inertia    = Ri * st.inertia.asDiagonal() * Ri.transpose();
			st.angMom        = after.inertia * w;
			E.kinetic += kineticEnergy(after, st.vel, st.angVel);
		}
	}
	if (scene->trackEnergy) addEnergies(E);
	touching       = hasContactPoint || nFailedLastStep > 0;
	fragmentsTouch = contactBetweenFragments || nFailedLastStep > 0;
	if (collisionStep > 0 && h > collisionStep) ++longSteps;
	if (nFailedLastStep > 0 || fragmentOf.size() != nb) updateFragments();
	chooseRigidFragments();
}

void MoreauJeanSolver::decideFailure(BondedInterfacePhys& phys, const CellContactGeom& geom, StepEnergy& E)
{
	const bcm::law::InterfaceParameters  par = parametersOf(phys);
	std::vector<bcm::law::CohesivePoint> state;
	for (size_t k = 0; k < geom.weights.size(); ++k) state.push_back(cohesivePoint(geom, phys, k));
	const bcm::law::Work w = bcm::law::interfaceWork(state, par);
	phys.Gn                = w.Gn;
	phys.Gt                = w.Gt;
	phys.peakWork          = std::max(phys.peakWork, bcm::law::workFraction(w, par));
	auto code              = [](bcm::law::Failure mode) { return mode == bcm::law::Failure::Normal ? 1 : 2; };
	auto energyOf          = [&](bcm::law::Failure mode) { return mode == bcm::law::Failure::Normal ? phys.Gfn : phys.Gft; };
	// what a fracture consumes: the energy stored (reversible), or all that was dissipated (plastic)
	auto consume = [&](Real consumed, Real area, bcm::law::Failure mode) {
		phys.fractureEnergy += consumed;
		E.fracture += consumed;
		(phys.plastic ? E.plastic : E.stored) -= consumed;
		phys.failedArea += area;
		failedArea += area;
		paperFractureEnergy += area * energyOf(mode);
	};
	auto failWhole = [&](int mode) {
		phys.failed      = true;
		phys.failureMode = mode;
		phys.failureIter = scene->iter;
		++nFailed;
		++nFailedLastStep;
		// the opening stays as the geometric gap of the cells; the law's memory goes
		std::fill(phys.openings.begin(), phys.openings.end(), 0);
		std::fill(phys.slips.begin(), phys.slips.end(), Vector2r::Zero());
	};
	if (!phys.pointFailure) {
		const bcm::law::Failure mode = bcm::law::failureMode(w, par);
		if (mode == bcm::law::Failure::None) return;
		Real area = 0;
		for (const auto& q : state) area += q.area;
		consume(phys.plastic ? phys.plasticWork : bcm::law::storedEnergy(state, par), area, mode);
		std::fill(phys.failedPoints.begin(), phys.failedPoints.end(), code(mode));
		failWhole(code(mode));
		return;
	}
	bool all = true;
	int  last = 0;
	for (size_t k = 0; k < state.size(); ++k) {
		if (phys.failedPoints[k]) continue;
		const bcm::law::Work    work = bcm::law::pointWork(state[k], par);
		phys.peakWork                = std::max(phys.peakWork, bcm::law::workFraction(work, par));
		const bcm::law::Failure mode = bcm::law::failureMode(work, par);
		if (mode == bcm::law::Failure::None) {
			all = false;
			continue;
		}
		consume(phys.plastic ? phys.pointWork[k] : bcm::law::storedEnergy(state[k], par), state[k].area, mode);
		phys.failedPoints[k] = last = code(mode);
		phys.openings[k]     = 0;
		phys.slips[k]        = Vector2r::Zero();
		++nFailedPoints;
	}
	if (all && last) failWhole(last);
}

void MoreauJeanSolver::updateFragments()
{
	const size_t      nb = scene->bodies->size();
	bcm::DisjointSets sets(nb);
	std::vector<bool> cell(nb, false);
	for (const auto& I : *scene->interactions) {
		auto* phys = asBondedInterfacePhys(I->phys.get());
		if (!phys) continue;
		cell[I->getId1()] = cell[I->getId2()] = true;
		if (!phys->failed) sets.unite(I->getId1(), I->getId2());
	}
	fragmentOf.assign(nb, -1);
	std::map<int, int> rank;
	for (size_t i = 0; i < nb; ++i)
		if (cell[i]) {
			const int r = sets.find(int(i));
			if (!rank.count(r)) rank[r] = int(rank.size());
			fragmentOf[i] = rank[r];
		}
}

void MoreauJeanSolver::addEnergies(const StepEnergy& e)
{
	// signs: every term is such that O.energy.total() is conserved
	scene->energy->set(e.kinetic, "kinetic", kineticIx);
	scene->energy->add(-e.gravity, "gravWork", gravIx, false);
	scene->energy->add(-e.force, "extForceWork", forceIx, false);
	scene->energy->add(e.stored, "interfaceStored", storedIx, false);
	scene->energy->add(e.plastic, "plastic", plasticIx, false);
	scene->energy->add(e.fracture, "fracture", fractureIx, false);
	scene->energy->add(e.frictionPlane, "frictionPlane", frictionPlaneIx, false);
	scene->energy->add(e.frictionCells, "frictionCells", frictionCellsIx, false);
	scene->energy->add(e.collisionPlane, "collisionPlane", collisionPlaneIx, false);
	scene->energy->add(e.collisionCells, "collisionCells", collisionCellsIx, false);
	scene->energy->add(-e.rotation, "inertiaRotation", rotationIx, false);
	scene->energy->add(-e.imposed, "imposedWork", imposedIx, false);
}

} // namespace yade
