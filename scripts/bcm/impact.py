"""The impact test (MODEL.md §4-§5): a bonded-cell particle hits a rigid horizontal plane at speed v.

The free fall from the release height 2R is ballistic (no contact, no rotation): it is not stepped.
The run starts at the instant of contact, lowest vertex on the plane, every cell moving down at v, which
is the exact state the fall from 2R with the release speed sqrt(v² - 4gR) reaches. It stops by itself
when the impact is over (see `ImpactSettings.quiet`), and returns one flat dict of inputs and outputs.
"""
import collections
import dataclasses
import math
import os
import sys
import time

from yade import O
from yade.minieigenHP import Quaternion, Vector3
from yade.wrapper import BondedCellMat, FlightTimeStepper

from . import checks, lookahead, scene, shapes
from .fragments import Fragments
from .particle import build_particle
from .vtk import VTKWriter
from bcmpost.quantities import (VALIDITY_RATIO, collision_duration, impact_quantities, in_surface_convention,
                                 normalised_stress, validity)

GRAVITY = 9.81
#: velocity_floor's default, as a fraction of the impact velocity: the convergence measures' least reference velocity
#: per point (MoreauJeanSolver.velocityFloor), so that the steps after the fracture, whose free relative velocities are
#: small, are solved to tol times this instead of tol times their own (docs/benchmarks.md, "A velocity floor in the convergence
#: measures": 0.1 v keeps the outputs of 0.02 v within the impacts' path-to-path spread at 0.7 of the sweeps; 0.2 v does not at 10 m/s)
VELOCITY_FLOOR = 0.1

#: newton_after's default: a step NLGS has not solved in this many sweeps goes to the proximal Newton solver from NLGS's
#: iterate (MoreauJeanSolver.newtonAfter; clusters of at most newtonMaxBodies = 200 cells). Over seven whole impacts at
#: 1–10 m/s 0.80 of the wall time and 8 unconverged steps instead of 84; on the speed-versus-error study's 60 µs of
#: fracture (no step capped) it buys nothing: 1.14x NLGS alone's time there (docs/benchmarks.md, "NLGS, then Newton")
NEWTON_AFTER = 1000

#: delassus_every's default: an intact interface's points keep their Delassus blocks for this many steps
#: (MoreauJeanSolver.delassusEvery; 1: computed every step); see docs/benchmarks.md, "Delassus blocks kept between steps"
DELASSUS_EVERY = 100

#: impact_tol's and impact_steps' defaults: the impact's first 10 steps solved to 3·10⁻⁶ (at most tol). The main job's
#: -4.4 % in D_w at tol 10⁻⁴ was one interface whose fate those steps set; so solved, it fails as in the tight run
#: (fifteen impacts at 1–10 m/s: mean |error| D_w 1.19 % and e_k² 1.66 % against 1.43 % and 1.88 %, 1.25x the time on
#: one thread; on two, after them on 4 domains, 1.08 % and 1.52 % at 1.09x; docs/speed_vs_error.md, "The impact's first
#: steps")
IMPACT_TOL = 3e-6
IMPACT_STEPS = 10

#: domains' default with two threads or more (yade -j2): slabs swept side by side, the main job in 0.72 of one domain's
#: time; on one thread one domain, since slabs swept one after the other cost as much per update and take a few more
#: sweeps (docs/benchmarks.md, "Tight first steps on two threads")
DOMAINS_ON_THREADS = 4


def yade_threads():
    """The OpenMP threads YADE runs with, which MoreauJeanSolver.threads = 0 takes: yade -jN or --cores (YADE sets
    OMP_NUM_THREADS from them, 1 without either)."""
    try:
        return max(1, int(os.environ.get("OMP_NUM_THREADS", "1")))
    except ValueError:  # a nested setting such as "2,1"
        return 1

#: an intact interface whose peak work came within this fraction of its fracture energy is "marginal" (marginal_interfaces,
#: D_w_marginal): the default impact's D_w differs from a tight reference's by one interface that peaked at 0.968
MARGINAL = 0.05


#: MoreauJeanSolver.convergence's values: NLGS stopped on its sweep's corrections, its impulses' change, the laws'
#: natural residual, or the first of corrections and residual
CONVERGENCE_MEASURES = ("velocity", "impulse", "residual", "velocityOrResidual")


