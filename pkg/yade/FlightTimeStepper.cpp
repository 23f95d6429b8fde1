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
	bcm::requireInRange("FlightTimeStepper.flightSweeps", flightSweeps, bcm::Range::nonNegative(), "NLGS sweeps of a long step above which the flight ends");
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
	// s->dt is still the last step's length here (a shortened step touched).  A flight's first long steps solve again
	// from impulses of a step flightSteps times shorter and may take many sweeps: the guard arms at the first long step
	// within flightSweeps, and a later one above it ends the flight.
	if (solver->touching) flightEnded = flightArmed = false;
	else if (!flightEnded && s->dt > collisionStep) {
		if (solver->sweeps <= flightSweeps) flightArmed = true;
		else if (flightArmed) {
			flightEnded = true;
			++flightsEnded;
		}
	}
	s->dt = !solver->touching && !flightEnded ? flightSteps * collisionStep : collisionStep;
}

} // namespace yade
