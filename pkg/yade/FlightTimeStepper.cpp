#include "FlightTimeStepper.hpp"
#include "MoreauJeanSolver.hpp"
#include "common/Validation.hpp"
#include <core/Scene.hpp>
#include <stdexcept>

namespace yade {

YADE_PLUGIN((FlightTimeStepper));

void FlightTimeStepper::validate() const
{
	bcm::requireInRange("FlightTimeStepper.collisionStep", collisionStep, bcm::Range::nonNegative(), "step while anything touches [s] (0: O.dt)");
	bcm::requireInRange("FlightTimeStepper.flightSteps", flightSteps, bcm::Range { 1, 1e6, false, false }, "length of a step in flight, in collision steps");
}

void FlightTimeStepper::computeTimeStep(Scene* s)
{
	validate();
	if (collisionStep == 0) collisionStep = s->dt;
	MoreauJeanSolver* solver = nullptr;
	for (const auto& e : s->engines)
		if ((solver = dynamic_cast<MoreauJeanSolver*>(e.get()))) break;
	if (!solver) throw std::runtime_error("FlightTimeStepper: O.engines has no MoreauJeanSolver");
	solver->collisionStep = collisionStep;
	s->dt                 = !solver->touching ? flightSteps * collisionStep : collisionStep;
}

} // namespace yade
