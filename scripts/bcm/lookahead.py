"""Whether the fragments of a scene, moving on as rigid bodies, will touch again soon: the impact's quiet end asks this
before it stops a run (ImpactSettings.end_guard), so that a fragment tumbling towards the plane or towards another
fragment is not left in flight with its collision still to come.

The prediction: each fragment moves as one rigid body under gravity with its present momentum and angular momentum
(torque-free, its angular velocity held: a short horizon), sampled so that no vertex moves more than the margin
between two samples (at most max_samples of them).  A fragment already touching the plane is left out of the plane test (it is supported:
its contacts' dissipation is what the quiet criterion measures).  Between fragments the cells are bounded by spheres
(centroid, farthest vertex), and a pair counts only if it comes within the margin while getting closer by more than
the margin: fragments that just separated overlap as spheres, and only approaching them matters.  Conservative by
design: a predicted contact only makes a run go on, never end sooner.

Contacts that cannot matter are not predicted: given the fragments' kinetic energies and a `negligible` energy, the
slowest fragments whose kinetic energies add up to at most that much are left out of the plane test and out of the
pairs they form with one another (a pair with any other fragment still counts).  A collision takes from the motion
at most the colliding fragments' kinetic energy at that moment, so with each fragment's energy counted as its kinetic
energy plus what gravity can add over the horizon (scene_contact_ahead does), what a run misses by ending before those
contacts is bounded by `negligible`: the impact's end gives it the quiet window's own tolerance
(ImpactSettings.guard_energy)."""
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


def negligible_fragments(energies, negligible):
    """The indices of the slowest fragments whose energies (one per fragment) add up to at most `negligible` (ties by
    index)."""
    small, total = set(), 0.0
    for k in sorted(range(len(energies)), key=lambda k: (energies[k], k)):
        total += energies[k]
        if total > negligible:
            break
        small.add(k)
    return small


def contact_ahead(fragments, touching_plane, horizon, margin, gravity=(0.0, 0.0, -9.81), plane_z=0.0, max_samples=2000, energies=None,
                  negligible=0.0):
    """The earliest time in (0, horizon] at which a fragment is predicted to touch the plane z = plane_z from above or
    to come within `margin` of another fragment, or None.  `fragments`: dicts with the rigid motion (center, velocity,
    angular_velocity, as fragments.Fragment has them) and the cells (dicts with centre and world vertices, k x 3);
    `touching_plane`: indices of the fragments touching the plane now; `energies` (one per fragment: what each could take
    into a collision) and `negligible` [J]: the fragments negligible_fragments() names are left out (the module's
    docstring)."""
    if not (horizon > 0 and margin > 0):
        raise ValueError("horizon = %r and margin = %r are invalid: both must be > 0" % (horizon, margin))
    if not negligible >= 0:
        raise ValueError("negligible = %r is invalid: it must be >= 0 [J]" % (negligible,))
    if energies is not None and len(energies) != len(fragments):
        raise ValueError("energies has %d values for %d fragments: one per fragment" % (len(energies), len(fragments)))
    if not fragments:
        return None
    small = negligible_fragments(energies, negligible) if energies is not None and negligible > 0 else set()
    g = np.asarray(gravity, float)
    motions = [tuple(np.asarray(f[key], float) for key in ("center", "velocity", "angular_velocity")) for f in fragments]
    cells = [c for f in fragments for c in f["cells"]]
    of = np.array([k for k, f in enumerate(fragments) for _ in f["cells"]])
    centres = np.array([c["centre"] for c in cells], float)
    radii = np.array([np.linalg.norm(np.asarray(c["vertices"]) - c["centre"], axis=1).max() for c in cells])
    fastest = 0.0
    for k, (C, V, W) in enumerate(motions):
        reach = float((np.linalg.norm(centres[of == k] - C, axis=1) + radii[of == k]).max())
        fastest = max(fastest, float(np.linalg.norm(V)) + float(np.linalg.norm(W)) * reach + float(np.linalg.norm(g)) * horizon)
    samples = int(min(max_samples, max(2, math.ceil(horizon * fastest / margin))))
    times = np.linspace(0.0, horizon, samples + 1)
    rotations = np.array([_rotations(W, times) for _, _, W in motions])  # (fragments, samples + 1, 3, 3)
    shifts = np.array([C + times[:, None] * V + 0.5 * times[:, None] ** 2 * g for C, V, _ in motions])
    earliest = None
    # the plane: the lowest vertex of each fragment that touches nothing there now
    for k in range(len(fragments)):
        if k in touching_plane or k in small:
            continue
        C = motions[k][0]
        vertices = np.concatenate([np.asarray(c["vertices"], float) for c in fragments[k]["cells"]]) - C
        lows = shifts[k][:, 2] + (rotations[k][:, 2, :] @ vertices.T).min(1) - plane_z
        hit = np.nonzero((lows <= margin) & (lows < lows[0] - margin))[0]
        if len(hit):
            earliest = times[hit[0]] if earliest is None else min(earliest, times[hit[0]])
    # between fragments: cells as spheres, pairs of different fragments that come within the margin while approaching
    if len(fragments) > 1:
        arms = centres - np.array([m[0] for m in motions])[of]
        paths = shifts[of].transpose(1, 0, 2) + np.einsum("ntij,nj->tni", rotations[of], arms)  # (samples + 1, cells, 3)
        minor = np.array([k in small for k in of], bool)
        other = (of[:, None] != of[None, :]) & ~(minor[:, None] & minor[None, :])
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


def scene_contact_ahead(fragments, horizon, margin, gravity=(0.0, 0.0, -9.81), plane_z=0.0, supported=True, negligible=0.0):
    """contact_ahead for the YADE scene: `fragments` a fragments.Fragments, whose rigid-body summaries give the motions
    and the energies by which the fragments whose contacts are negligible are left out (each fragment's cells' kinetic
    energies, its inner motion included, plus the most gravity adds over the horizon: m g (|V·ĝ| h + g h²/2)); the
    cells' shapes, and the fragments touching the plane (a real contact with a body that is not a cell).  With
    supported=False no fragment touching the plane is left out of the plane test: a scene in flight, where a fragment
    that has just left the plane may still have contact geometry with it (within the detection's alert distance)
    without resting on it."""
    from yade import O

    summaries = fragments.fragments()
    index = {i: k for k, f in enumerate(summaries) for i in f.cells}
    pieces = []
    for f in summaries:
        cells = []
        for i in f.cells:
            s = O.bodies[i].state
            cells.append({"centre": np.array(s.pos), "vertices": np.array([np.array(s.pos + s.ori * v) for v in O.bodies[i].shape.v])})
        pieces.append({"center": f.center, "velocity": f.velocity, "angular_velocity": f.angular_velocity, "cells": cells})
    touching = set()
    for I in (O.interactions if supported else ()):
        if not I.isReal or not len(I.geom.points1):
            continue
        if (I.id1 in index) != (I.id2 in index):
            touching.add(index[I.id1 if I.id1 in index else I.id2])
    g = float(np.linalg.norm(gravity))
    down = np.asarray(gravity, float) / g if g > 0 else np.zeros(3)
    energies = [f.kinetic + f.mass * g * (abs(float(np.dot(f.velocity, down))) * horizon + 0.5 * g * horizon ** 2) for f in summaries]
    return contact_ahead(pieces, touching, horizon, margin, gravity, plane_z, energies=energies, negligible=negligible)
