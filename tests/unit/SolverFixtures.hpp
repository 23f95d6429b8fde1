// Pieces of the small contact problems the solver tests build: a fixed ground and a vertical cohesive link.
#pragma once
#include "solver/ContactProblem.hpp"

namespace fixtures {

// A fixed body: no velocity, no inverse mass or inertia.
inline bcm::solver::BodyDofs ground()
{
	bcm::solver::BodyDofs b;
	b.v.setZero();
	b.w.setZero();
	b.invMass.setZero();
	b.invInertia.setZero();
	b.fixed = true;
	return b;
}

// A cohesive point from body a up to body b at their centres (normal z, tangents x and y), caps 100, a reference velocity
// of -1 along z (one gravity impulse), no impulse yet; computeDelassus is the caller's, once the bodies are set.
inline bcm::solver::Point verticalLink(int a, int b)
{
	bcm::solver::Point p;
	p.a  = a;
	p.b  = b;
	p.ra = p.rb = bcm::solver::Vec3::Zero();
	p.frame << 0, 1, 0, 0, 0, 1, 1, 0, 0;
	p.shift.setZero();
	p.r.setZero();
	p.law        = bcm::solver::Law::Cohesive;
	p.tensionCap = p.shearCap = 100;
	p.mu                      = 0;
	p.uRef                    = bcm::solver::Vec3(0, 0, -1);
	return p;
}

} // namespace fixtures
