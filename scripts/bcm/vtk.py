"""ParaView output: a time series of VTK XML PolyData files and a .pvd collection that opens the run.

Files per snapshot k: cells_k.vtp (every face of every cell, with the cell's body id, fragment and
damage = failed share of its interface area) and interfaces_k.vtp (every interface polygon, with its
state 0 intact / 1 at threshold / 2 failed, G_n, G_t and area). Written here in a few lines of XML:
YADE's VTKExporter writes legacy .vtk files, which a .pvd collection cannot reference, and VTK's
Python package would be a large dependency for this.
"""
import os
from xml.sax.saxutils import quoteattr

import numpy as np
from yade import O


def _polydata(path, points, polygons, cell_data):
    """Writes an ASCII .vtp: `points` (N×3), `polygons` (lists of point indices), `cell_data`
    {name: values per polygon}."""
    offsets = np.cumsum([len(p) for p in polygons])
    with open(path, "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">\n<PolyData>\n')
        f.write('<Piece NumberOfPoints="%d" NumberOfPolys="%d">\n' % (len(points), len(polygons)))
        f.write('<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">\n')
        f.write("\n".join("%.17g %.17g %.17g" % tuple(p) for p in points))
        f.write("\n</DataArray></Points>\n<Polys>\n")
        f.write('<DataArray type="Int64" Name="connectivity" format="ascii">%s</DataArray>\n' % " ".join(str(i) for p in polygons for i in p))
        f.write('<DataArray type="Int64" Name="offsets" format="ascii">%s</DataArray>\n' % " ".join(str(o) for o in offsets))
        f.write("</Polys>\n<CellData>\n")
        for name, values in cell_data.items():
            kind = "Int64" if all(float(v).is_integer() for v in values) and name in ("body", "fragment", "state") else "Float64"
            f.write('<DataArray type="%s" Name=%s format="ascii">%s</DataArray>\n' % (kind, quoteattr(name), " ".join(repr(v) if kind == "Float64" else str(int(v)) for v in values)))
        f.write("</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n")


class VTKWriter:
    """Snapshots of a particle's cells and interfaces for ParaView; open DIRECTORY/run.pvd."""

    def __init__(self, particle, directory, fragments=None):
        from .fragments import Fragments
        self.particle = particle
        self.directory = directory
        self.fragments = fragments if fragments is not None else Fragments(particle)
        self.snapshots = []  # (time, cells file, interfaces file)
        os.makedirs(directory, exist_ok=True)
        probe = os.path.join(directory, ".write-test")
        with open(probe, "w"):
            pass
        os.remove(probe)

    def write(self):
        """Writes the current state and rewrites the .pvd collection; returns the two file names."""
        self.fragments.update()
        k = len(self.snapshots)
        label = {bid: l for bid, l in zip(self.fragments.cells, self.fragments.labels)}
        interactions = self.particle.interactions()
        failed_area = {bid: 0.0 for bid in self.particle.cell_ids}
        total_area = {bid: 0.0 for bid in self.particle.cell_ids}
        for itf, I in zip(self.particle.interfaces, interactions):
            for bid in (itf.id1, itf.id2):
                total_area[bid] += itf.area
                if I.phys.failed:
                    failed_area[bid] += itf.area
        points, polygons, body, fragment, damage = [], [], [], [], []
        for bid in self.particle.cell_ids:
            b = O.bodies[bid]
            R = np.array(b.state.ori.toRotationMatrix())
            x = np.array([list(v) for v in b.shape.v]) @ R.T + np.array(list(b.state.pos))
            base = len(points)
            points.extend(x.tolist())
            tri = list(b.shape.GetSurfaceTriangulation())
            for t in range(0, len(tri), 3):
                polygons.append([base + tri[t], base + tri[t + 1], base + tri[t + 2]])
                body.append(bid)
                fragment.append(label[bid])
                damage.append(failed_area[bid] / total_area[bid] if total_area[bid] > 0 else 0.0)
        cells_file = "cells_%05d.vtp" % k
        _polydata(os.path.join(self.directory, cells_file), points, polygons, {"body": body, "fragment": fragment, "damage": damage})
        points, polygons, state, Gn, Gt, area = [], [], [], [], [], []
        for itf, I in zip(self.particle.interfaces, interactions):
            b1 = O.bodies[itf.id1]
            R = np.array(b1.state.ori.toRotationMatrix())
            x = np.array([list(v) for v in I.geom.polygon1]) @ R.T + np.array(list(b1.state.pos))
            polygons.append(list(range(len(points), len(points) + len(x))))
            points.extend(x.tolist())
            state.append(I.phys.state)
            Gn.append(I.phys.Gn)
            Gt.append(I.phys.Gt)
            area.append(itf.area)
        interfaces_file = "interfaces_%05d.vtp" % k
        _polydata(os.path.join(self.directory, interfaces_file), points, polygons, {"state": state, "Gn": Gn, "Gt": Gt, "area": area})
        self.snapshots.append((O.time, cells_file, interfaces_file))
        with open(os.path.join(self.directory, "run.pvd"), "w") as f:
            f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n<Collection>\n')
            for t, c, i in self.snapshots:
                f.write('<DataSet timestep="%.17g" part="0" file="%s"/>\n<DataSet timestep="%.17g" part="1" file="%s"/>\n' % (t, c, t, i))
            f.write("</Collection>\n</VTKFile>\n")
        return cells_file, interfaces_file
