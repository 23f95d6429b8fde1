// Physics of the solver's interactions: the law's parameters and per-point state (warm-start impulses,
// interface openings and slips).
#pragma once
#include "law/LocalSolvers.hpp"
#include <core/IPhys.hpp>
#include <vector>

namespace yade {

class CellContactPhys : public IPhys {
public:
	virtual ~CellContactPhys() {};
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(CellContactPhys, IPhys,
		"Signorini–Coulomb contact (no cohesion) between a cell and another cell or a plane, for :yref:`MoreauJeanSolver`.",
		((Real, mu, 0, , "Coulomb friction coefficient [-]."))
		((Real, en, 0, , "Normal restitution coefficient (Moreau's weighted velocity) [-]."))
		((Real, et, 0, , "Tangential restitution coefficient [-]."))
		((std::vector<Vector3r>, impulses, , Attr::readonly, "Last step's impulse of each point, in its frame (normal, tangent, normal×tangent) [N·s]."))
		((std::vector<int>, impulseKeys, , Attr::readonly, "Point keys of :yref:`impulses<CellContactPhys.impulses>` (see :yref:`CellContactGeom.keys`)."))
		((std::vector<Vector3r>, olderImpulses, , Attr::readonly, "The impulses of the step before :yref:`impulses<CellContactPhys.impulses>`, same keys (for MoreauJeanSolver.warmStartOrder = 2; empty when the keys changed)."))
		,
		/* ctor */ createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(CellContactPhys, IPhys);
};
REGISTER_SERIALIZABLE(CellContactPhys);

class BondedInterfacePhys : public CellContactPhys {
public:
	virtual ~BondedInterfacePhys() {};
	enum State { INTACT = 0, AT_THRESHOLD = 1, FAILED = 2 };
	int state() const;
	// MoreauJeanSolver.delassusEvery: its points' Delassus blocks and their factorised forms, kept between steps (not
	// saved: after a load they are computed again)
	struct DelassusCache {
		std::vector<bcm::law::Mat3>             blocks;
		std::vector<bcm::law::CohesiveOperator> operators;
		std::vector<char>                       kept;      // per point: whether blocks[k] holds one
		int                                     a = -1, b = -1; // the solver's bodies they were computed for
		bool                                    fixedA = false, fixedB = false; // whether those bodies were fixed then
		long                                    step = -1; // when
	};
	DelassusCache delassusCache;
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(BondedInterfacePhys, CellContactPhys,
		"Parameters and state of a cohesive interface of a bonded-cell particle (MODEL.md §2). Thresholds are "
		"stresses; each contact point carries at most Cn·s_α in tension and Ct·s_α in shear, opens or slips at "
		"that threshold, and the whole interface fails once its work per unit area reaches Gfn or Gft; it then "
		"acts as a Signorini–Coulomb contact with friction mu (inherited attributes).",
		((Real, Cn, 0, , "Tensile strength C_n [Pa]."))
		((Real, Ct, 0, , "Shear strength C_t [Pa]."))
		((Real, Gfn, 0, , "Normal fracture energy G_fn [J/m²]."))
		((Real, Gft, 0, , "Tangential fracture energy G_ft [J/m²]."))
		((bool, plastic, false, , "Plastic reading of the law (:yref:`BondedCellMat.law`): openings and slips are kept when the point sticks, their work is dissipated."))
		((Real, plasticWork, 0, Attr::readonly, "Plastic reading: work dissipated by the interface's points so far [J] (booked as *plastic* while intact, moved to *fracture* when it fails)."))
		((bool, pointFailure, false, , "Failure decided per point (:yref:`BondedCellMat.failure` = 'point'): a point whose own work C_n·Δ_n or C_t·|Δ_t| reaches Gfn or Gft becomes a Signorini–Coulomb point while the others stay cohesive; the interface fails when all its points have."))
		((std::vector<int>, failedPoints, , Attr::readonly, "Per point: 0 cohesive, 1 failed in the normal mode, 2 tangential (per-point failure; all equal to failureMode once the interface failed as a whole)."))
		((std::vector<Real>, pointWork, , Attr::readonly, "Plastic reading: work dissipated by each point so far [J]."))
		((Real, failedArea, 0, Attr::readonly, "Area of the interface's failed points [m²]: the whole area once it failed, the failed points' shares before (per-point failure)."))
		((bool, failed, false, Attr::readonly, "Whether the interface has failed (it is then a frictional contact)."))
		((int, failureMode, 0, Attr::readonly, "0: intact; 1: failed in the normal mode (G_n >= G_fn); 2: tangential."))
		((long, failureIter, -1, Attr::readonly, "Step at which the interface failed (-1: intact)."))
		((Real, fractureEnergy, 0, Attr::readonly, "Energy consumed by the interface's fracture [J]: stored in it when it failed (reversible reading), or dissipated by it until it failed (plastic)."))
		((std::vector<Real>, openings, , Attr::readonly, "Normal opening Δ_n of each point [m]."))
		((std::vector<Vector2r>, slips, , Attr::readonly, "Tangential slip Δ_t of each point, in (tangent, normal×tangent) [m]."))
		((Real, Gn, 0, Attr::readonly, "Normal work per unit area G_n = Σ s_α C_n Δ_nα / s [J/m²]."))
		((Real, Gt, 0, Attr::readonly, "Tangential work per unit area G_t = Σ s_α C_t |Δ_tα| / s [J/m²]."))
		((Real, peakWork, 0, Attr::readonly, "Largest fraction of its fracture energy the interface has reached, max over the steps so far of max(G_n/G_fn, G_t/G_ft) (per-point failure: of its points' own C_n Δ_n/G_fn, C_t |Δ_t|/G_ft); >= 1 once it failed. The reversible reading lets Δ return to 0, so Gn and Gt at the end do not show how near an intact interface came to failing: an intact one at 0.97 failed in a run whose solver error differed by a few percent (docs/speed_vs_error.md)."))
		,
		/* ctor */ createIndex();
		,
		/* py */ .add_property("state", &BondedInterfacePhys::state, "0: intact (no point opened or slipped), 1: yielded (some point has Δ ≠ 0 — in the plastic reading Δ is permanent, so such a point may now stick inside its caps: :yref:`MoreauJeanSolver.nAtThreshold` counts the points at their caps in the last step — or some point failed), 2: failed.")
	);
	// clang-format on
	REGISTER_CLASS_INDEX(BondedInterfacePhys, CellContactPhys);
};
REGISTER_SERIALIZABLE(BondedInterfacePhys);

// The solver's physics classes by YADE's class index, as asCellContactGeom (CellContactGeom.hpp): nullptr if `p` is none.
inline bool isCellContactPhys(const IPhys* p)
{
	if (!p) return false;
	const int k = p->getClassIndex();
	return k == CellContactPhys::getClassIndexStatic() || k == BondedInterfacePhys::getClassIndexStatic();
}
inline bool                       isBondedInterfacePhys(const IPhys* p) { return p && p->getClassIndex() == BondedInterfacePhys::getClassIndexStatic(); }
inline CellContactPhys*           asCellContactPhys(IPhys* p) { return isCellContactPhys(p) ? static_cast<CellContactPhys*>(p) : nullptr; }
inline BondedInterfacePhys*       asBondedInterfacePhys(IPhys* p) { return isBondedInterfacePhys(p) ? static_cast<BondedInterfacePhys*>(p) : nullptr; }
inline const BondedInterfacePhys* asBondedInterfacePhys(const IPhys* p) { return isBondedInterfacePhys(p) ? static_cast<const BondedInterfacePhys*>(p) : nullptr; }

} // namespace yade
