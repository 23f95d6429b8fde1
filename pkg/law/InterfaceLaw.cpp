#include "InterfaceLaw.hpp"
#include <algorithm>
#include <cmath>

namespace bcm {
namespace law {

	void accumulate(CohesivePoint& q, const Vec3& r, const Vec3& uPlus, double h, double tensionCap, double shearCap, Reading reading)
	{
		const bool keep = reading == Reading::Plastic;
		if (!atTensionCap(r, tensionCap)) {
			if (!keep) q.opening = 0;
		} else q.opening = std::max(keep ? q.opening : 0., q.opening + h * uPlus[0]);
		if (!atShearCap(r, shearCap)) {
			if (!keep) q.slip.setZero();
		} else q.slip += h * uPlus.tail<2>();
	}

	Work interfaceWork(const std::vector<CohesivePoint>& points, const InterfaceParameters& p)
	{
		double area = 0, n = 0, t = 0;
		for (const CohesivePoint& q : points) {
			area += q.area;
			n += q.area * q.opening;
			t += q.area * q.slip.norm();
		}
		if (!(area > 0)) return Work { 0, 0 };
		return Work { p.Cn * n / area, p.Ct * t / area };
	}

	Failure failureMode(const Work& w, const InterfaceParameters& p)
	{
		if (w.Gn >= p.Gfn) return Failure::Normal;
		if (w.Gt >= p.Gft) return Failure::Tangential;
		return Failure::None;
	}

	double workFraction(const Work& w, const InterfaceParameters& p)
	{
		auto fraction = [](double work, double energy) { return energy > 0 ? work / energy : 1.0; };
		return std::max(fraction(w.Gn, p.Gfn), fraction(w.Gt, p.Gft));
	}

	double storedEnergy(const std::vector<CohesivePoint>& points, const InterfaceParameters& p)
	{
		double e = 0;
		for (const CohesivePoint& q : points) e += storedEnergy(q, p);
		return e;
	}

} // namespace law
} // namespace bcm