@dataclasses.dataclass
class ImpactSettings:
    """Inputs of one impact; defaults are the paper's where it gives them (MODEL.md §4), else README's.

    velocity [m/s]; cells; seed (tessellation and orientation); diameter [m]; density [kg/m³];
    young [Pa] (only sets the default dt); Cn, Ct [Pa]; Gfn, Gft [J/m²]; law ('reversible' or 'plastic':
    the reading of the interface law, BondedCellMat.law); failure ('interface' or 'point': what fails,
    BondedCellMat.failure); interface_points ('ellipse' or 'vertices': where an interface's points go,
    Ig2_Polyhedra_Polyhedra_CellContactGeom.pointPlacement); mu (cell-cell), mu_plane;
    en, et (every contact); dt [s] (None: collision_duration); theta (of the position update); solver ('newton': proximal Newton in body
    velocities, or 'nlgs'), tol (both), impact_tol and impact_steps (the tolerance, at most tol, of the impact's
    first impact_steps steps; None: IMPACT_TOL = 3e-6 or tol if smaller; impact_steps default IMPACT_STEPS = 10; where the solver's error sets the fragments' paths: docs/speed_vs_error.md, "The
    impact's first steps"; a step solved to tol but not to impact_tol counts as impact_steps_short, not as unconverged), convergence (nlgs: 'velocity', the corrections a sweep still made, 'residual', the
    laws' natural residual after it, 'velocityOrResidual', either; MoreauJeanSolver.convergence), max_iterations (Newton's iterations in a step, whether it solves every step or takes over the steps NLGS left, newton_after; default 100) and newton_rho (Newton's proximal step in units of each point's compliance; default 1000,
    2000 and 10⁴ before: docs/benchmarks.md "Newton's proximal step"), newton_test_rho (the proximal step of the laws'
    residual by which Newton accepts a step; default 1, NLGS's residual test; newton_rho's value is the rule before
    2026-12-25, more lenient), max_sweeps, warm_start, warm_start_order (1: last step's impulses; 2: extrapolated from the last two),
    sweep_order ('forward', 'alternating', 'random'), domains (slabs of bodies, the even ones swept side by side, then the odd ones; results depend on
    it; None: DOMAINS_ON_THREADS = 4 on two threads or more, else 1; the impact's first impact_steps steps, if tightened,
    on one; a step whose largest independent part holds less than slabs_share of its points, default 0.75, has its parts
    solved side by side instead, each on one domain: MoreauJeanSolver.slabsShare) and threads (solving them; 0: yade -jN; results do not depend on it), relaxation (0 < ω < 2), anderson (depth, 0: plain
    NLGS), anderson_restart (>= 1: the growth of a sweep's measure over the last one that drops Anderson's memory,
    MoreauJeanSolver.andersonRestart), check_every (sweeps between convergence tests; LMGC90: 50), compression_passes (passes more after each sweep over the points
    carrying compression, MoreauJeanSolver.compressionPasses; 0: plain sweeps) (nlgs; warm_start both), velocity_floor [m/s] (None:
    VELOCITY_FLOOR × velocity; the least reference velocity of a point in the convergence measures,
    MoreauJeanSolver.velocityFloor: the steps after the fracture are then solved to tol times it; both solvers), flight_tol (the tolerance of
    the steps in which nothing touches anything, the particle or its fragments in flight, if above tol; 0: tol; MoreauJeanSolver.flightTolerance), newton_after (nlgs: a step still unsolved after that many sweeps goes to the proximal
    Newton solver from NLGS's iterate, back to NLGS if Newton fails; default NEWTON_AFTER = 1000; 0: never; MoreauJeanSolver.newtonAfter),
    delassus_every (steps an intact interface's points keep their Delassus blocks, >= 1; default DELASSUS_EVERY; MoreauJeanSolver.delassusEvery), rigid_after [s] (None or 0: never; else a fragment
    whose cells saw no failure for that long, or none since the impact, moves as one rigid body, MoreauJeanSolver.rigidAfter
    and rigidAfterUnbroken) and rigid_wake_speed
    [m/s] (None: 0.01 velocity; a contact closing faster frees it, MoreauJeanSolver.rigidWakeSpeed),
    rigid_wake_restarts (default True: such a contact restarts the fragment's rigid_after count like a failure, so that it
    stays free through the collision, MoreauJeanSolver.rigidWakeRestarts; False: free for that step only), rigid_intact
    (an intact fragment none of whose points opened or slipped is solved as one rigid body and checked against its
    points' caps, solved again free if refused: no approximation, MoreauJeanSolver.rigidIntact), independent_parts (default True:
    the parts of a step's problem that share no moving body, fragments no longer touching, solved one after the other,
    each to its own tolerance, MoreauJeanSolver.independentParts; False: all of it as one): the solver's knobs (MoreauJeanSolver); flight_steps
    (>= 1: a step after one in which nothing touched and nothing failed is flight_steps × dt long, FlightTimeStepper; a
    contact shortens it to dt, so that every collision lasts dt; 1: every step dt) and flight_sweeps (a long step whose
    NLGS took more sweeps ends the flight until a step touches again); points_per_interface; quiet, window [s] (None: D/v) and max_time [s] (None: 20 D/v): the impact is
    over when, over the last `window`, no interface failed and contacts dissipated less than
    quiet·W_k⁻ (collisions, fracture and stored energy; sliding friction is not counted, it can last for
    seconds on the plane); failing that, the run stops at max_time after contact. end_guard (default True): before it ends quiet, the
    run also asks whether a fragment, moving on as a rigid body, would touch the plane or come closer to another
    fragment within the next window (bcm.lookahead), and goes on until then if so. guard_energy (default 10⁻³, the
    quiet window's tolerance; 0: every predicted contact counts, the rule until 2026-12-25): the slowest fragments,
    whose kinetic energies (plus what gravity adds over the window) come to at most guard_energy·W_k⁻ together, are
    left out of the look-ahead, for this and for the end in flight: a collision takes at most that much from the motion.
    flight_end (default True): the
    impact is also over once no fragment has touched another or the plane for 20 steps (no contact point between them
    within reach, no interface failed: the particle or all its fragments in free flight, cracks inside a fragment not
    counted; MoreauJeanSolver.fragmentsTouch) and the look-ahead finds no contact within the next window
    (whatever end_guard says): their motions then change only through gravity and the slow drift of a self-stressed
    fragment's interfaces (end_criterion 'flight'); likewise what a fragment in flight takes from its own motion while
    others still touch is left out of the quiet criterion (MoreauJeanSolver.freeFragmentExchange). False: the quiet
    window alone, counting every fragment. end_time [s]: run
    exactly that long after contact instead (for comparing runs at one instant). landing: 'random'
    (uniform orientation from the seed), or 'vertex', 'edge', 'face' (an icosahedron's vertex, edge or
    face down: the hard cases, reproducible).
    """
    velocity: float = 6.0
    cells: int = 100
    seed: int = 0
    diameter: float = 1e-3
    density: float = 2500.0
    young: float = 70e9
    Cn: float = 1e6
    Ct: float = 1e6
    Gfn: float = 1.0
    Gft: float = 1.0
    law: str = "reversible"
    failure: str = "interface"
    interface_points: str = "ellipse"
    mu: float = 0.4
    mu_plane: float = 0.4
    en: float = 0.0
    et: float = 0.0
    dt: float = None
    theta: float = 0.5
    solver: str = "nlgs"
    tol: float = 1e-4
    impact_tol: float = None
    impact_steps: int = IMPACT_STEPS
    convergence: str = "velocityOrResidual"
    max_iterations: int = 100
    newton_rho: float = 1e3
    newton_test_rho: float = 1.0
    max_sweeps: int = 3000
    warm_start: bool = True
    warm_start_order: int = 1
    sweep_order: str = "forward"
    domains: int = None
    slabs_share: float = 0.75
    threads: int = 0
    relaxation: float = 1.0
    anderson: int = 6
    anderson_restart: float = 1.02
    check_every: int = 1
    compression_passes: int = 0
    velocity_floor: float = None
    flight_tol: float = 0.0
    newton_after: int = NEWTON_AFTER
    delassus_every: int = DELASSUS_EVERY
    rigid_after: float = None
    rigid_wake_speed: float = None
    rigid_wake_restarts: bool = True
    rigid_intact: bool = True
    independent_parts: bool = True
    flight_steps: int = 1
    flight_sweeps: int = 100
    points_per_interface: int = 3
    quiet: float = 1e-3
    window: float = None
    end_guard: bool = True
    guard_energy: float = 1e-3
    flight_end: bool = True
    max_time: float = None
    end_time: float = None
    shape: str = "icosahedron"
    landing: str = "random"

    def checked(self):
        """A copy with every value validated (ValueError naming the parameter) and defaults resolved."""
        c = dataclasses.replace(self)
        c.velocity = checks.positive("velocity", c.velocity)
        c.cells = checks.integer("cells", c.cells, 1, 10**6)
        c.seed = checks.integer("seed", c.seed, 0)
        c.diameter = checks.positive("diameter", c.diameter)
        c.density = checks.positive("density", c.density)
        c.young = checks.positive("young", c.young)
        for name in ("Cn", "Ct", "Gfn", "Gft", "mu", "mu_plane"):
            setattr(c, name, checks.non_negative(name, getattr(c, name)))
        if c.law not in ("reversible", "plastic"):
            raise ValueError("law = %r is invalid: must be 'reversible' or 'plastic'" % (c.law,))
        if c.failure not in ("interface", "point"):
            raise ValueError("failure = %r is invalid: must be 'interface' or 'point'" % (c.failure,))
        if c.interface_points not in ("ellipse", "vertices"):
            raise ValueError("interface_points = %r is invalid: must be 'ellipse' or 'vertices'" % (c.interface_points,))
        c.theta = checks.real("theta", c.theta, 0, 1, lo_open=True)
        c.en = checks.real("en", c.en, 0, 1)
        c.et = checks.real("et", c.et, -1, 1)
        if c.solver not in ("newton", "nlgs"):
            raise ValueError("solver = %r is invalid: must be 'newton' or 'nlgs'" % (c.solver,))
        c.tol = checks.positive("tol", c.tol)
        c.impact_tol = min(IMPACT_TOL, c.tol) if c.impact_tol is None else checks.positive("impact_tol", c.impact_tol)
        if c.impact_tol > c.tol:
            raise ValueError("impact_tol = %g is invalid: must be in (0, tol = %g] (the impact's first steps are solved at "
                             "least as tightly as the others)" % (c.impact_tol, c.tol))
        c.impact_steps = checks.integer("impact_steps", c.impact_steps, 0)
        if c.convergence not in CONVERGENCE_MEASURES:
            raise ValueError("convergence = %r is invalid: must be one of %s" % (c.convergence, ", ".join(CONVERGENCE_MEASURES)))
        c.max_iterations = checks.integer("max_iterations", c.max_iterations, 1)
        c.newton_rho = checks.real("newton_rho", c.newton_rho, 0, 1e12, lo_open=True)
        c.newton_test_rho = checks.real("newton_test_rho", c.newton_test_rho, 0, 1e12, lo_open=True)
        c.max_sweeps = checks.integer("max_sweeps", c.max_sweeps, 1)
        c.points_per_interface = checks.integer("points_per_interface", c.points_per_interface, 3)
        c.warm_start = checks.boolean("warm_start", c.warm_start)
        c.warm_start_order = checks.integer("warm_start_order", c.warm_start_order, 1, 2)
        if c.sweep_order not in ("forward", "alternating", "random"):
            raise ValueError("sweep_order = %r is invalid: must be 'forward', 'alternating' or 'random'" % (c.sweep_order,))
        if c.rigid_after is not None:
            c.rigid_after = checks.non_negative("rigid_after", c.rigid_after)
        c.rigid_wake_speed = 0.01 * c.velocity if c.rigid_wake_speed is None else checks.non_negative("rigid_wake_speed", c.rigid_wake_speed)
        c.rigid_intact = checks.boolean("rigid_intact", c.rigid_intact)
        c.independent_parts = checks.boolean("independent_parts", c.independent_parts)
        c.rigid_wake_restarts = checks.boolean("rigid_wake_restarts", c.rigid_wake_restarts)
        c.end_guard = checks.boolean("end_guard", c.end_guard)
        c.guard_energy = checks.real("guard_energy", c.guard_energy, 0, 1)
        c.flight_end = checks.boolean("flight_end", c.flight_end)
        c.flight_steps = checks.integer("flight_steps", c.flight_steps, 1, 10**6)
        c.flight_sweeps = checks.integer("flight_sweeps", c.flight_sweeps, 0)
        c.threads = checks.integer("threads", c.threads, 0, 1024)
        if c.domains is None:
            c.domains = DOMAINS_ON_THREADS if (c.threads or yade_threads()) >= 2 else 1
        c.domains = checks.integer("domains", c.domains, 1, 1024)
        c.relaxation = checks.real("relaxation", c.relaxation, 0, 2, lo_open=True, hi_open=True)
        c.anderson = checks.integer("anderson", c.anderson, 0, 50)
        c.anderson_restart = checks.real("anderson_restart", c.anderson_restart, 1)
        c.slabs_share = checks.real("slabs_share", c.slabs_share, 0, 1)
        c.check_every = checks.integer("check_every", c.check_every, 1)
        c.compression_passes = checks.integer("compression_passes", c.compression_passes, 0, 100)
        c.velocity_floor = (VELOCITY_FLOOR * c.velocity if c.velocity_floor is None
                            else checks.non_negative("velocity_floor", c.velocity_floor))
        c.flight_tol = checks.non_negative("flight_tol", c.flight_tol)
        c.newton_after = checks.integer("newton_after", c.newton_after, 0)
        c.delassus_every = checks.integer("delassus_every", c.delassus_every, 1)
        c.quiet = checks.real("quiet", c.quiet, 0, 1, lo_open=True)
        if c.shape not in ("icosahedron", "sphere"):
            raise ValueError("shape = %r is invalid: must be 'icosahedron' or 'sphere'" % (c.shape,))
        if c.landing not in ("random", "vertex", "edge", "face"):
            raise ValueError("landing = %r is invalid: must be 'random', 'vertex', 'edge' or 'face'" % (c.landing,))
        if c.landing != "random" and c.shape != "icosahedron":
            raise ValueError("landing = %r is only defined for shape = 'icosahedron'" % (c.landing,))
        lowest = math.sqrt(4 * GRAVITY * 0.5 * c.diameter)
        if c.velocity < lowest:
            raise ValueError("velocity = %g m/s is invalid: falling from 2R = %g m the particle reaches at least "
                             "sqrt(4 g R) = %.4g m/s" % (c.velocity, c.diameter, lowest))
        c.dt = collision_duration(c.diameter, c.density, c.young) if c.dt is None else checks.positive("dt", c.dt)
        transit = c.diameter / c.velocity
        c.window = transit if c.window is None else checks.positive("window", c.window)
        c.max_time = 20 * transit if c.max_time is None else checks.positive("max_time", c.max_time)
        if c.end_time is not None:
            c.end_time = checks.positive("end_time", c.end_time)
        if c.max_time < c.window:
            raise ValueError("max_time = %g s is invalid: must be at least the window (%g s)" % (c.max_time, c.window))
        return c


