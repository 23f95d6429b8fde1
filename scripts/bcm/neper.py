"""Reading NEPER tessellation files (.tess, the format the BCM papers used) without NEPER.

Subset read: the sections **vertex (id x y z state), **face (first line of each face: id, number of
vertices, vertex ids; the face's three following lines - edges, plane equation, state - are skipped)
and **polyhedron (id, number of faces, signed face ids). Everything else (**cell seeds and
orientations, **edge, **domain, periodicity, scales) is ignored: cells are rebuilt as the convex hulls
of their faces' vertices, which is what a standard (non-periodic, non-regularised) 3D tessellation is.
"""
from . import checks


class TessFormatError(ValueError):
    """A .tess file that cannot be read; the message names the file, the line and what was expected."""


def _sections(lines):
    """Line index of every '**name' section header."""
    out = {}
    for k, line in enumerate(lines):
        s = line.strip()
        if s.startswith("**") and not s.startswith("***"):
            out.setdefault(s[2:].split()[0], k)
    return out


def read_tess(path):
    """Cells of a NEPER .tess file, as a list of vertex lists (coordinates as written, i.e. in the
    tessellation's units), ready for bcm.build_cells (scale them first if needed)."""
    try:
        with open(path) as f:
            lines = f.read().splitlines()
    except OSError as exc:
        raise TessFormatError("cannot read tessellation file %s: %s" % (path, exc.strerror)) from exc
    if not any(l.strip().startswith("***tess") for l in lines[:5]):
        raise TessFormatError("%s is not a NEPER .tess file (no '***tess' header in its first lines)" % path)
    sec = _sections(lines)
    for name in ("vertex", "face", "polyhedron"):
        if name not in sec:
            raise TessFormatError("%s: section **%s is missing (a 3D tessellation needs **vertex, **face and **polyhedron)" % (path, name))

    def ints(k, what):
        try:
            return [int(t) for t in lines[k].split()]
        except (IndexError, ValueError):
            raise TessFormatError("%s, line %d: expected %s, found %r" % (path, k + 1, what, lines[k] if k < len(lines) else "end of file"))

    def count_after(name):
        v = ints(sec[name] + 1, "the number of entries of **%s" % name)
        if len(v) != 1 or v[0] < 0:
            raise TessFormatError("%s, line %d: expected the number of entries of **%s" % (path, sec[name] + 2, name))
        return v[0]

    vertices = {}
    k = sec["vertex"] + 2
    for _ in range(count_after("vertex")):
        tok = lines[k].split() if k < len(lines) else []
        try:
            vertices[int(tok[0])] = checks.vector3("vertex %s" % tok[0], [float(x) for x in tok[1:4]])
        except (IndexError, ValueError):
            raise TessFormatError("%s, line %d: expected 'id x y z state', found %r" % (path, k + 1, lines[k] if k < len(lines) else "end of file"))
        k += 1

    faces = {}
    k = sec["face"] + 2
    for _ in range(count_after("face")):
        v = ints(k, "'id n v1 ... vn' of a face")
        if len(v) < 2 or len(v) != 2 + v[1] or v[1] < 3:
            raise TessFormatError("%s, line %d: expected 'id n v1 ... vn' with n >= 3 vertex ids" % (path, k + 1))
        missing = [i for i in v[2:] if i not in vertices]
        if missing:
            raise TessFormatError("%s, line %d: face %d uses undefined vertices %s" % (path, k + 1, v[0], missing))
        faces[v[0]] = v[2:]
        k += 4

    cells = []
    k = sec["polyhedron"] + 2
    for _ in range(count_after("polyhedron")):
        v = ints(k, "'id n f1 ... fn' of a polyhedron")
        if len(v) < 2 or len(v) != 2 + v[1] or v[1] < 4:
            raise TessFormatError("%s, line %d: expected 'id n f1 ... fn' with n >= 4 face ids" % (path, k + 1))
        ids = sorted({vid for f in v[2:] for vid in faces.get(abs(f), [])})
        if any(abs(f) not in faces for f in v[2:]):
            raise TessFormatError("%s, line %d: polyhedron %d uses undefined faces" % (path, k + 1, v[0]))
        cells.append([vertices[i] for i in ids])
        k += 1
    if not cells:
        raise TessFormatError("%s holds no polyhedra" % path)
    return cells
