"""Bonded-cell particles in the current YADE scene: cells as Polyhedra bodies, interfaces as interactions."""
import math

import numpy as np
from yade import O
from yade.minieigenHP import Quaternion, Vector3
from yade.wrapper import Body, BondedCellMat, BondedInterfaceGeom, BondedInterfacePhys, Polyhedra

from . import checks, shapes
from ._native import native


class Interface:
    """A cohesive interface between cells (bodies) id1 < id2, as built (world frame at creation)."""

    __slots__ = ("id1", "id2", "area", "normal", "centroid", "polygon")

    def __init__(self, id1, id2, area, normal, centroid, polygon):
        self.id1, self.id2, self.area = id1, id2, area
        self.normal, self.centroid, self.polygon = normal, centroid, polygon

    def __repr__(self):
        return "Interface(%d, %d, area=%.4g)" % (self.id1, self.id2, self.area)


class Particle:
    """What build_particle/build_cells made.

    cell_ids: body ids of the cells; interfaces: list of Interface; total_interface_area: s^T [m²];
    volume [m³] (sum of cell volumes, exact tessellation); mass [kg] (sum of the bodies' masses);
    diameter [m]; center; orientation (Quaternion); material; mean_neighbours: interfaces per cell.
    """

    def __init__(self, cell_ids, interfaces, volume, mass, diameter, center, orientation, material, stats):
        self.cell_ids = cell_ids
        self.interfaces = interfaces
        self.total_interface_area = math.fsum(i.area for i in interfaces)
        self.volume = volume
        self.mass = mass
        self.diameter = diameter
        self.center = center
        self.orientation = orientation
        self.material = material
        self.stats = stats

    @property
    def n_cells(self):
        return len(self.cell_ids)

    @property
    def mean_neighbours(self):
        return 2.0 * len(self.interfaces) / len(self.cell_ids)

    def interactions(self):
        """The scene's interactions of this particle's interfaces, in the order of `interfaces`."""
        return [O.interactions[i.id1, i.id2] for i in self.interfaces]

    def __repr__(self):
        return "Particle(%d cells, %d interfaces, D=%g m, m=%g kg)" % (self.n_cells, len(self.interfaces), self.diameter, self.mass)


def random_orientation(rng):
    """Uniformly random rotation (Shoemake's method)."""
    u1, u2, u3 = rng.random(3)
    a, b = math.sqrt(1 - u1), math.sqrt(u1)
    return Quaternion(b * math.cos(2 * math.pi * u3), a * math.sin(2 * math.pi * u2), a * math.cos(2 * math.pi * u2), b * math.sin(2 * math.pi * u3))


def _check_material(material):
    if material is None:
        return BondedCellMat()
    if not isinstance(material, BondedCellMat):
        raise TypeError("material = %r: expected a BondedCellMat" % (material,))
    return material


def _check_orientation(orientation, seed):
    if orientation is None:
        return Quaternion(1, 0, 0, 0)
    if isinstance(orientation, str):
        if orientation != "random":
            raise ValueError("orientation = %r is invalid: must be None, 'random' or a Quaternion" % orientation)
        return random_orientation(np.random.default_rng([seed, 1]))
    if not isinstance(orientation, Quaternion):
        raise TypeError("orientation = %r: expected None, 'random' or a Quaternion" % (orientation,))
    norm = orientation.norm()
    if not math.isfinite(norm) or abs(norm - 1) > 1e-6:
        raise ValueError("orientation = %r is invalid: a rotation quaternion must have norm 1 (got %g)" % (orientation, norm))
    q = Quaternion(orientation)
    q.normalize()
    return q


def uniform_seeds(n, hull, rng):
    """n points uniformly distributed strictly inside the convex hull of `hull` (rejection sampling)."""
    half_spaces = native.convex_hull_half_spaces(hull.tolist())
    normals = np.array([h[0] for h in half_spaces])
    offsets = np.array([h[1] for h in half_spaces])
    lo, hi = hull.min(axis=0), hull.max(axis=0)
    out = []
    count = 0
    while count < n:
        batch = lo + (hi - lo) * rng.random((max(64, 2 * (n - count)), 3))
        inside = batch[(batch @ normals.T < offsets).all(axis=1)]
        out.append(inside)
        count += len(inside)
    return np.concatenate(out)[:n]


def _cell_color(k):
    h = (k * 0.618033988749895) % 1.0
    return Vector3(0.55 + 0.45 * math.cos(2 * math.pi * h), 0.55 + 0.45 * math.cos(2 * math.pi * (h + 1 / 3)), 0.55 + 0.45 * math.cos(2 * math.pi * (h + 2 / 3)))