def landing_orientation(s):
    """The particle's orientation: uniformly random from the seed, or with the chosen feature down."""
    if s.landing == "random":
        return "random"
    q = Quaternion()
    q.setFromTwoVectors(Vector3(*shapes.landing_direction(shapes.icosahedron(s.diameter), s.landing)), Vector3(0, 0, -1))
    return q


def _exchanged():
    """Energy contacts have taken from the motion so far, sliding friction excepted [J]."""
    e = O.energy
    return sum(e[k] for k in scene.ENERGY_SUMS["collision"] + ("fracture", "interfaceStored", "plastic") if k in e.keys())


class _Progress:
    """One stderr line every few seconds of wall time."""

    def __init__(self, stream, every=5.0):
        self.stream, self.every, self.last = stream, every, time.perf_counter()

    def __call__(self, text, force=False):
        now = time.perf_counter()
        if self.stream and (force or now - self.last >= self.every):
            self.stream.write("impact: %s\n" % text)
            self.stream.flush()
            self.last = now


def materials_for(settings):
    """The cells' and the plane's materials of an impact with these (checked) ImpactSettings."""
    s = settings
    return (BondedCellMat(density=s.density, Cn=s.Cn, Ct=s.Ct, Gfn=s.Gfn, Gft=s.Gft, mu=s.mu, en=s.en, et=s.et, law=s.law,
                          failure=s.failure),
            BondedCellMat(mu=s.mu_plane, en=s.en, et=s.et))


