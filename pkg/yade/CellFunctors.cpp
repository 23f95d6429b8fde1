#include "CellFunctors.hpp"
#include "MoreauJeanSolver.hpp"
#include "geometry/CellPairContact.hpp"
#include "geometry/ContactPoints.hpp"
#include <core/Scene.hpp>
#include <limits>
#include <memory>
#include <stdexcept>
#include <unordered_map>

namespace yade {

YADE_PLUGIN((Bo1_Polyhedra_SweptAabb)(Ig2_Polyhedra_Polyhedra_CellContactGeom)(Ig2_Polyhedra_Wall_CellPlaneGeom)(Ip2_BondedCellMat_BondedCellMat_CellContactPhys)(
        Law2_CellContactGeom_CellContactPhys_MoreauJean));

void Bo1_Polyhedra_SweptAabb::go(const shared_ptr<Shape>& shape, shared_ptr<Bound>& bound, const Se3r& se3, const Body* body)
{
	auto& p = static_cast<Polyhedra&>(*shape);
	if (!p.IsInitialized()) p.Initialize();
	if (!bound) bound = shared_ptr<Bound>(new Aabb);
	auto&    box = static_cast<Aabb&>(*bound);
	Vector3r lo  = Vector3r::Constant(std::numeric_limits<Real>::infinity()), hi = -lo;
	Real     reach = 0;
	for (const Vector3r& v : p.v) {
		const Vector3r r = se3.orientation * v;
		lo               = lo.cwiseMin(r);
		hi               = hi.cwiseMax(r);
		reach            = std::max(reach, r.norm());
	}
	const State& st     = *body->state;
	const Real   travel = margin + sweptSteps * scene->dt * (st.vel.norm() + st.angVel.norm() * reach);
	box.min             = se3.position + lo - Vector3r::Constant(travel);
	box.max             = se3.position + hi + Vector3r::Constant(travel);
}

namespace {
	// How close two surfaces must be for their points to become contact points: a fixed distance if given,
	// else `steps` steps of the fastest relative motion; never below 1e-8 of the size, so that a resting
	// face keeps all its vertices despite round-off.
	Real alertDistanceOf(Real fixed, Real steps, Real dt, Real speed, Real size) { return std::max(fixed > 0 ? fixed : steps * dt * speed, 1e-8 * size); }