def _cell_body(vertices, faces, material, color):
    """A Polyhedra body of the cell. Mass, inertia, centroid and principal axes come from our own
    deterministic routine (YADE's Polyhedra::Initialize agrees to round-off but its last bits vary
    from run to run); the shape is handed to YADE already in its principal frame, so that YADE's
    initialisation keeps it, and its vertices are then set to the exact same values."""
    kept = native.yade_stable_vertices(vertices)
    mp = native.mass_properties(vertices, faces)
    index = {tuple(p): k for k, p in enumerate(vertices)}
    local = [mp["local_vertices"][index[tuple(p)]] for p in kept]
    b = Body()
    b.aspherical = True
    b.shape = Polyhedra(v=[Vector3(*p) for p in local])
    b.shape.GetVolume()  # YADE's initialisation: hull, facets for display; reorders the vertices
    if b.shape.GetOri().angularDistance(Quaternion(1, 0, 0, 0)) < 1e-9:
        exact = np.array(local)
        # each of YADE's vertices replaced by the nearest exact one (all distances at once: one array, not one per vertex)
        yade = np.array([tuple(v) for v in b.shape.v])
        nearest = np.argmin(np.linalg.norm(exact[None, :, :] - yade[:, None, :], axis=2), axis=1)
        b.shape.v = [Vector3(*exact[k]) for k in nearest]
        b.state.mass = material.density * mp["volume"]
        b.state.inertia = Vector3(*mp["principal_moments"]) * material.density
        b.state.ori = Quaternion(*mp["orientation"])
        b.state.pos = Vector3(*mp["centroid"])
    else:  # YADE chose other principal axes (huge cells): keep YADE's own, consistent values
        b.state.mass = material.density * b.shape.GetVolume()
        b.state.inertia = b.shape.GetInertia() * material.density
        b.state.ori = Quaternion(*mp["orientation"]) * b.shape.GetOri()
        b.state.pos = Vector3(*mp["centroid"]) + Quaternion(*mp["orientation"]) * b.shape.GetCentroid()
    b.shape.color = color
    b.mat = material
    return b, len(vertices) - len(kept)


def _interface_phys(m1, m2):
    # Within one particle both sides share a material; across materials the weaker one governs.
    # The plastic reading governs if either side has it (it never gives stored energy back); so does
    # per-point failure.
    return BondedInterfacePhys(Cn=min(m1.Cn, m2.Cn), Ct=min(m1.Ct, m2.Ct), Gfn=min(m1.Gfn, m2.Gfn), Gft=min(m1.Gft, m2.Gft),
                               mu=min(m1.mu, m2.mu), en=min(m1.en, m2.en), et=min(m1.et, m2.et),
                               plastic="plastic" in (m1.law, m2.law), pointFailure="point" in (m1.failure, m2.failure))


def _to_local(frame, points):
    """World points -> body frame, vectorised; frame = (rotation matrix, position) of the body as arrays."""
    R, pos = frame
    return (np.asarray(points) - pos) @ R


def _populate_scene(tess, to_world, material):
    """Creates one body per cell and one interaction per interface; returns ids, Interface list, stats."""
    bodies, dropped = [], 0
    for k, cell in enumerate(tess["cells"]):
        b, lost = _cell_body(to_world(np.array(cell["vertices"])).tolist(), cell["faces"], material, _cell_color(k))
        bodies.append(b)
        dropped += lost
    ids = O.bodies.append(bodies)
    # each cell's frame as arrays, once (converting YADE's matrices cost ~60 us a time, per interface and side)
    frames = [(np.array(b.state.ori.toRotationMatrix()), np.array(b.state.pos)) for b in bodies]
    interfaces = []
    for itf in tess["interfaces"]:
        a, c = itf["cells"]
        b1, b2 = O.bodies[ids[a]], O.bodies[ids[c]]
        polygon = to_world(np.array(itf["polygon"]))
        centroid = to_world(np.array([itf["centroid"]]))[0]
        normal = to_world(np.array([itf["normal"]]), rotate_only=True)[0]
        R1 = frames[a][0]
        geom = BondedInterfaceGeom(area=itf["area"], polygon1=[Vector3(*p) for p in _to_local(frames[a], polygon)],
                                   normal1=Vector3(*(normal @ R1)), centroid1=Vector3(*_to_local(frames[a], [centroid])[0]),
                                   centroid2=Vector3(*_to_local(frames[c], [centroid])[0]))
        native.insert_interaction(ids[a], ids[c], geom, _interface_phys(b1.mat, b2.mat))
        interfaces.append(Interface(ids[a], ids[c], itf["area"], tuple(normal), tuple(centroid), [tuple(p) for p in polygon]))
    stats = {"tiny_faces_dropped": tess["tiny_faces_dropped"], "vertices_merged_for_yade": dropped}
    return ids, interfaces, stats


