"""Whether the fragments of a scene, moving on as rigid bodies, will touch again soon: the impact's quiet end asks this
before it stops a run (ImpactSettings.end_guard), so that a fragment tumbling towards the plane or towards another
fragment is not left in flight with its collision still to come.

The prediction: each fragment moves as one rigid body under gravity with its present momentum and angular momentum
(torque-free, its angular velocity held: a short horizon), sampled so that no vertex moves more than the margin
between two samples (at most max_samples of them).  A fragment already touching the plane is left out of the plane test (it is supported:
its contacts' dissipation is what the quiet criterion measures).  Between fragments the cells are bounded by spheres
(centroid, farthest vertex), and a pair counts only if it comes within the margin while getting closer by more than
the margin: fragments that just separated overlap as spheres, and only approaching them matters.  Conservative by
design: a predicted contact only makes a run go on, never end sooner."""
import math

import numpy as np

__all__ = ["contact_ahead", "scene_contact_ahead"]


def _rotations(omega, times):
    """Rodrigues' rotation by omega * t for each t: array (len(times), 3, 3)."""
    speed = float(np.linalg.norm(omega))
    if speed == 0.0:
        return np.broadcast_to(np.eye(3), (len(times), 3, 3))
    k = omega / speed
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = speed * np.asarray(times)
    return np.eye(3) + np.sin(a)[:, None, None] * K + (1 - np.cos(a))[:, None, None] * (K @ K)


def _rigid_motion(masses, centres, velocities, spins, inertias):
    """The rigid motion of cells moving together: centre, velocity, angular velocity (from the angular momentum)."""
    M = masses.sum()
    C = (masses[:, None] * centres).sum(0) / M
    V = (masses[:, None] * velocities).sum(0) / M
    d = centres - C
    L = (masses[:, None] * np.cross(d, velocities - V)).sum(0) + np.einsum("nij,nj->i", inertias, spins)
    I = inertias.sum(0) + (masses[:, None, None] * ((d * d).sum(1)[:, None, None] * np.eye(3) - d[:, :, None] * d[:, None, :])).sum(0)
    return C, V, np.linalg.solve(I, L)


def contact_ahead(cells, fragment_of, touching_plane, horizon, margin, gravity=(0.0, 0.0, -9.81), plane_z=0.0, max_samples=2000):
    """The earliest time in (0, horizon] at which a fragment is predicted to touch the plane z = plane_z from above or
    to come within `margin` of another fragment, or None.  `cells`: dicts with mass, centre, velocity, spin (angular
    velocity), inertia (3x3, world), vertices (k x 3, world); `fragment_of`: each cell's fragment label;
    `touching_plane`: labels of fragments touching the plane now."""
    if not (horizon > 0 and margin > 0):
        raise ValueError("horizon = %r and margin = %r are invalid: both must be > 0" % (horizon, margin))
    g = np.asarray(gravity, float)
    labels = sorted(set(fragment_of))
    if not cells:
        return None
    rank = {f: k for k, f in enumerate(labels)}
    of = np.array([rank[f] for f in fragment_of])
    centres = np.array([c["centre"] for c in cells], float)
    radii = np.array([np.linalg.norm(np.asarray(c["vertices"]) - c["centre"], axis=1).max() for c in cells])
    motions, fastest = [], 0.0
    for k in range(len(labels)):
        idx = np.nonzero(of == k)[0]
        arr = lambda key: np.array([cells[i][key] for i in idx], float)
        C, V, W = _rigid_motion(arr("mass"), centres[idx], arr("velocity"), arr("spin"), arr("inertia"))
        motions.append((C, V, W))
        reach = float((np.linalg.norm(centres[idx] - C, axis=1) + radii[idx]).max())
        fastest = max(fastest, float(np.linalg.norm(V)) + float(np.linalg.norm(W)) * reach + float(np.linalg.norm(g)) * horizon)
    samples = int(min(max_samples, max(2, math.ceil(horizon * fastest / margin))))
    times = np.linspace(0.0, horizon, samples + 1)
    rotations = np.array([_rotations(W, times) for _, _, W in motions])  # (fragments, samples + 1, 3, 3)
    shifts = np.array([C + times[:, None] * V + 0.5 * times[:, None] ** 2 * g for C, V, _ in motions])
    earliest = None
    # the plane: the lowest vertex of each fragment that touches nothing there now
    for k, f in enumerate(labels):
        if f in touching_plane:
            continue
        C = motions[k][0]
        vertices = np.concatenate([np.asarray(cells[i]["vertices"], float) for i in np.nonzero(of == k)[0]]) - C
        lows = shifts[k][:, 2] + (rotations[k][:, 2, :] @ vertices.T).min(1) - plane_z
        hit = np.nonzero((lows <= margin) & (lows < lows[0] - margin))[0]
        if len(hit):
            earliest = times[hit[0]] if earliest is None else min(earliest, times[hit[0]])
    # between fragments: cells as spheres, pairs of different fragments that come within the margin while approaching
    if len(labels) > 1:
        arms = centres - np.array([m[0] for m in motions])[of]
        paths = shifts[of].transpose(1, 0, 2) + np.einsum("ntij,nj->tni", rotations[of], arms)  # (samples + 1, cells, 3)
        other = of[:, None] != of[None, :]
        reach = radii[:, None] + radii[None, :]
        now = np.linalg.norm(paths[0][:, None, :] - paths[0][None, :, :], axis=2) - reach
        block = max(1, int(2e6 // (len(cells) ** 2)))
        for start in range(1, len(times), block):
            if earliest is not None and times[start] >= earliest:
                break
            p = paths[start:start + block]
            gaps = np.linalg.norm(p[:, :, None, :] - p[:, None, :, :], axis=3) - reach
            close = (gaps <= margin) & (gaps < now - margin) & other
            hit = np.nonzero(close.any(axis=(1, 2)))[0]
            if len(hit):
                t = times[start + hit[0]]
                earliest = t if earliest is None else min(earliest, t)
                break
    return earliest


def scene_contact_ahead(cell_ids, labels, horizon, margin, gravity=(0.0, 0.0, -9.81), plane_z=0.0):
    """contact_ahead for the YADE scene: the cells' state and shapes (`labels`: each cell's fragment, as
    fragments.Fragments.labels), and the fragments touching the plane (a real contact with a body that is not a cell)."""
    from yade import O

    cells = []
    cell_set = set(cell_ids)
    fragment_of = dict(zip(cell_ids, labels))
    for i in cell_ids:
        b = O.bodies[i]
        s = b.state
        R = np.array(s.ori.toRotationMatrix())
        cells.append({"mass": s.mass, "centre": np.array(s.pos), "velocity": np.array(s.vel), "spin": np.array(s.angVel),
                      "inertia": R @ np.diag(np.array(s.inertia)) @ R.T,
                      "vertices": np.array([np.array(s.pos + s.ori * v) for v in b.shape.v])})
    touching = set()
    for I in O.interactions:
        if not I.isReal or not len(I.geom.points1):
            continue
        if (I.id1 in cell_set) != (I.id2 in cell_set):
            touching.add(fragment_of[I.id1 if I.id1 in cell_set else I.id2])
    return contact_ahead(cells, list(labels), touching, horizon, margin, gravity, plane_z)
