"""Scene helpers: the standard engine list of the bonded-cell model, a rigid plane, the energy budget."""
import math

from yade import O, utils
from yade.wrapper import (FlightTimeStepper, Bo1_Polyhedra_SweptAabb, Bo1_Wall_Aabb, CellCellGeom, BondedCellMat, ForceResetter,
                          Ig2_Polyhedra_Polyhedra_CellContactGeom, Ig2_Polyhedra_Wall_CellPlaneGeom,
                          InsertionSortCollider, InteractionLoop, Ip2_BondedCellMat_BondedCellMat_CellContactPhys,
                          Law2_CellContactGeom_CellContactPhys_MoreauJean, MoreauJeanSolver)

from yade.minieigenHP import Vector3

from . import checks

#: O.energy names written by MoreauJeanSolver, and what they hold (docs/model.md, "Energy budget").
ENERGY_TERMS = ("kinetic", "gravWork", "extForceWork", "interfaceStored", "plastic", "fracture", "frictionPlane",
                "frictionCells", "collisionPlane", "collisionCells", "inertiaRotation", "imposedWork")
#: sums of terms that energy_budget also reports (not counted twice in its total)
ENERGY_SUMS = {"friction": ("frictionPlane", "frictionCells"), "collision": ("collisionPlane", "collisionCells")}


def engines(gravity=(0, 0, -9.81), tolerance=1e-6, max_sweeps=1000, points_per_interface=3, point_placement="ellipse",
            alert_distance=0.0,
            bound_margin=0.0, max_plane_points=0, flight_steps=1, flight_sweeps=100, label="solver", **solver_options):
    """The engine list of a bonded-cell simulation; reads as the algorithm:

        ForceResetter -> collider (bounds of cells and walls) -> InteractionLoop (contact points of
        interfaces and of cell-plane contacts, their physics) -> MoreauJeanSolver (all impulses, motion).

    Bounding boxes are enlarged by the distance each cell travels in 3 steps (plus bound_margin [m]),
    so that the collider proposes cell-plane pairs before they touch. point_placement: 'ellipse'
    (points_per_interface points on each interface's inertia ellipse) or 'vertices' (its corners, at most 4).
    flight_steps > 1: the list starts with a FlightTimeStepper, which makes a step after one in which nothing touched
    and nothing failed flight_steps × O.dt long (a contact shortens it to O.dt again: every collision lasts O.dt); a long
    step whose NLGS took more than flight_sweeps sweeps ends the flight until a step touches again.
    """
    if point_placement not in ("ellipse", "vertices"):
        raise ValueError("point_placement = %r is invalid: must be 'ellipse' or 'vertices'" % (point_placement,))
    gravity = checks.vector3("gravity", gravity)
    checks.non_negative("bound_margin", bound_margin)
    checks.non_negative("alert_distance", alert_distance)
    flight_steps = checks.integer("flight_steps", flight_steps, 1)
    flight_sweeps = checks.integer("flight_sweeps", flight_sweeps, 0)
    return ([FlightTimeStepper(flightSteps=flight_steps, flightSweeps=flight_sweeps)] if flight_steps > 1 else []) + [
        ForceResetter(),
        InsertionSortCollider([Bo1_Polyhedra_SweptAabb(margin=bound_margin), Bo1_Wall_Aabb()], verletDist=0),
        InteractionLoop(
            [Ig2_Polyhedra_Polyhedra_CellContactGeom(pointsPerInterface=checks.integer("points_per_interface", points_per_interface, 3),
                                                     pointPlacement=point_placement),
             Ig2_Polyhedra_Wall_CellPlaneGeom(alertDistance=alert_distance, maxPoints=checks.integer("max_plane_points", max_plane_points, 0))],
            [Ip2_BondedCellMat_BondedCellMat_CellContactPhys()],
            [Law2_CellContactGeom_CellContactPhys_MoreauJean()]),
        MoreauJeanSolver(gravity=gravity, tolerance=tolerance, maxSweeps=max_sweeps, label=label, **solver_options),
    ]


def add_plane(z=0.0, material=None, mu=0.4):
    """A fixed horizontal rigid plane (YADE Wall) at height z, interacting from above; its material sets
    the cell-plane friction (mu = μ_plane) and restitution. Returns the body id."""
    if material is None:
        material = BondedCellMat(mu=checks.non_negative("mu", mu))
    return O.bodies.append(utils.wall(checks.real("z", z), axis=2, sense=1, material=material))


def place_above_plane(particle, gap=0.0, velocity=(0, 0, 0), z=0.0):
    """Moves the particle's cells together so that their lowest vertex is `gap` [m] above the plane at
    height z, and gives them all `velocity` [m/s]. Returns the height of the lowest vertex."""
    gap = checks.real("gap", gap)
    velocity = Vector3(*checks.vector3("velocity", velocity))
    lowest = min((O.bodies[i].state.pos + O.bodies[i].state.ori * v)[2] for i in particle.cell_ids for v in O.bodies[i].shape.v)
    shift = Vector3(0, 0, z + gap - lowest)
    for i in particle.cell_ids:
        O.bodies[i].state.pos += shift
        O.bodies[i].state.vel = Vector3(velocity)
    return z + gap


def kinetic_energy(ids=None):
    """Translational + rotational kinetic energy of the dynamic bodies (all, or `ids`) [J]."""
    total = 0.0
    for b in (O.bodies if ids is None else (O.bodies[i] for i in ids)):
        if b is None or not b.dynamic:
            continue
        R = b.state.ori.toRotationMatrix()
        I = R * Matrix3_diag(b.state.inertia) * R.transpose()
        total += 0.5 * b.state.mass * b.state.vel.squaredNorm() + 0.5 * b.state.angVel.dot(I * b.state.angVel)
    return total


def Matrix3_diag(v):
    from yade.minieigenHP import Matrix3
    return Matrix3(v[0], 0, 0, 0, v[1], 0, 0, 0, v[2])


def energy_budget(initial_total):
    """The energy terms of O.energy (zero when absent), their sum, and the closure error relative to
    `initial_total` (the kinetic energy + stored energy before the run)."""
    terms = {name: (O.energy[name] if name in O.energy.keys() else 0.0) for name in ENERGY_TERMS}
    total = math.fsum(terms.values())
    scale = max(abs(initial_total), math.fsum(abs(v) for v in terms.values()), 1e-300)
    for name, parts in ENERGY_SUMS.items():
        terms[name] = math.fsum(terms[p] for p in parts)
    terms["total"] = total
    terms["closure_error"] = abs(total - initial_total) / scale
    return terms