	// A cell near several others is searched against each of them in one step: its prepared shape (canonical order,
	// faces) is made once and reused.  Cached per thread (InteractionLoop calls functors from several threads under
	// yade -jN), by the cell's shape, and reused only for the very same input — its world vertices equal bit for bit
	// and as many triangles — so a reused entry gives what a fresh one would.  Emptied when it outgrows the scene.
	std::shared_ptr<const bcm::geometry::PreparedShape> preparedCell(const Polyhedra* shape, const bcm::geometry::ConvexShape& s, size_t bodies)
	{
		struct Entry {
			std::vector<bcm::geometry::Vec3>                     vertices;
			size_t                                               triangles = 0;
			std::shared_ptr<const bcm::geometry::PreparedShape> prepared;
			std::vector<Vector3r>                                local; // the shape's own vertices when `prepared` was made
		};
		thread_local std::unordered_map<const Polyhedra*, Entry> cache;
		if (cache.size() > 2 * bodies + 1000) cache.clear();
		Entry& e = cache[shape];
		if (!e.prepared || e.triangles != s.triangles.size() || e.vertices != s.vertices) {
			// the same cell in another pose (its own vertices unchanged: not another shape at the same address): the
			// topology of its faces found at its last pose serves again while its world vertices keep their order
			const bool sameCell = e.prepared && e.local == shape->v;
			e.prepared          = std::make_shared<const bcm::geometry::PreparedShape>(s, sameCell ? e.prepared->heldTopology() : nullptr);
			e.vertices          = s.vertices;
			e.triangles         = s.triangles.size();
			if (!sameCell) e.local = shape->v;
		}
		return e.prepared; // owned by the caller too: a later call may empty the cache
	}
}

const MoreauJeanSolver* Ig2_Polyhedra_Polyhedra_CellContactGeom::solverEngine() const
{
	// from the back: the solver ends a step's engines, and a failed dynamic_cast from another engine's type walks that
	// type's bases comparing names (strcmp), once per engine and pair search: ~5 % of a quiet step's time
	for (auto e = scene->engines.rbegin(); e != scene->engines.rend(); ++e)
		if (auto* solver = dynamic_cast<MoreauJeanSolver*>(e->get())) return solver;
	return nullptr;
}

bool Ig2_Polyhedra_Polyhedra_CellContactGeom::detect(const Polyhedra& a, const Polyhedra& b, const State& st1, const State& st2, CellContactGeom& g, int keyOffset) const
{
	bcm::geometry::ConvexShape A, B;
	Real                       reach1 = 0, reach2 = 0, size = 0;
	for (const auto* pair : { &a, &b }) {
		const State&                 st = pair == &a ? st1 : st2;
		bcm::geometry::ConvexShape&  s  = pair == &a ? A : B;
		Real&                        reach = pair == &a ? reach1 : reach2;
		for (const Vector3r& v : pair->v) {
			s.vertices.push_back(st.pos + st.ori * v);
			reach = std::max(reach, v.norm());
		}
		size = std::max(size, reach);
	}
	const Real speed = (st2.vel - st1.vel).norm() + st1.angVel.norm() * reach1 + st2.angVel.norm() * reach2;
	const Real alert = alertDistanceOf(alertDistance, alertSteps, scene->dt, speed, size);
	auto*      cc    = asCellCellGeom(&g);
	if (g.points1.empty() && g.separatingAxis.squaredNorm() > 0) {
		// apart last time: if the axis that showed it still shows them more than the alert distance apart, they
		// do not touch (any axis bounds their distance from below), which is what the full search would find
		const Real gap = bcm::geometry::separationAlong(A, B, g.separatingAxis);
		if (gap > alert) {
			if (cc) cc->separation = gap;
			return false;
		}
	}
	for (const auto* pair : { &a, &b }) {
		bcm::geometry::ConvexShape& s   = pair == &a ? A : B;
		const std::vector<int>      tri = const_cast<Polyhedra*>(pair)->GetSurfaceTriangulation();
		for (size_t k = 0; k + 2 < tri.size(); k += 3) s.triangles.push_back({ tri[k], tri[k + 1], tri[k + 2] });
	}
	const bool     hasHint = !g.points1.empty();
	const Vector3r hint    = g.normal;
	const size_t   bodies  = scene->bodies->size();
	const auto     pa = preparedCell(&a, A, bodies), pb = preparedCell(&b, B, bodies);
	const auto     c  = bcm::geometry::cellPairContact(*pa, *pb, alert, hasHint ? &hint : nullptr);
	const std::vector<Vector3r> oldPoints = g.points1;
	const std::vector<int>      oldKeys   = g.keys;
	g.points1.clear();
	g.points2.clear();
	g.weights.clear();
	g.keys.clear();
	if (cc) cc->separation = c.separation;
	g.separatingAxis = !c.touching && c.separation > alert ? Vector3r(c.normal) : Vector3r::Zero();
	if (!c.touching) return false;
	g.normal  = c.normal;
	g.tangent = bcm::geometry::someTangent(c.normal);
	g.keys = bcm::geometry::carryKeys(oldPoints, oldKeys, c.pointsA, keyOffset);
	for (size_t k = 0; k < c.pointsA.size(); ++k) {
		g.points1.push_back(c.pointsA[k]);
		g.points2.push_back(c.pointsB[k]);
		g.weights.push_back(1);
	}
	return true;
}

bool Ig2_Polyhedra_Polyhedra_CellContactGeom::go(
        const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r&, const bool& force, const shared_ptr<Interaction>& I)
{
	const auto& a = static_cast<const Polyhedra&>(*s1);
	const auto& b = static_cast<const Polyhedra&>(*s2);
	const MoreauJeanSolver* solver = solverEngine();
	const auto              id1 = I->getId1(), id2 = I->getId2();
	auto                    same = [&](const std::vector<int>& label) {
                return size_t(std::max(id1, id2)) < label.size() && label[id1] >= 0 && label[id1] == label[id2];
	};
	// one rigid body: nothing moved between its cells (intact interfaces are updated all the same: cheap, and a
	// checked fragment's check needs its points where they are; so are its cracks: the step may be solved again
	// with its cells free, and the check reads their gaps)
	const bool oneRigidBody = I->geom && solver && solver->inOneRigidFragment(id1, id2);
	if (auto* g = asBondedInterfaceGeom(I->geom.get())) {
		auto* phys = asBondedInterfacePhys(I->phys.get());
		if (phys && phys->failed) {
			if (oneRigidBody && !solver->inOneCheckedFragment(id1, id2)) return true;
			// a failed interface is an ordinary contact of its two cells; it stays an interaction (points may be none)
			detect(a, b, st1, st2, *g, 1000);
			return true;
		}
		return updateInterface(*g, st1, st2);
	}
	if (solver && same(solver->fragmentOf)) return false; // same intact fragment
	if (oneRigidBody) return true;
	shared_ptr<CellCellGeom> g = asCellCellGeom(I->geom.get()) ? YADE_PTR_CAST<CellCellGeom>(I->geom) : nullptr;
	const bool               fresh = !g;
	if (fresh) g = shared_ptr<CellCellGeom>(new CellCellGeom);
	const bool touching = detect(a, b, st1, st2, *g, 0);
	if (fresh) I->geom = g; // a pair apart keeps its geometry (not real without phys): its separating axis is tried first next step
	// an existing contact that opened keeps its (empty) geometry; the Law2 functor then ends the interaction
	if (!touching && !force && !I->isReal()) return false;
	return true;
}

bool Ig2_Polyhedra_Polyhedra_CellContactGeom::updateInterface(BondedInterfaceGeom& geom, const State& st1, const State& st2) const
{
	BondedInterfaceGeom* g = &geom;
	if (g->local1.empty()) {
		if (pointPlacement != "ellipse" && pointPlacement != "vertices")
			throw std::invalid_argument("Ig2_Polyhedra_Polyhedra_CellContactGeom.pointPlacement = '" + pointPlacement + "' is invalid: must be 'ellipse' or 'vertices'");
		if (pointPlacement == "ellipse" && pointsPerInterface < 3)
			throw std::invalid_argument("Ig2_Polyhedra_Polyhedra_CellContactGeom.pointsPerInterface = " + std::to_string(pointsPerInterface) + " is invalid: must be >= 3");
		const auto pts = pointPlacement == "vertices" ? bcm::geometry::vertexPoints(g->polygon1)
		                                              : bcm::geometry::interfacePoints(g->polygon1, g->normal1, pointsPerInterface);
		g->tangent1    = bcm::geometry::someTangent(g->normal1);
		g->weights.clear();
		g->keys.clear();
		for (size_t k = 0; k < pts.points.size(); ++k) {
			const Vector3r world = st1.pos + st1.ori * pts.points[k];
			g->local1.push_back(pts.points[k]);
			g->local2.push_back(st2.ori.conjugate() * (world - st2.pos));
			g->weights.push_back(pts.weights[k]);
			g->keys.push_back(int(k));
		}
	}
	g->normal  = (st1.ori * g->normal1).normalized();
	g->tangent = (st1.ori * g->tangent1).normalized();
	g->points1.resize(g->local1.size());
	g->points2.resize(g->local2.size());
	for (size_t k = 0; k < g->local1.size(); ++k) {
		g->points1[k] = st1.pos + st1.ori * g->local1[k];
		g->points2[k] = st2.pos + st2.ori * g->local2[k];
	}
	return true;
}

bool Ig2_Polyhedra_Wall_CellPlaneGeom::go(
        const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r&, const bool& force, const shared_ptr<Interaction>& I)
{
	const auto& cell = static_cast<const Polyhedra&>(*s1);
	const auto& wall = static_cast<const Wall&>(*s2);
	const int   axis = wall.axis;
	const Real  side = wall.sense != 0 ? Real(wall.sense) : (st1.pos[axis] >= st2.pos[axis] ? 1. : -1.);
	std::vector<Vector3r> x(cell.v.size());
	std::vector<Real>     d(cell.v.size());
	Real                  fastest = 0;
	for (size_t i = 0; i < cell.v.size(); ++i) {
		const Vector3r r = st1.ori * cell.v[i];
		x[i]             = st1.pos + r;
		d[i]             = side * (x[i][axis] - st2.pos[axis]);
		fastest          = std::max(fastest, (st1.vel + st1.angVel.cross(r) - st2.vel).norm());
	}
	Real size = 0;
	for (const Vector3r& v : cell.v) size = std::max(size, v.norm());
	const Real alert = alertDistanceOf(alertDistance, alertSteps, scene->dt, fastest, size);
	Vector3r   n     = Vector3r::Zero();
	n[axis]          = -side; // from the cell towards the wall
	shared_ptr<CellPlaneGeom> g = isCellPlaneGeom(I->geom.get()) ? YADE_PTR_CAST<CellPlaneGeom>(I->geom) : nullptr;
	const std::vector<int>    chosen = bcm::geometry::planeContactVertices(d, x, n, alert, maxPoints, g ? g->keys : std::vector<int>());
	if (chosen.empty() && !force && !I->isReal()) return false; // a real one ends through the Law2 functor
	if (!g) {
		g       = shared_ptr<CellPlaneGeom>(new CellPlaneGeom);
		I->geom = g;
	}
	g->normal  = n;
	g->tangent = bcm::geometry::someTangent(n);
	g->points1.clear();
	g->points2.clear();
	g->weights.clear();
	g->keys.clear();
	for (int i : chosen) {
		Vector3r onPlane = x[i];
		onPlane[axis]    = st2.pos[axis];
		g->points1.push_back(x[i]);
		g->points2.push_back(onPlane);
		g->weights.push_back(1);
		g->keys.push_back(i);
	}
	return true;
}

void Ip2_BondedCellMat_BondedCellMat_CellContactPhys::go(const shared_ptr<Material>& m1, const shared_ptr<Material>& m2, const shared_ptr<Interaction>& I)
{
	if (I->phys) return;
	const auto& a = static_cast<const BondedCellMat&>(*m1);
	const auto& b = static_cast<const BondedCellMat&>(*m2);
	auto        p = shared_ptr<CellContactPhys>(new CellContactPhys);
	if (isCellPlaneGeom(I->geom.get())) {
		p->mu = b.mu;
		p->en = b.en;
		p->et = b.et;
	} else {
		p->mu = std::min(a.mu, b.mu);
		p->en = std::min(a.en, b.en);
		p->et = std::min(a.et, b.et);
	}
	I->phys = p;
}

} // namespace yade