def engines_for(settings):
    """The engine list of an impact with these (checked) ImpactSettings: the solver's knobs, the contact points, the
    flight steps; what run() puts in O.engines, for scripts that build their own scene (several particles, say)."""
    s = settings
    return scene.engines(gravity=(0, 0, -GRAVITY), solver=s.solver, tolerance=s.tol, convergence=s.convergence, max_sweeps=s.max_sweeps,
                         maxIterations=s.max_iterations, newtonRho=s.newton_rho, newtonTestRho=s.newton_test_rho,
                         points_per_interface=s.points_per_interface, point_placement=s.interface_points,
                         warmStart=s.warm_start, warmStartOrder=s.warm_start_order, sweepOrder=s.sweep_order, domains=s.domains, slabsShare=s.slabs_share, threads=s.threads, relaxation=s.relaxation,
                         andersonDepth=s.anderson, andersonRestart=s.anderson_restart, checkEvery=s.check_every, compressionPasses=s.compression_passes, velocityFloor=s.velocity_floor, flightTolerance=s.flight_tol, impactTolerance=s.impact_tol, impactSteps=s.impact_steps, newtonAfter=s.newton_after, delassusEvery=s.delassus_every, theta=s.theta,
                         rigidAfter=0 if not s.rigid_after else max(1, int(math.ceil(s.rigid_after / s.dt))),
                         rigidAfterUnbroken=bool(s.rigid_after),
                         rigidWakeSpeed=s.rigid_wake_speed, rigidWakeRestarts=s.rigid_wake_restarts, rigidIntact=s.rigid_intact, independentParts=s.independent_parts, flight_steps=s.flight_steps,
                         flight_sweeps=s.flight_sweeps)


