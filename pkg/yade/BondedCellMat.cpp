#include "BondedCellMat.hpp"
#include "common/Validation.hpp"
#include <limits>
#include <stdexcept>

namespace yade {

YADE_PLUGIN((BondedCellMat));

void BondedCellMat::validate() const
{
	using bcm::Range;
	bcm::requireInRange("BondedCellMat.density", density, Range::positive(), "density [kg/m³]");
	bcm::requireInRange("BondedCellMat.Cn", Cn, Range::nonNegative(), "tensile strength C_n [Pa]");
	bcm::requireInRange("BondedCellMat.Ct", Ct, Range::nonNegative(), "shear strength C_t [Pa]");
	bcm::requireInRange("BondedCellMat.Gfn", Gfn, Range::nonNegative(), "normal fracture energy G_fn [J/m²]");
	bcm::requireInRange("BondedCellMat.Gft", Gft, Range::nonNegative(), "tangential fracture energy G_ft [J/m²]");
	bcm::requireInRange("BondedCellMat.mu", mu, Range::nonNegative(), "friction coefficient μ");
	bcm::requireInRange("BondedCellMat.en", en, Range::closed(0, 1), "normal restitution e_n");
	bcm::requireInRange("BondedCellMat.et", et, Range::closed(0, 1), "tangential restitution e_t");
	if (law != "reversible" && law != "plastic")
		throw std::invalid_argument("BondedCellMat.law = '" + law + "' is invalid: must be 'reversible' or 'plastic'");
	if (failure != "interface" && failure != "point")
		throw std::invalid_argument("BondedCellMat.failure = '" + failure + "' is invalid: must be 'interface' or 'point'");
}

void BondedCellMat::Snapshot::restore(BondedCellMat& m) const
{
	m.density = density;
	m.Cn      = Cn;
	m.Ct      = Ct;
	m.Gfn     = Gfn;
	m.Gft     = Gft;
	m.mu      = mu;
	m.en      = en;
	m.et      = et;
	m.law     = law;
	m.failure = failure;
}

void BondedCellMat::postLoad(BondedCellMat&)
{
	try {
		validate();
	} catch (const std::invalid_argument&) {
		lastValid.restore(*this);
		throw;
	}
	lastValid = Snapshot::of(*this);
}

void BondedCellMat::setDensity(Real value)
{
	density = value;
	postLoad(*this);
}

Real BondedCellMat::normalFailureOpening() const { return Cn > 0 ? Gfn / Cn : std::numeric_limits<Real>::infinity(); }
Real BondedCellMat::tangentialFailureSlip() const { return Ct > 0 ? Gft / Ct : std::numeric_limits<Real>::infinity(); }

} // namespace yade
