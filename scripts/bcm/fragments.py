"""Fragments: connected components of cells through intact interfaces (MODEL.md §5).

The graph only loses edges (interfaces fail, never heal), so components only split: after failures,
only the components that held a newly failed interface are searched again.
"""
import math

import numpy as np
from yade import O


def components(n, edges):
    """Labels 0..k-1 of the connected components of nodes 0..n-1 joined by `edges` (pairs); a
    component's label is the rank of its smallest node, so labels do not depend on edge order."""
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in edges:
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = sorted({find(i) for i in range(n)})
    rank = {r: k for k, r in enumerate(roots)}
    return [rank[find(i)] for i in range(n)]


def split(labels, intact_edges, affected):
    """New labels after edges were removed, searching only the components in `affected` (a set of
    labels); `intact_edges` are the remaining edges. Labels are renumbered as in components()."""
    members = [i for i, l in enumerate(labels) if l in affected]
    index = {i: k for k, i in enumerate(members)}
    local = components(len(members), [(index[a], index[b]) for a, b in intact_edges if a in index and b in index])
    # give the pieces fresh labels, then renumber everything canonically (smallest member first)
    fresh = list(labels)
    top = max(labels) + 1 if labels else 0
    for i, l in zip(members, local):
        fresh[i] = top + l
    first = {}
    for i, l in enumerate(fresh):
        first.setdefault(l, i)
    order = {l: k for k, l in enumerate(sorted(first, key=first.get))}
    return [order[l] for l in fresh]


class Fragment:
    """One fragment: its cells (body ids) and rigid-body summary, as of the last update.
    kinetic_translation = ½ M |V|²; kinetic_rotation = ½ ωᵀ I ω of the fragment as a rigid body
    (ω = I⁻¹ L about its centre of mass); kinetic = Σ cells' kinetic energies (≥ the sum of both)."""

    __slots__ = ("cells", "mass", "center", "velocity", "angular_velocity", "kinetic", "kinetic_translation", "kinetic_rotation")

    def __repr__(self):
        return "Fragment(%d cells, mass %.4g kg)" % (len(self.cells), self.mass)


class Fragments:
    """Fragments of a Particle in the current scene, updated incrementally by update()."""

    def __init__(self, particle):
        self.particle = particle
        self.cells = list(particle.cell_ids)
        self._index = {bid: k for k, bid in enumerate(self.cells)}
        self._edges = [(self._index[i.id1], self._index[i.id2]) for i in particle.interfaces]
        self._interactions = particle.interactions()
        self._failed = [bool(I.phys.failed) for I in self._interactions]
        self.labels = components(len(self.cells), [e for e, f in zip(self._edges, self._failed) if not f])

    def update(self):
        """Take newly failed interfaces into account; returns the number of fragments."""
        affected = set()
        for k, I in enumerate(self._interactions):
            if not self._failed[k] and I.phys.failed:
                self._failed[k] = True
                affected.add(self.labels[self._edges[k][0]])
        if affected:
            self.labels = split(self.labels, [e for e, f in zip(self._edges, self._failed) if not f], affected)
        return self.count

    @property
    def count(self):
        """N_f, the number of fragments."""
        return max(self.labels) + 1 if self.labels else 0

    def fragments(self):
        """The fragments, largest mass first."""
        groups = {}
        for k, l in enumerate(self.labels):
            groups.setdefault(l, []).append(self.cells[k])
        out = [self._summary(ids) for ids in groups.values()]
        out.sort(key=lambda f: (-f.mass, f.cells[0]))
        return out

    def masses(self):
        """Fragment masses [kg], largest first."""
        return [f.mass for f in self.fragments()]

    def largest_fraction(self):
        """Mass of the largest fragment over the particle's mass."""
        m = self.masses()
        return m[0] / math.fsum(m)

    @staticmethod
    def _summary(ids):
        f = Fragment()
        f.cells = sorted(ids)
        m = np.array([O.bodies[i].state.mass for i in f.cells])
        x = np.array([list(O.bodies[i].state.pos) for i in f.cells])
        v = np.array([list(O.bodies[i].state.vel) for i in f.cells])
        f.mass = float(m.sum())
        f.center = (m[:, None] * x).sum(axis=0) / f.mass
        f.velocity = (m[:, None] * v).sum(axis=0) / f.mass
        I = np.zeros((3, 3))
        L = np.zeros(3)
        kinetic = 0.0
        for k, i in enumerate(f.cells):
            st = O.bodies[i].state
            R = np.array(st.ori.toRotationMatrix())
            Ic = R @ np.diag(list(st.inertia)) @ R.T
            w = np.array(list(st.angVel))
            r = x[k] - f.center
            I += Ic + m[k] * (r @ r * np.eye(3) - np.outer(r, r))
            L += Ic @ w + m[k] * np.cross(r, v[k] - f.velocity)
            kinetic += 0.5 * m[k] * v[k] @ v[k] + 0.5 * w @ Ic @ w
        f.angular_velocity = np.linalg.solve(I, L)
        f.kinetic = kinetic
        f.kinetic_translation = 0.5 * f.mass * f.velocity @ f.velocity
        f.kinetic_rotation = 0.5 * f.angular_velocity @ I @ f.angular_velocity
        return f
