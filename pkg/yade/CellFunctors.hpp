// The InteractionLoop functors of the bonded-cell model: contact geometry (Ig2), contact physics (Ip2),
// and the Law2 placeholder that keeps the solver's interactions alive (the impulses themselves are
// computed for all points at once by MoreauJeanSolver, not pair by pair).
#pragma once
#include "BondedCellMat.hpp"
#include "CellContactGeom.hpp"
#include "CellContactPhys.hpp"
#include <core/Dispatching.hpp>
#include <core/Aabb.hpp>
#include <pkg/common/Wall.hpp>
#include <pkg/polyhedra/Polyhedra.hpp>

namespace yade {

class MoreauJeanSolver;

class Bo1_Polyhedra_SweptAabb : public BoundFunctor {
public:
	void go(const shared_ptr<Shape>& shape, shared_ptr<Bound>& bound, const Se3r& se3, const Body* body) override;
	FUNCTOR1D(Polyhedra);
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Bo1_Polyhedra_SweptAabb, BoundFunctor,
		"Axis-aligned box of a :yref:`Polyhedra` enlarged by the distance its vertices can travel in "
		":yref:`sweptSteps<Bo1_Polyhedra_SweptAabb.sweptSteps>` steps (plus :yref:`margin<Bo1_Polyhedra_SweptAabb.margin>`), "
		"so that the collider proposes pairs before they touch. Use with :yref:`InsertionSortCollider` and verletDist=0 "
		"(the collider's Verlet mode needs NewtonIntegrator).",
		((Real, sweptSteps, 3, , "Steps of travel the box covers."))
		((Real, margin, 0, , "Fixed enlargement on every side [m]."))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(Bo1_Polyhedra_SweptAabb);

class Ig2_Polyhedra_Polyhedra_CellContactGeom : public IGeomFunctor {
public:
	bool go(const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r& shift2, const bool& force, const shared_ptr<Interaction>& I) override;
	bool goReverse(const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r& shift2, const bool& force, const shared_ptr<Interaction>& I) override
	{
		return go(s1, s2, st1, st2, shift2, force, I);
	}
	FUNCTOR2D(Polyhedra, Polyhedra);
	DEFINE_FUNCTOR_ORDER_2D(Polyhedra, Polyhedra);

private:
	// Common-plane contact of two cells into g's generic fields; false if they are farther than the alert distance.
	bool detect(const Polyhedra& a, const Polyhedra& b, const State& st1, const State& st2, CellContactGeom& g, int keyOffset) const;
	// The last MoreauJeanSolver in O.engines (null if there is none): its fragment labels and rigid fragments.
	const MoreauJeanSolver* solverEngine() const;
	// Moves an intact interface's material points with the cells (placing them on first use).
	bool updateInterface(BondedInterfaceGeom& g, const State& st1, const State& st2) const;

public:
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Ig2_Polyhedra_Polyhedra_CellContactGeom, IGeomFunctor,
		"Contact points of two cells joined by a cohesive interface (:yref:`BondedInterfaceGeom`): on first use it places "
		":yref:`pointsPerInterface<Ig2_Polyhedra_Polyhedra_CellContactGeom.pointsPerInterface>` material points with equal "
		"area shares on the interface polygon's inertia ellipse (they reproduce its area, centroid and second moment, so "
		"the interface resists relative rotation) and attaches them to both cells; every step it moves them with the cells. "
		"Once an interface has failed, and for two cells of different fragments that never shared one, the contact points come "
		"from the common-plane rule (:yref:`CellCellGeom`: separating axis of largest separation among the face normals and "
		"edge cross products, overlap of the support features); two cells of the same intact fragment get none (their "
		"vertex and edge contacts of the tessellation are not interfaces, MODEL.md §1). Fragments are those of "
		":yref:`MoreauJeanSolver.fragmentOf`. Two cells of the same rigid fragment (:yref:`MoreauJeanSolver.rigidOf`) do not move relative to each other: their geometry is left as it was. Alert distance as for planes. With :yref:`pointPlacement<Ig2_Polyhedra_Polyhedra_CellContactGeom.pointPlacement>` "
		"= 'vertices' the points are instead the polygon's corners, at most 4 (those nearest a right angle), with equal shares, as LMGC90 places them.",
		((int, pointsPerInterface, 3, , "Contact points per interface on the inertia ellipse (>= 3); not used by the 'vertices' placement."))
		((std::string, pointPlacement, "ellipse", , "Where an interface's points go: 'ellipse' (default; pointsPerInterface points reproducing the polygon's area, centroid and second moment) or 'vertices' (the polygon's corners, at most 4, nearest a right angle first; shares s/n; LMGC90's face-to-face points)."))
		((Real, alertDistance, 0, , "Fixed alert distance between cells [m]; 0: automatic, alertSteps × dt × the largest relative speed of their vertices."))
		((Real, alertSteps, 2, , "Automatic alert distance in steps of relative motion."))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(Ig2_Polyhedra_Polyhedra_CellContactGeom);

class Ig2_Polyhedra_Wall_CellPlaneGeom : public IGeomFunctor {
public:
	bool go(const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r& shift2, const bool& force, const shared_ptr<Interaction>& I) override;
	FUNCTOR2D(Polyhedra, Wall);
	DEFINE_FUNCTOR_ORDER_2D(Polyhedra, Wall);
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Ig2_Polyhedra_Wall_CellPlaneGeom, IGeomFunctor,
		"Contact points of a cell with a :yref:`Wall` by the common-plane rule (:yref:`CellPlaneGeom`): the vertices that "
		"may reach the plane within the coming steps, at most :yref:`maxPoints<Ig2_Polyhedra_Wall_CellPlaneGeom.maxPoints>` "
		"of them (the closest, then those spanning the largest area: 1, 2 or 3 points for a vertex, edge or face landing). "
		"A vertex is a candidate when its distance to the plane is below the alert distance: "
		":yref:`alertDistance<Ig2_Polyhedra_Wall_CellPlaneGeom.alertDistance>` if positive, else "
		"alertSteps × dt × (the largest speed of a vertex of the cell), and never less than 1e-8 of the cell's size "
		"(so that a face resting on the plane keeps all its vertices despite round-off).",
		((Real, alertDistance, 0, , "Fixed alert distance [m]; 0: automatic (see alertSteps)."))
		((Real, alertSteps, 2, , "Automatic alert distance in steps of the cell's fastest vertex."))
		((int, maxPoints, 0, , "Largest number of contact points per cell and plane; 0 (default): every candidate vertex. With 3, a face landing keeps 3 of its vertices (LMGC90's triple contact), which lets a sliding block tip over an unsupported corner."))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(Ig2_Polyhedra_Wall_CellPlaneGeom);

class Ip2_BondedCellMat_BondedCellMat_CellContactPhys : public IPhysFunctor {
public:
	void go(const shared_ptr<Material>& m1, const shared_ptr<Material>& m2, const shared_ptr<Interaction>& I) override;
	FUNCTOR2D(BondedCellMat, BondedCellMat);
	// clang-format off
	YADE_CLASS_BASE_DOC(Ip2_BondedCellMat_BondedCellMat_CellContactPhys, IPhysFunctor,
		"Physics of a new contact (no cohesion: :yref:`CellContactPhys`). Against a plane (:yref:`CellPlaneGeom`) the plane's "
		"material sets mu, en and et (μ_plane); between cells the smaller value of the two materials is taken. Interfaces "
		"already carry their :yref:`BondedInterfacePhys` and are not touched.");
	// clang-format on
};
REGISTER_SERIALIZABLE(Ip2_BondedCellMat_BondedCellMat_CellContactPhys);

class Law2_CellContactGeom_CellContactPhys_MoreauJean : public LawFunctor {
public:
	// A contact whose points are all gone has ended; an interface (failed or not) stays for the whole run.
	bool go(shared_ptr<IGeom>& g, shared_ptr<IPhys>& p, Interaction*) override
	{
		return !static_cast<CellContactGeom&>(*g).points1.empty() || dynamic_cast<BondedInterfacePhys*>(p.get());
	}
	FUNCTOR2D(CellContactGeom, CellContactPhys);
	// clang-format off
	YADE_CLASS_BASE_DOC(Law2_CellContactGeom_CellContactPhys_MoreauJean, LawFunctor,
		"Keeps cell interactions alive in :yref:`InteractionLoop` while they have contact points (interfaces: always); their "
		"impulses are computed for all contact points together by :yref:`MoreauJeanSolver` (a non-smooth law cannot be "
		"applied pair by pair).");
	// clang-format on
};
REGISTER_SERIALIZABLE(Law2_CellContactGeom_CellContactPhys_MoreauJean);

} // namespace yade
