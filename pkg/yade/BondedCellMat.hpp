// Material of the rigid cells of a bonded-cell particle (MODEL.md §1–§3).
#pragma once
#include <core/Material.hpp>

namespace yade {

class BondedCellMat : public Material {
public:
	virtual ~BondedCellMat() {};

	// Throws std::invalid_argument naming the first attribute out of its range.
	void validate() const;

	// Largest relative displacements before failure (MODEL.md §2): G_f / C, infinite when C = 0.
	Real normalFailureOpening() const;
	Real tangentialFailureSlip() const;

	Real getDensity() const { return density; }
	void setDensity(Real value);

	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(BondedCellMat, Material,
		"Material of a rigid cell of a bonded-cell particle (yade-bcm). Face-sharing cells are joined by "
		"rigid-plastic cohesive interfaces with tensile strength :yref:`Cn<BondedCellMat.Cn>`, shear strength "
		":yref:`Ct<BondedCellMat.Ct>` and fracture energies :yref:`Gfn<BondedCellMat.Gfn>`, :yref:`Gft<BondedCellMat.Gft>`; "
		"an interface fails as a whole once the work it absorbed per unit area reaches the fracture energy, and then "
		"behaves as a Signorini–Coulomb contact with friction coefficient :yref:`mu<BondedCellMat.mu>`. Restitution "
		"coefficients act through Moreau's weighted velocities. Setting an attribute to a value outside its range "
		"raises ValueError and leaves the material unchanged. Density (inherited) must be > 0.",
		((Real, Cn, 1e6, Attr::triggerPostLoad, "Tensile strength C_n of intact interfaces [Pa], in [0, inf). Default 1 MPa."))
		((Real, Ct, 1e6, Attr::triggerPostLoad, "Shear strength C_t of intact interfaces [Pa], in [0, inf). Default 1 MPa."))
		((Real, Gfn, 1., Attr::triggerPostLoad, "Normal (mode I) fracture energy G_fn [J/m²], in [0, inf): an interface fails when C_n·Δ_n reaches it. Default 1 J/m²."))
		((Real, Gft, 1., Attr::triggerPostLoad, "Tangential (mode II) fracture energy G_ft [J/m²], in [0, inf): an interface fails when C_t·|Δ_t| reaches it. Default 1 J/m²."))
		((Real, mu, 0.4, Attr::triggerPostLoad, "Coulomb friction coefficient μ between cells no longer bonded (failed interfaces, new contacts) [-], in [0, inf). Default 0.4."))
		((Real, en, 0., Attr::triggerPostLoad, "Normal restitution coefficient e_n (Moreau's weighted velocity) [-], in [0, 1]. Default 0."))
		((Real, et, 0., Attr::triggerPostLoad, "Tangential restitution coefficient e_t (Moreau's weighted velocity) [-], in [0, 1]. Default 0."))
		((std::string, law, "reversible", Attr::triggerPostLoad, "Reading of the interface law (MODEL.md §2): 'reversible' (default; while an interface point is open or slipped it pulls back with C·s until closed, its work C·Δ is stored) or 'plastic' (the opening and slip are inelastic: kept when the motion stops or reverses, the point then sticks; the work is dissipated, energy term *plastic*)."))
		((std::string, failure, "interface", Attr::triggerPostLoad, "Granularity of failure: 'interface' (default, the paper's eqs. 4–5: the whole interface fails when its work per unit area Σ s_α C Δ_α / s reaches G_f) or 'point' (as LMGC90 decides it: each contact point fails on its own work C·Δ_α and becomes a Signorini–Coulomb point; the interface fails when all its points have)."))
		,
		/* ctor */ createIndex(); density = 2500; lastValid = Snapshot::of(*this);
		,
		/* py */
		.add_property("density", &BondedCellMat::getDensity, &BondedCellMat::setDensity,
			"Density of the cells [kg/m³], in (0, inf). Default 2500 (glass).")
		.def("normalFailureOpening", &BondedCellMat::normalFailureOpening,
			"Largest normal opening before failure, ℓ_n = Gfn/Cn [m] (inf if Cn = 0).")
		.def("tangentialFailureSlip", &BondedCellMat::tangentialFailureSlip,
			"Largest tangential slip before failure, ℓ_t = Gft/Ct [m] (inf if Ct = 0).")
	);
	// clang-format on
	REGISTER_CLASS_INDEX(BondedCellMat, Material);

private:
	// The last values that passed validation: restored when a Python assignment is rejected, so that a
	// caught ValueError never leaves an invalid material behind.
	struct Snapshot {
		Real        density, Cn, Ct, Gfn, Gft, mu, en, et;
		std::string law, failure;
		static Snapshot of(const BondedCellMat& m) { return Snapshot { m.density, m.Cn, m.Ct, m.Gfn, m.Gft, m.mu, m.en, m.et, m.law, m.failure }; }
		void            restore(BondedCellMat& m) const;
	};
	Snapshot lastValid;

public:
	void postLoad(BondedCellMat&);
};
REGISTER_SERIALIZABLE(BondedCellMat);

} // namespace yade
