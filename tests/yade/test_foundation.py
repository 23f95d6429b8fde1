"""The plug-in is loaded, its material validates input, and scenes holding it round-trip."""
import math
import unittest

import yade
from yade import O, polyhedra_utils
from yade.wrapper import BondedCellMat

ATTRIBUTES = {"density": 2500.0, "Cn": 1e6, "Ct": 1e6, "Gfn": 1.0, "Gft": 1.0, "mu": 0.4, "en": 0.0, "et": 0.0}


class PluginLoaded(unittest.TestCase):
    def test_classes_exist_in_yade(self):
        self.assertTrue(hasattr(yade.wrapper, "BondedCellMat"))
        self.assertIn("CGAL", yade.config.features)
        self.assertTrue(isinstance(BondedCellMat(), yade.wrapper.Material))

    def test_bcm_package_imports(self):
        import bcm
        self.assertIs(bcm.BondedCellMat, BondedCellMat)

    def test_every_attribute_documented(self):
        for name in ATTRIBUTES:
            doc = getattr(BondedCellMat, name).__doc__ or ""
            self.assertGreater(len(doc), 20, name)


class MaterialValidation(unittest.TestCase):
    def test_defaults(self):
        m = BondedCellMat()
        for name, value in ATTRIBUTES.items():
            self.assertEqual(getattr(m, name), value, name)
        self.assertAlmostEqual(m.normalFailureOpening(), 1e-6)

    def test_valid_values_accepted(self):
        m = BondedCellMat(Cn=2e6, Ct=0, Gfn=0.5, Gft=3, mu=0, en=1, et=0.3, density=1000)
        self.assertEqual((m.Cn, m.Ct, m.en, m.density), (2e6, 0, 1, 1000))
        self.assertEqual(m.tangentialFailureSlip(), math.inf)

    def assertRejected(self, name, value, range_text):
        m = BondedCellMat()
        before = getattr(m, name)
        with self.assertRaises(ValueError) as ctx:
            setattr(m, name, value)
        msg = str(ctx.exception)
        self.assertIn("BondedCellMat." + name, msg)
        self.assertIn(range_text, msg)
        self.assertEqual(getattr(m, name), before, "a rejected value must not stay in the material")
        with self.assertRaises(ValueError):
            BondedCellMat(**{name: value})

    def test_invalid_values_rejected_with_name_and_range(self):
        for name in ("Cn", "Ct", "Gfn", "Gft", "mu"):
            self.assertRejected(name, -1.0, "[0, inf)")
            self.assertRejected(name, float("nan"), "[0, inf)")
        for name in ("en", "et"):
            self.assertRejected(name, -0.1, "[0, 1]")
            self.assertRejected(name, 1.5, "[0, 1]")
        self.assertRejected("density", 0.0, "(0, inf)")
        self.assertRejected("density", -2500.0, "(0, inf)")


class SaveLoadRoundTrip(unittest.TestCase):
    def setUp(self):
        O.reset()

    def test_scene_with_material_and_polyhedron_survives_saveTmp_loadTmp(self):
        mat = BondedCellMat(Cn=3e6, Ct=2e6, Gfn=0.7, Gft=0.9, mu=0.25, en=0.1, et=0.2, density=2000, label="cells")
        O.materials.append(mat)
        cube = [(0, 0, 0), (1e-3, 0, 0), (0, 1e-3, 0), (1e-3, 1e-3, 0), (0, 0, 1e-3), (1e-3, 0, 1e-3), (0, 1e-3, 1e-3), (1e-3, 1e-3, 1e-3)]
        b = polyhedra_utils.polyhedra(mat, v=cube)
        O.bodies.append(b)
        O.saveTmp("roundtrip")
        O.reset()
        O.loadTmp("roundtrip")
        loaded = O.materials[0]
        self.assertIsInstance(loaded, BondedCellMat)
        for name, value in dict(Cn=3e6, Ct=2e6, Gfn=0.7, Gft=0.9, mu=0.25, en=0.1, et=0.2, density=2000).items():
            self.assertEqual(getattr(loaded, name), value, name)
        self.assertEqual(loaded.label, "cells")
        self.assertIsInstance(O.bodies[0].mat, BondedCellMat)
        self.assertAlmostEqual(O.bodies[0].state.mass, 2000 * 1e-9, delta=1e-18)
        # the validation snapshot is rebuilt on load: a bad value is still rejected and reverted
        with self.assertRaises(ValueError):
            loaded.Cn = -5
        self.assertEqual(loaded.Cn, 3e6)


if __name__ == "__main__":
    unittest.main()
