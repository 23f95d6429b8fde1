// A cohesive interface between two face-sharing cells of a bonded-cell particle: its geometry
// (attached to both cells) and its physical parameters.  Created by the particle builder
// (bcm.build_particle / bcm.build_cells), never by the collider.
#pragma once
#include <core/IGeom.hpp>
#include <core/IPhys.hpp>
#include <vector>

namespace yade {

class BondedInterfaceGeom : public IGeom {
public:
	virtual ~BondedInterfaceGeom() {};
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(BondedInterfaceGeom, IGeom,
		"Geometry of a cohesive interface (a face shared by two cells) of a bonded-cell particle, stored in the "
		"bodies' local frames so that it moves with the cells. Polygon vertices are counter-clockwise around the "
		"normal, which points from body 1 (:yref:`Interaction.id1`) to body 2.",
		((Real, area, 0, , "Area s of the interface [m²]."))
		((std::vector<Vector3r>, polygon1, , , "Vertices of the interface polygon in body 1's local frame [m]."))
		((Vector3r, normal1, Vector3r::UnitX(), , "Unit normal, from body 1 towards body 2, in body 1's local frame."))
		((Vector3r, centroid1, Vector3r::Zero(), , "Area centroid of the interface in body 1's local frame [m]."))
		((Vector3r, centroid2, Vector3r::Zero(), , "Area centroid of the interface in body 2's local frame [m]."))
		,
		/* ctor */ createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(BondedInterfaceGeom, IGeom);
};
REGISTER_SERIALIZABLE(BondedInterfaceGeom);

class BondedInterfacePhys : public IPhys {
public:
	virtual ~BondedInterfacePhys() {};
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(BondedInterfacePhys, IPhys,
		"Parameters and state of a cohesive interface of a bonded-cell particle (MODEL.md §2). Thresholds are "
		"stresses; the interface carries at most Cn·s in tension and Ct·s in shear and fails as a whole once "
		"the work per unit area reaches Gfn or Gft; it then acts as a Signorini–Coulomb contact with friction mu.",
		((Real, Cn, 0, , "Tensile strength C_n [Pa]."))
		((Real, Ct, 0, , "Shear strength C_t [Pa]."))
		((Real, Gfn, 0, , "Normal fracture energy G_fn [J/m²]."))
		((Real, Gft, 0, , "Tangential fracture energy G_ft [J/m²]."))
		((Real, mu, 0, , "Friction coefficient once failed [-]."))
		((Real, en, 0, , "Normal restitution coefficient [-]."))
		((Real, et, 0, , "Tangential restitution coefficient [-]."))
		((bool, failed, false, , "Whether the interface has failed (it is then a frictional contact)."))
		,
		/* ctor */ createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(BondedInterfacePhys, IPhys);
};
REGISTER_SERIALIZABLE(BondedInterfacePhys);

} // namespace yade
