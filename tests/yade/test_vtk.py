"""ParaView output (issue 5, part): structure of the .vtp snapshots and the .pvd collection."""
import os
import tempfile
import unittest
import xml.etree.ElementTree as ET

from yade import O

import bcm


class Output(unittest.TestCase):
    def test_snapshots_hold_every_cell_face_and_interface(self):
        O.reset()
        p = bcm.build_particle(n_cells=12, seed=5, material=bcm.BondedCellMat(Gfn=0.0))
        O.engines = bcm.scene.engines(gravity=(0, 0, 0))
        O.dt = 1e-7
        with tempfile.TemporaryDirectory() as d:
            w = bcm.VTKWriter(p, d)
            w.write()
            O.step()  # every interface fails (G_fn = 0)
            cells, interfaces = w.write()
            triangles = sum(len(O.bodies[i].shape.GetSurfaceTriangulation()) // 3 for i in p.cell_ids)
            piece = ET.parse(os.path.join(d, cells)).getroot().find("PolyData/Piece")
            self.assertEqual(int(piece.get("NumberOfPolys")), triangles)
            arrays = {a.get("Name"): a.text.split() for a in piece.find("CellData")}
            self.assertEqual(len(arrays["fragment"]), triangles)
            self.assertEqual(sorted(set(int(x) for x in arrays["fragment"])), list(range(12)))  # one fragment per cell
            self.assertTrue(all(float(x) == 1.0 for x in arrays["damage"]))
            piece = ET.parse(os.path.join(d, interfaces)).getroot().find("PolyData/Piece")
            self.assertEqual(int(piece.get("NumberOfPolys")), len(p.interfaces))
            states = [int(a) for a in piece.find("CellData").find("DataArray[@Name='state']").text.split()]
            self.assertEqual(set(states), {2})
            datasets = ET.parse(os.path.join(d, "run.pvd")).getroot().findall("Collection/DataSet")
            self.assertEqual(len(datasets), 4)
            for ds in datasets:
                self.assertTrue(os.path.exists(os.path.join(d, ds.get("file"))))

    def test_unwritable_directory_is_reported_before_the_run(self):
        O.reset()
        p = bcm.build_particle(n_cells=2, seed=1)
        with self.assertRaises(OSError):
            bcm.VTKWriter(p, "/proc/bcm-cannot-write-here")


if __name__ == "__main__":
    unittest.main()
