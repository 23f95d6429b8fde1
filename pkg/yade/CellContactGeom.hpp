// Geometry of the interactions the Moreau–Jean solver handles: sets of contact points between a cell
// and another cell or a plane.  Ig2 functors fill the world-frame part at the start of each step.
#pragma once
#include <core/IGeom.hpp>
#include <vector>

namespace yade {

class CellContactGeom : public IGeom {
public:
	virtual ~CellContactGeom() {};
	Real gap(size_t k) const { return (points2[k] - points1[k]).dot(normal); }
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(CellContactGeom, IGeom,
		"Contact points between body 1 (:yref:`Interaction.id1`) and body 2, for :yref:`MoreauJeanSolver`. "
		"Point k is the material point points1[k] of body 1 facing points2[k] of body 2; its gap is "
		"(points2[k]-points1[k])·normal. World frame, as of the start of the current step.",
		((Vector3r, normal, Vector3r::UnitX(), Attr::readonly, "Unit normal, from body 1 towards body 2 (world)."))
		((Vector3r, tangent, Vector3r::UnitY(), Attr::readonly, "First unit tangent (world); the second is normal × tangent."))
		((std::vector<Vector3r>, points1, , Attr::readonly, "Contact points on body 1 (world) [m]."))
		((std::vector<Vector3r>, points2, , Attr::readonly, "Contact points on body 2 (world) [m]."))
		((std::vector<Real>, weights, , Attr::readonly, "Area share of each point (interfaces) [m²], or 1 (contacts)."))
		((std::vector<int>, keys, , Attr::readonly, "Identity of each point across steps (point index or vertex id), for warm starts."))
		((Vector3r, separatingAxis, Vector3r::Zero(), Attr::readonly, "Cells apart at the last detection: the axis along which they were then more than the alert distance apart (zero: none). The next detection projects both cells on it first and, if they still are, stops there: the full search (:yref:`Ig2_Polyhedra_Polyhedra_CellContactGeom`) is for pairs that may touch."))
		,
		/* ctor */ createIndex();
		,
		/* py */ .def("gaps", &CellContactGeom::pyGaps, "Gap of each point [m] (negative: penetration).")
	);
	// clang-format on
	std::vector<Real> pyGaps() const
	{
		std::vector<Real> g;
		for (size_t k = 0; k < points1.size(); ++k) g.push_back(gap(k));
		return g;
	}
	REGISTER_CLASS_INDEX(CellContactGeom, IGeom);
};
REGISTER_SERIALIZABLE(CellContactGeom);

class BondedInterfaceGeom : public CellContactGeom {
public:
	virtual ~BondedInterfaceGeom() {};
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(BondedInterfaceGeom, CellContactGeom,
		"Geometry of a cohesive interface (a face shared by two cells) of a bonded-cell particle, stored in the "
		"bodies' local frames so that it moves with the cells. Polygon vertices are counter-clockwise around the "
		"normal, which points from body 1 (:yref:`Interaction.id1`) to body 2. Its contact points are fixed "
		"material points of both cells, chosen by :yref:`Ig2_Polyhedra_Polyhedra_CellContactGeom` on first use.",
		((Real, area, 0, , "Area s of the interface [m²]."))
		((std::vector<Vector3r>, polygon1, , , "Vertices of the interface polygon in body 1's local frame [m]."))
		((Vector3r, normal1, Vector3r::UnitX(), , "Unit normal, from body 1 towards body 2, in body 1's local frame."))
		((Vector3r, centroid1, Vector3r::Zero(), , "Area centroid of the interface in body 1's local frame [m]."))
		((Vector3r, centroid2, Vector3r::Zero(), , "Area centroid of the interface in body 2's local frame [m]."))
		((Vector3r, tangent1, Vector3r::Zero(), Attr::readonly, "First tangent of the interface frame in body 1's local frame (set with the points)."))
		((std::vector<Vector3r>, local1, , Attr::readonly, "Contact points in body 1's local frame [m] (empty until first use)."))
		((std::vector<Vector3r>, local2, , Attr::readonly, "The same material points in body 2's local frame [m]."))
		,
		/* ctor */ createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(BondedInterfaceGeom, CellContactGeom);
};
REGISTER_SERIALIZABLE(BondedInterfaceGeom);

class CellCellGeom : public CellContactGeom {
public:
	virtual ~CellCellGeom() {};
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(CellCellGeom, CellContactGeom,
		"Contact between two cells that share no interface (they belong to different fragments), by the common-plane rule: "
		"normal of the separating axis of largest separation, points at the overlap of the two cells' support features "
		"(1 point for a vertex, 2 for an edge, the overlap polygon's vertices for a face).",
		((Real, separation, 0, Attr::readonly, "Signed distance between the two cells' support planes [m] (negative: overlap); for cells apart, their distance along the axis that showed it (a lower bound of their distance)."))
		,
		/* ctor */ createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(CellCellGeom, CellContactGeom);
};
REGISTER_SERIALIZABLE(CellCellGeom);

class CellPlaneGeom : public CellContactGeom {
public:
	virtual ~CellPlaneGeom() {};
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(CellPlaneGeom, CellContactGeom,
		"Contact of a cell (body 1) with a plane (:yref:`Wall`, body 2): the cell's vertices near the plane (common-plane "
		"rule: 1, 2 or 3 points for a vertex, edge or face landing); points2 are their projections on the plane; "
		"keys are the vertex indices.",
		,
		/* ctor */ createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(CellPlaneGeom, CellContactGeom);
};
REGISTER_SERIALIZABLE(CellPlaneGeom);

// The solver's geometry classes recognised by YADE's class index (one virtual call and integer comparisons) instead of
// dynamic_cast, which across shared libraries walks the hierarchy comparing type names: the engine, the functors and the
// fragments' checks look at every interaction several times a step (~2 % of a slow impact's time).  nullptr if `g` is
// none of them.
inline bool isCellContactGeom(const IGeom* g)
{
	if (!g) return false;
	const int k = g->getClassIndex();
	return k == CellContactGeom::getClassIndexStatic() || k == BondedInterfaceGeom::getClassIndexStatic() || k == CellCellGeom::getClassIndexStatic()
	        || k == CellPlaneGeom::getClassIndexStatic();
}
inline bool                    isCellPlaneGeom(const IGeom* g) { return g && g->getClassIndex() == CellPlaneGeom::getClassIndexStatic(); }
inline CellContactGeom*        asCellContactGeom(IGeom* g) { return isCellContactGeom(g) ? static_cast<CellContactGeom*>(g) : nullptr; }
inline const CellContactGeom*  asCellContactGeom(const IGeom* g) { return isCellContactGeom(g) ? static_cast<const CellContactGeom*>(g) : nullptr; }
inline BondedInterfaceGeom*    asBondedInterfaceGeom(IGeom* g) { return g && g->getClassIndex() == BondedInterfaceGeom::getClassIndexStatic() ? static_cast<BondedInterfaceGeom*>(g) : nullptr; }
inline CellCellGeom*           asCellCellGeom(IGeom* g) { return g && g->getClassIndex() == CellCellGeom::getClassIndexStatic() ? static_cast<CellCellGeom*>(g) : nullptr; }

} // namespace yade
