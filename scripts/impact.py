"""Impact test (the main job): a bonded-cell particle dropped on a rigid plane; one JSON object out.

    scripts/yade-bcm -n -x scripts/impact.py [options]

Defaults are the paper's (100 cells, D = 1 mm, C_n = C_t = 1 MPa, G_f = 1 J/m², μ_plane = 0.4,
e = 0) and the README's for what the paper leaves open (density 2500 kg/m³, μ = 0.4, tol 1e-4, the
time step = the elastic collision duration D sqrt(ρ/E) with E = 70 GPa, the "quiet" end criterion).
Progress goes to stderr; the JSON to --out (or stdout).
"""
import argparse
import json
import sys

import bcm.checks
from bcmpost.paths import cannot_write
from bcm.impact import CONVERGENCE_MEASURES, ImpactSettings, run

D = ImpactSettings()
parser = argparse.ArgumentParser(prog="impact.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
add = parser.add_argument
add("--velocity", type=float, default=D.velocity, help="impact speed v [m/s] (default %(default)s)")
add("--cells", type=int, default=D.cells, help="number of Voronoi cells (default %(default)s)")
add("--seed", type=int, default=D.seed, help="tessellation and orientation seed (default %(default)s)")
add("--diameter", type=float, default=D.diameter, help="particle diameter D [m] (default %(default)s)")
add("--density", type=float, default=D.density, help="density [kg/m^3] (default %(default)s)")
add("--young", type=float, default=D.young, help="Young's modulus E [Pa], sets the default dt (default %(default)s)")
add("--Cn", type=float, default=D.Cn, help="normal strength C_n [Pa] (default %(default)s)")
add("--Ct", type=float, default=D.Ct, help="tangential strength C_t [Pa] (default %(default)s)")
add("--Gf", type=float, help="fracture energy G_f [J/m^2] for both modes (default %s)" % D.Gfn)
add("--Gfn", type=float, help="normal fracture energy [J/m^2] (default: --Gf)")
add("--Gft", type=float, help="tangential fracture energy [J/m^2] (default: --Gf)")
add("--law", default=D.law, choices=("reversible", "plastic"),
    help="reading of the interface law: open/slipped points pull back and store their work, or keep it as inelastic "
         "displacement and dissipate it (default %(default)s)")
add("--failure", default=D.failure, choices=("interface", "point"),
    help="what fails: the whole interface on its mean work (the paper's eqs. 4-5), or each contact point on its own "
         "work, as LMGC90 decides it (default %(default)s)")
add("--interface-points", default=D.interface_points, choices=("ellipse", "vertices"),
    help="an interface's contact points: on its inertia ellipse (--points-per-interface of them), or at its corners, "
         "at most 4, as LMGC90 places them (default %(default)s)")
add("--psi", type=float, help="C_t/C_n; sets --Ct from --Cn")
add("--mu", type=float, default=D.mu, help="friction between cells no longer bonded (default %(default)s)")
add("--mu-plane", type=float, default=D.mu_plane, help="particle-plane friction (default %(default)s)")
add("--en", type=float, default=D.en, help="normal restitution of every contact, in [0, 1] (default %(default)s)")
add("--et", type=float, default=D.et, help="tangential restitution, in [-1, 1] (default %(default)s)")
add("--dt", type=float, help="time step = collision duration [s] (default: D sqrt(density/young))")
add("--theta", type=float, default=D.theta, help="theta of the position update, in (0, 1] (default %(default)s)")
add("--solver", default=D.solver, choices=("newton", "nlgs"),
    help="step solver: proximal Newton in body velocities, or nonlinear Gauss-Seidel (default %(default)s)")
add("--tol", type=float, default=D.tol, help="solver tolerance (default %(default)s)")
add("--convergence", default=D.convergence, choices=CONVERGENCE_MEASURES,
    help="NLGS convergence measure: the corrections a sweep still made ('velocity'), the impulses' change ('impulse'), "
         "the laws' natural residual after the sweep ('residual'), or either of 'velocity' and 'residual' "
         "('velocityOrResidual') (default %(default)s)")
add("--max-iterations", type=int, default=D.max_iterations, help="Newton iterations per step (--solver newton, or a step NLGS handed over: --newton-after) before NLGS takes the step (back) over (default %(default)s)")
add("--newton-rho", type=float, default=D.newton_rho, help="Newton's proximal step, in units of each point's compliance (default %(default)s)")
add("--newton-test-rho", type=float, default=D.newton_test_rho, help="the proximal step, in units of each point's compliance, of the laws' residual by which Newton accepts a step: 1 is NLGS's residual test, larger is more lenient (default %(default)s)")
add("--impact-tol", type=float, default=D.impact_tol,
    help="solver tolerance, at most --tol, over the impact's first --impact-steps steps, where the solver's error sets the "
         "fragments' paths: there the main job takes the tight reference's D_w (default: 3e-6, or --tol if smaller)")
add("--impact-steps", type=int, default=D.impact_steps, help="steps from the first contact solved to --impact-tol, on one domain (default %(default)s)")
add("--max-sweeps", type=int, default=D.max_sweeps, help="NLGS sweep limit per step (default %(default)s)")
add("--no-warm-start", dest="warm_start", action="store_false", help="start every step's NLGS from zero impulses")
add("--warm-start-order", type=int, default=D.warm_start_order, choices=(1, 2),
    help="warm start from the last step's impulses (1) or extrapolated from the last two steps (2) (default %(default)s)")
add("--sweep-order", default=D.sweep_order, choices=("forward", "alternating", "random"), help="NLGS sweep order (default %(default)s)")
add("--domains", type=int, default=D.domains,
    help="NLGS: bodies split into this many slabs, the even ones swept side by side, then the odd ones (results depend "
         "on it, not on threads) (default: 4 on two threads or more, yade -j2, else 1)")
add("--slabs-share", type=float, default=D.slabs_share,
    help="with --domains > 1: a step is solved in slabs only if its largest independent part holds at least this share of "
         "its points, else its parts side by side, each on one domain (0: always slabs; default %(default)s)")
add("--threads", type=int, default=D.threads, help="threads solving the domains; 0: yade -jN (default %(default)s)")
add("--rigid-after", type=float, default=D.rigid_after,
    help="a fragment whose cells saw no failure for this long [s], or none since the impact, moves as one rigid body (default: never; counted in "
         "steps of dt, so steps in flight, --flight-steps, make the wait longer)")
add("--rigid-wake-speed", type=float, default=D.rigid_wake_speed,
    help="a rigid fragment with a contact closing faster than this [m/s] moves on its own cells (in that step, or with "
         "--rigid-wake-restarts for --rigid-after after it; default: 0.01 x velocity)")
add("--rigid-wake-restarts", action=argparse.BooleanOptionalAction, default=D.rigid_wake_restarts,
    help="with --rigid-after: such a contact restarts the fragment's count like a failure, so that it stays on its own "
         "cells for --rigid-after after the collision; else it is freed for that step only (default %(default)s)")
add("--rigid-intact", action=argparse.BooleanOptionalAction, default=D.rigid_intact,
    help="an intact fragment none of whose points opened or slipped moves as one rigid body when its inner impulses "
         "stay inside their caps, checked every step, else the step is solved again with its cells free (default %(default)s)")
add("--independent-parts", action=argparse.BooleanOptionalAction, default=D.independent_parts,
    help="the parts of a step's problem that share no moving body (fragments no longer touching) solved one after the "
         "other, each to its own tolerance; else all of it as one (default %(default)s)")
add("--flight-steps", type=int, default=D.flight_steps,
    help="a step after one in which nothing touched and nothing failed is this many dt long (FlightTimeStepper); "
         "a contact shortens it to dt, so that every collision lasts dt; 1: every step dt (default %(default)s)")
add("--flight-sweeps", type=int, default=D.flight_sweeps,
    help="a long step whose NLGS took more sweeps than this ends the flight: steps are dt again until one touches "
         "(default %(default)s)")
add("--relaxation", type=float, default=D.relaxation, help="NLGS relaxation, in (0, 2) (default %(default)s)")
add("--anderson", type=int, default=D.anderson, help="Anderson acceleration depth, 0: plain NLGS (default %(default)s)")
add("--anderson-restart", type=float, default=D.anderson_restart,
    help="growth of a sweep's measure over the last one that restarts Anderson's memory, >= 1 (default %(default)s; 1: every rise)")
add("--check-every", type=int, default=D.check_every,
    help="NLGS tests convergence every that many sweeps only (LMGC90: 50) (default %(default)s)")
add("--compression-passes", type=int, default=D.compression_passes,
    help="NLGS: passes more after each sweep over the points carrying compression (contacts, closed interfaces), 0: plain "
         "sweeps (default %(default)s)")
add("--velocity-floor", type=float,
    help="NLGS and Newton: least reference velocity of a point in the convergence measures [m/s], >= 0 (default 0.1 * "
         "velocity: the steps after the fracture are solved to tol times it, not to tol times their own small velocities)")
add("--flight-tol", type=float, default=D.flight_tol,
    help="tolerance of the steps in which nothing touches anything (the particle or its fragments in flight), if larger "
         "than --tol; 0: --tol (default %(default)s)")
add("--newton-after", type=int, default=D.newton_after,
    help="nlgs: a step still unsolved after this many sweeps goes to the proximal Newton solver, started from NLGS's "
         "iterate (at most --max-iterations), and back to NLGS if Newton does not converge; 0: never (default %(default)s)")
add("--delassus-every", type=int, default=D.delassus_every,
    help="steps an intact interface's points keep their Delassus blocks before computing them again, >= 1 (1: every "
         "step; default %(default)s): the law's solution does not depend on the block its local solves use")
add("--points-per-interface", type=int, default=D.points_per_interface, help="points per interface, >= 3 (default %(default)s)")
add("--quiet", type=float, default=D.quiet, help="end when contacts dissipate < quiet * W_k- over the window (default %(default)s)")
add("--window", type=float, help="window of the end criterion [s] (default D/v)")
add("--end-guard", action=argparse.BooleanOptionalAction, default=D.end_guard,
    help="before a quiet end, predict the fragments' rigid motions over the next window and go on while one would touch "
         "the plane or approach another fragment (default: %(default)s)")
add("--guard-energy", type=float, default=D.guard_energy,
    help="leave out of the look-ahead (--end-guard, --flight-end) the slowest fragments whose kinetic energies add up to "
         "at most this fraction of W_k-: their contacts cannot take more from the motion (default %(default)s; 0: every "
         "fragment counts)")
add("--flight-end", action=argparse.BooleanOptionalAction, default=D.flight_end,
    help="also end once no fragment has touched another or the plane for 20 steps (the particle or its fragments in free "
         "flight; cracks inside a fragment do not count) and their predicted rigid motions touch nothing within the next "
         "window (default: %(default)s)")
add("--max-time", type=float, help="stop at this time after contact at the latest [s] (default 20 D/v)")
add("--end-time", type=float, help="instead: run exactly this long after contact [s] (to compare runs at one instant)")
add("--shape", default=D.shape, choices=("icosahedron", "sphere"), help="particle shape (default %(default)s)")
add("--landing", default=D.landing, choices=("random", "vertex", "edge", "face"),
    help="orientation: random from the seed (default), or an icosahedron's vertex, edge or face down")
add("--vtk", metavar="DIR", help="ParaView snapshots every --vtk-every steps into DIR (open DIR/run.pvd)")
add("--vtk-every", type=int, default=20, help="steps between snapshots (default %(default)s)")
add("--dump", metavar="DIR", help="write the contact problem of every step above --dump-above NLGS sweeps into DIR, "
    "to be solved again by build/bcm_solve_problem (docs/solver.md)")
add("--dump-above", type=int, default=1000, help="sweeps above which a step is written by --dump (default %(default)s)")
add("--out", metavar="FILE.json", help="write the JSON here (default: stdout)")
add("--plot", metavar="FILE.png", help="also plot the energy budget over time into this PNG")
add("--history", type=int, default=0, metavar="K", help="record the energies every K steps in the JSON (default: off; 10 with --plot)")
args = parser.parse_args(sys.argv[1:])


def fail(message):
    sys.stderr.write("impact.py: error: %s\n" % message)
    sys.exit(2)


def writable(option, path):
    """Checked before the run, so that no run is lost to a bad path."""
    reason = cannot_write(path)
    if reason:
        fail("%s %s: cannot write there (%s)" % (option, path, reason))


for option, path in (("--out", args.out), ("--plot", args.plot)):
    if path:
        writable(option, path)
Gf = D.Gfn if args.Gf is None else args.Gf
settings = ImpactSettings(
    velocity=args.velocity, cells=args.cells, seed=args.seed, diameter=args.diameter, density=args.density,
    young=args.young, Cn=args.Cn, Ct=args.Ct if args.psi is None else args.psi * args.Cn,
    Gfn=Gf if args.Gfn is None else args.Gfn, Gft=Gf if args.Gft is None else args.Gft,
    law=args.law, failure=args.failure, interface_points=args.interface_points, mu=args.mu, mu_plane=args.mu_plane,
    en=args.en, et=args.et, dt=args.dt, theta=args.theta, solver=args.solver, tol=args.tol, impact_tol=args.impact_tol, impact_steps=args.impact_steps, convergence=args.convergence,
    max_iterations=args.max_iterations, newton_rho=args.newton_rho, newton_test_rho=args.newton_test_rho, max_sweeps=args.max_sweeps,
    warm_start=args.warm_start, warm_start_order=args.warm_start_order, sweep_order=args.sweep_order, domains=args.domains, slabs_share=args.slabs_share, threads=args.threads, rigid_after=args.rigid_after, rigid_wake_speed=args.rigid_wake_speed, rigid_wake_restarts=args.rigid_wake_restarts, rigid_intact=args.rigid_intact, independent_parts=args.independent_parts, flight_steps=args.flight_steps, flight_sweeps=args.flight_sweeps, relaxation=args.relaxation, anderson=args.anderson, anderson_restart=args.anderson_restart,
    check_every=args.check_every, compression_passes=args.compression_passes, velocity_floor=args.velocity_floor, flight_tol=args.flight_tol, newton_after=args.newton_after, delassus_every=args.delassus_every,
    points_per_interface=args.points_per_interface, quiet=args.quiet, window=args.window, end_guard=args.end_guard, guard_energy=args.guard_energy, flight_end=args.flight_end, max_time=args.max_time,
    end_time=args.end_time, shape=args.shape, landing=args.landing)
try:
    settings = settings.checked()
    if args.psi is not None:
        bcm.checks.non_negative("--psi", args.psi)
    bcm.checks.integer("--vtk-every", args.vtk_every, 1)
    bcm.checks.integer("--history", args.history, 0)
    bcm.checks.integer("--dump-above", args.dump_above, 0)
except (ValueError, TypeError) as e:
    name = str(e).split(" ")[0]
    fail("%s%s" % ("" if name.startswith("--") else "--%s: " % name.replace("_", "-"), e))

history_every = args.history or (10 if args.plot else 0)
result = run(settings, history_every=history_every, vtk_dir=args.vtk, vtk_every=args.vtk_every, dump_dir=args.dump, dump_above=args.dump_above)
text = json.dumps(result, allow_nan=False)
if args.out:
    with open(args.out, "w") as f:
        f.write(text + "\n")
    sys.stderr.write("impact: results in %s\n" % args.out)
else:
    print(text)
if args.plot:
    from bcmpost.figures import energy_budget_plot
    energy_budget_plot(result, args.plot)
    sys.stderr.write("impact: energy budget plot in %s\n" % args.plot)
