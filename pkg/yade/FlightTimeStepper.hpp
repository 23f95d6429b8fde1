// Longer steps while nothing touches: in rigid contact dynamics the step is the collision duration (MODEL.md §3),
// but a particle or its fragments in free flight, held together by their interfaces alone, have no collision to
// resolve, and the steps of that flight only integrate the motion.
#pragma once
#include <core/TimeStepper.hpp>

namespace yade {

class MoreauJeanSolver;

class FlightTimeStepper : public TimeStepper {
public:
	void computeTimeStep(Scene*) override;
	void validate() const; // throws std::invalid_argument naming the setting out of range

	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(FlightTimeStepper, TimeStepper,
		"Sets each step's length for a :yref:`MoreauJeanSolver` (put it first in O.engines): :yref:`collisionStep<FlightTimeStepper.collisionStep>` "
		"while anything touches, :yref:`flightSteps<FlightTimeStepper.flightSteps>` times that while nothing does. With rigid bodies and "
		"e = 0 a collision is resolved within one step, so the step is the collision duration; a step after one whose problem had no "
		"cohesionless point (contact, failed interface or point, plane) and in which no interface failed has no collision to resolve "
		"and is made longer. Bounds and alert distances of that step are computed for its length; if its problem nevertheless has a "
		"cohesionless point that can close within it, the solver shortens it to collisionStep before solving "
		"(:yref:`MoreauJeanSolver.shortenedSteps`), so that every collision still lasts collisionStep.",
		((Real, collisionStep, 0, , "The step while anything touches [s], >= 0; 0: O.dt at the first step. The stepper sets O.dt at every step: to change the step, change this, not O.dt."))
		((int, flightSteps, 10, , "Length of a step in flight, in collisionSteps, >= 1 (1: every step collisionStep long)."))
		((int, flightSweeps, 100, , "A long step whose NLGS took more than this many sweeps, after one of the same flight took at most that many, ends the flight, >= 0: the following steps are collisionStep long until one touches (:yref:`MoreauJeanSolver.touching`). Such a step is a flying mechanism at work (cells moving against their interfaces' caps), whose dissipation depends on the step length; the first long steps of a flight are exempt until one takes at most flightSweeps, because they solve again from the impulses of a shorter step (docs/benchmarks.md, 'Flight steps')."))
		((bool, flightArmed, false, Attr::readonly, "Whether a long step of the present flight took at most :yref:`flightSweeps<FlightTimeStepper.flightSweeps>` sweeps (from then on a long step above it ends the flight)."))
		((bool, flightEnded, false, Attr::readonly, "Whether the present flight was ended by a long step above :yref:`flightSweeps<FlightTimeStepper.flightSweeps>` sweeps (steps are collisionStep until one touches)."))
		((long, flightsEnded, 0, Attr::readonly, "Flights ended that way since the stepper was created."))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(FlightTimeStepper);

} // namespace yade