def run(settings=None, progress=sys.stderr, history_every=0, vtk_dir=None, vtk_every=20, dump_dir=None, dump_above=1000):
    """Runs one impact in a fresh scene (O.reset()) and returns its results (a flat dict, see README).

    history_every > 0 records the energy terms every that many steps under "history"; vtk_dir: ParaView
    snapshots every vtk_every steps (and of the first and last state) into that folder; dump_dir: the contact
    problem of every step that needs more than dump_above NLGS sweeps, as posed, into dump_dir/step.<iteration>
    (MoreauJeanSolver.dumpFile), to be solved again by build/bcm_solve_problem."""
    s = (settings or ImpactSettings()).checked()
    wall0 = time.perf_counter()
    O.reset()
    material, plane_material = materials_for(s)
    particle = build_particle(n_cells=s.cells, diameter=s.diameter, shape=s.shape, seed=s.seed, material=material,
                              orientation=landing_orientation(s))
    scene.place_above_plane(particle, gap=0.0, velocity=(0, 0, -s.velocity))
    scene.add_plane(0.0, material=plane_material)
    O.engines = engines_for(s)
    O.dt = s.dt
    O.trackEnergy = True
    O.timingEnabled = True
    solver = O.engines[-1]
    if dump_dir:
        os.makedirs(dump_dir, exist_ok=True)
        if not os.access(dump_dir, os.W_OK):
            raise ValueError("dump_dir = %r: the folder cannot be written" % (dump_dir,))
        solver.dumpFile, solver.dumpSweepsAbove = os.path.join(dump_dir, "step"), checks.integer("dump_above", dump_above, 0)
    W_k_minus = 0.5 * particle.mass * s.velocity ** 2
    valid = validity(s.Cn, s.Ct, s.Gfn, s.Gft, particle.volume, particle.n_cells)
    if valid["validity_warning"]:
        sys.stderr.write("impact: WARNING: the interfaces open or slip by up to l = G_f/C = %s before failing, against a "
                       "mean cell size d_c = %.3g m: l/d_c > %g, outside the model's validity (rigid cells, interfaces "
                       "on their initial planes need l << d_c)\n"
                       % ("infinity (C = 0)" if valid["ell_over_cell_size"] is None else
                          "%.3g m (l/d_c = %.2g)" % (max(valid["ell_n"], valid["ell_t"]), valid["ell_over_cell_size"]),
                          valid["cell_size"], VALIDITY_RATIO))
    initial = scene.kinetic_energy()
    fragments = Fragments(particle)
    vtk = VTKWriter(particle, vtk_dir, fragments) if vtk_dir else None
    if vtk:
        vtk_every = checks.integer("vtk_every", vtk_every, 1)
        vtk.write()
    build_time = time.perf_counter() - wall0

    # The window and the time limits are times: steps in flight are longer (flight_steps).  In steps of dt the window
    # is at least 20 steps long.
    window = max(s.window, 20 * s.dt)
    if s.end_time is not None:
        t_end = max(1, int(round(s.end_time / s.dt))) * s.dt
    else:
        t_end = max(window, math.ceil(s.max_time / s.dt) * s.dt)
    guard_margin = 1e-2 * s.diameter  # what the look-ahead resolves: 10 µm at the default size
    hold_until, guard_holds = 0.0, 0  # end_guard: no quiet end before hold_until
    flying = 0  # steps in a row in which no fragment touched another or the plane, nothing failed (MoreauJeanSolver.fragmentsTouch)
    ring = collections.deque([(0.0, 0.0, 0.0)])  # (time, exchanged, failed area) after each step of the last window
    history = {"t": [], "failed": []}
    say = _Progress(progress)
    end = "time limit"
    steps = 0
    t = 0.0
    first_iter = O.iter  # the scene's iteration counter during the impact's first step
    stepper = O.engines[0] if isinstance(O.engines[0], FlightTimeStepper) else None
    while t < t_end - 0.5 * s.dt:
        if stepper and t + stepper.flightSteps * s.dt > t_end + 0.5 * s.dt:
            stepper.flightSteps = 1  # the last steps end at t_end, not past it
        O.step()
        steps += 1
        t += O.dt  # the step's length: the stepper sets it at the start of a step, the solver may shorten it
        # the area also grows when single points fail; with flight_end a fragment in flight takes no part in the exchange
        ring.append((t, _exchanged() - (solver.freeFragmentExchange if s.flight_end else 0.0), solver.failedArea))
        while len(ring) > 2 and ring[1][0] <= t - window * (1 - 1e-9):
            ring.popleft()  # ring[0]: the last state at least a window ago
        if vtk and steps % vtk_every == 0:
            vtk.write()
        if history_every and (steps % history_every == 0 or steps == 1):
            _record(history, t, solver.nFailed)
        flying = flying + 1 if not solver.fragmentsTouch else 0
        if s.end_time is None and t >= hold_until:
            then, now = ring[0], ring[-1]
            # quiet: over a whole window (a state a window ago, after the first step) no failure and little exchanged
            quiet = then[0] > 0 and now[2] == then[2] and now[1] - then[1] <= s.quiet * W_k_minus
            # in flight: no fragment touched another or the plane for 20 steps (a crack's faces inside a fragment may);
            # what may still come is what the look-ahead predicts
            flight = s.flight_end and flying >= 20
            if quiet or flight:
                ahead = None
                if s.end_guard or flight:
                    fragments.update()
                    ahead = lookahead.scene_contact_ahead(fragments, window, guard_margin, (0, 0, -GRAVITY), supported=not flight,
                                                         negligible=s.guard_energy * W_k_minus)
                if ahead is None:
                    end = "quiet" if quiet else "flight"
                    break
                hold_until = t + max(ahead, s.dt)
                guard_holds += 1
        say("step %d (t = %.4g s), %d/%d interfaces failed, %s in the last step, %.0f s"
            % (steps, t, solver.nFailed, len(particle.interfaces),
               "%d sweeps" % solver.sweeps if s.solver == "nlgs" else "%d Newton iterations%s"
               % (solver.newtonIterations, " + %d NLGS sweeps" % solver.sweeps if solver.sweeps else ""),
               time.perf_counter() - wall0))
    if history_every and history["t"][-1] != t:
        _record(history, t, solver.nFailed)
    if s.end_time is not None:
        end = "fixed time"
    elif end not in ("quiet", "flight"):
        sys.stderr.write("impact: WARNING: the impact was still going on at max_time = %g s (%d steps); W_k_plus is "
                         "measured then\n" % (s.max_time, steps))
    # a first step solved to tol, not to impact_tol, is not a step the run's tolerance missed
    unconverged = solver.unconvergedSteps - solver.impactStepsShort
    if unconverged:
        sys.stderr.write("impact: WARNING: NLGS stopped at max_sweeps = %d above tol = %g in %d of %d steps: the results "
                         "carry solver error (raise --max-sweeps or --tol)\n" % (s.max_sweeps, s.tol, unconverged, steps))

    if vtk and steps % vtk_every:
        vtk.write()
    fragments.update()
    budget = scene.energy_budget(initial)
    W_k_plus = scene.kinetic_energy()
    interactions = particle.interactions()  # the interfaces' interactions, in the particle's order
    out = {k: getattr(s, k) for k in (f.name for f in dataclasses.fields(s))}
    out.update({
        "N_cells": particle.n_cells,
        "N_interfaces": len(particle.interfaces),
        "mass": particle.mass,
        "release_height": s.diameter,
        "release_velocity": math.sqrt(s.velocity ** 2 - 2 * GRAVITY * s.diameter),
        "W_k_minus": W_k_minus,
        "W_k_plus": W_k_plus,
        "W_f": solver.paperFractureEnergy,
        "W_fracture_stored": budget["fracture"],
        "W_stored": budget["interfaceStored"],
        "W_plastic": budget["plastic"],
        "W_friction": budget["friction"],
        "W_collision": budget["collision"],
        "W_friction_plane": budget["frictionPlane"],
        "W_friction_cells": budget["frictionCells"],
        "W_collision_plane": budget["collisionPlane"],
        "W_collision_cells": budget["collisionCells"],
        "W_gravity": -budget["gravWork"],
        "W_inertia_rotation": budget["inertiaRotation"],
        "s_total": particle.total_interface_area,
        "s_failed": solver.failedArea,
        "N_failed": solver.nFailed,
        "N_failed_points": solver.nFailedPoints,
        "N_f": fragments.count,
        "fragment_masses": fragments.masses(),
        # which interfaces failed: [index into the particle's interfaces (the same for a given seed and cell count),
        # step of the impact (1 = the first), mode (1 normal, 2 tangential)], so that two runs' damage can be compared
        # interface by interface (bcmpost.quantities.failure_difference)
        "failed_interfaces": [[k, I.phys.failureIter - first_iter + 1, I.phys.failureMode]
                              for k, I in enumerate(interactions) if I.phys.failed],
    })
    # How robust D_w is: the intact interfaces that came within MARGINAL of failing (BondedInterfacePhys.peakWork).
    # A few percent more work on them (another solver tolerance, a neighbour failing a step earlier) and they fail too.
    intact = [(k, I.phys.peakWork, face.area) for k, (face, I) in enumerate(zip(particle.interfaces, interactions))
              if not I.phys.failed]
    marginal = [(k, peak, area) for k, peak, area in intact if peak >= 1 - MARGINAL]
    out.update({
        "peak_work_intact": max((peak for _, peak, _ in intact), default=0.0),
        "marginal_interfaces": [[k, peak] for k, peak, _ in marginal],  # [index, peak work fraction]
        "D_w_marginal": (math.fsum(area for _, _, area in marginal) / particle.total_interface_area
                         if particle.total_interface_area > 0 else None),  # as D_w: no interfaces, no damage ratio
        "largest_fragment_fraction": fragments.largest_fraction(),
    })
    out.update(impact_quantities(W_k_minus, W_k_plus, out["W_f"], out["s_total"], out["s_failed"], s.Gfn))
    out.update(valid)
    faces = in_surface_convention(out, "faces")
    out.update({k + "_faces": faces[k] for k in ("W_f", "W_f_total", "eta", "omega", "chi", "W_c")})
    out.update({
        "normalised_stress": normalised_stress(s.Cn, out["s_total"], s.dt, particle.mass, s.velocity),
        "collision_duration": collision_duration(s.diameter, s.density, s.young),
        "steps": steps,
        "flight_steps_taken": solver.longSteps,  # steps flight_steps × dt long (nothing touched)
        "shortened_steps": solver.shortenedSteps,  # of those planned, the ones a contact shortened to dt
        "flights_ended": stepper.flightsEnded if stepper else 0,  # by a long step above flight_sweeps sweeps
        "simulated_time": t,
        "sweeps_total": solver.totalSweeps,
        "newton_iterations_total": solver.totalNewtonIterations,
        "newton_fallback_steps": solver.fallbackSteps,
        "factorizations_total": solver.totalFactorizations,
        "cg_iterations_total": solver.totalLinearIterations,
        "point_updates_total": solver.totalUpdates,
        "newton_updates_total": solver.newtonUpdates,
        "unconverged_steps": unconverged,
        "impact_steps_short": solver.impactStepsShort,
        "slab_steps": solver.slabSteps,  # steps solved in slabs (domains > 1, slabs_share), the rest by parts or whole
        "rigid_cells": solver.rigidCells,
        "rigid_checks": solver.rigidChecks,
        "rigid_refused": solver.rigidRefused,
        "parts_reused": solver.partsReused,
        "max_penetration": solver.maxPenetration,
        "energy_closure_error": budget["closure_error"],
        "end_criterion": end,
        "end_guard_holds": guard_holds,
        "window_steps": max(20, int(math.ceil(s.window / s.dt))),
    })
    wall = time.perf_counter() - wall0
    engine_s = [1e-9 * e.execTime for e in O.engines[-4:]]  # after the stepper, if any: resetter, collider, loop, solver
    out.update({
        "wall_time_s": wall,
        "time_build_s": build_time,
        "time_detection_s": engine_s[1] + engine_s[2],
        "time_solver_s": engine_s[3],
        "time_solve_proper_s": solver.solveTime,
        "time_newton_s": solver.newtonTime,
        "time_setup_s": solver.setupTime,
        "time_laws_s": solver.lawTime,
        "time_python_s": wall - build_time - sum(engine_s),
    })
    if history_every:
        out["history"] = history
    say("done: %s after %d steps, D_w = %s, N_f = %d, e_k2 = %.4f, %.1f s"
        % (end, steps, "-" if out["D_w"] is None else "%.4f" % out["D_w"], out["N_f"], out["e_k2"], wall), force=True)
    return out


def _record(history, t, failed):
    history["t"].append(t)
    history["failed"].append(failed)
    for name in scene.ENERGY_TERMS:
        history.setdefault(name, []).append(O.energy[name] if name in O.energy.keys() else 0.0)


#: keys of run()'s result that vary between identical runs (measured times)
TIMING_KEYS = ("wall_time_s", "time_build_s", "time_detection_s", "time_solver_s", "time_solve_proper_s", "time_newton_s",
               "time_setup_s", "time_laws_s", "time_python_s")