def _rigid_map(center, orientation):
    R = np.array(orientation.toRotationMatrix())
    c = np.array(center)

    def to_world(p, rotate_only=False):
        return p @ R.T if rotate_only else p @ R.T + c

    return to_world


def build_particle(n_cells=100, diameter=1e-3, shape="icosahedron", seed=0, material=None, center=(0, 0, 0),
                   orientation=None, tiny_face_tolerance=1e-9, seed_points=None):
    """Cut a convex particle into `n_cells` random Voronoi cells and add them to the current scene.

    shape: "icosahedron" (regular, circumscribed diameter `diameter`), "sphere" (642-vertex convex
    polyhedron inscribed in the sphere of that diameter) or a list of points whose convex hull is the
    particle (scaled to `diameter` unless diameter is None). Seeds are uniform in the particle, drawn
    from `seed`; orientation None, "random" (uniform, from `seed`) or a Quaternion. Cells are Polyhedra
    bodies with `material` (a BondedCellMat; default BondedCellMat()); face-sharing cells are joined by
    BondedInterfaceGeom/BondedInterfacePhys interactions. seed_points: the Voronoi seeds themselves
    (in the particle's frame, strictly inside it; n_cells is then their number), e.g. clustered seeds
    that give slivers. Returns a Particle.
    """
    n_cells = checks.integer("n_cells", n_cells, 1, 10**6)
    seed = checks.integer("seed", seed, 0)
    if diameter is not None:
        diameter = checks.positive("diameter", diameter)
    elif isinstance(shape, str):
        raise ValueError("diameter = None is only allowed with a list of points as shape")
    center = checks.vector3("center", center)
    material = _check_material(material)
    tiny_face_tolerance = checks.real("tiny_face_tolerance", tiny_face_tolerance, 0, 1, hi_open=True)
    orientation = _check_orientation(orientation, seed)
    hull = shapes.hull_points(shape, diameter)
    if seed_points is None:
        seeds = uniform_seeds(n_cells, hull, np.random.default_rng([seed, 0]))
    else:
        seeds = np.array(checks.points("seed_points", seed_points))
    tess = native.tessellate(seeds.tolist(), hull_points=hull.tolist(), tiny_face_tolerance=tiny_face_tolerance)
    ids, interfaces, stats = _populate_scene(tess, _rigid_map(center, orientation), material)
    stats["hull_volume"] = tess["hull_volume"]
    volume = math.fsum(c["volume"] for c in tess["cells"])
    mass = math.fsum(O.bodies[i].state.mass for i in ids)
    return Particle(ids, interfaces, volume, mass, shapes.circumscribed_diameter(hull), Vector3(*center), orientation, material, stats)


def build_cells(cells, material=None, tolerance=None, angle_tolerance=1e-6):
    """Add user-made convex cells (a list of vertex lists, world coordinates) to the current scene and
    join every two cells whose faces coincide (coplanar within `tolerance` [m], default 1e-9 × the
    size of the assembly; opposite normals within `angle_tolerance` [rad]) by a cohesive interface
    over the faces' overlap. Raises ValueError naming the cell when one is flat or not convex."""
    material = _check_material(material)
    try:
        cell_list = [checks.points("cells[%d]" % k, c, min_count=4) for k, c in enumerate(cells)]
    except TypeError:
        raise TypeError("cells: expected a list of vertex lists")
    if not cell_list:
        raise ValueError("cells is invalid: at least one cell is needed")
    allpts = np.concatenate([np.array(c) for c in cell_list])
    size = np.linalg.norm(allpts.max(axis=0) - allpts.min(axis=0))
    if tolerance is None:
        tolerance = 1e-9 * size
    tolerance = checks.non_negative("tolerance", tolerance)
    angle_tolerance = checks.real("angle_tolerance", angle_tolerance, 0, 0.1, hi_open=True)
    tess = native.shared_faces(cell_list, tolerance, angle_tolerance, 0.0)
    ids, interfaces, stats = _populate_scene(tess, lambda p, rotate_only=False: p, material)
    volume = math.fsum(c["volume"] for c in tess["cells"])
    mass = math.fsum(O.bodies[i].state.mass for i in ids)
    centre = allpts.mean(axis=0)
    return Particle(ids, interfaces, volume, mass, shapes.circumscribed_diameter(allpts), Vector3(*centre), Quaternion(1, 0, 0, 0), material, stats)
