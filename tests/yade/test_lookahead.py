"""bcm.lookahead: the fragments' rigid motions predicted over a horizon, on cases with closed-form answers."""
import math
import unittest

import numpy as np

from bcm.lookahead import contact_ahead, negligible_fragments

G = 9.81


def cube(centre, half=1e-4):
    """A cube cell as contact_ahead reads it: its centre and world vertices."""
    c = np.asarray(centre, float)
    corners = np.array([[x, y, z] for x in (-half, half) for y in (-half, half) for z in (-half, half)])
    return {"centre": c, "vertices": c + corners}


def fragment(*cells, velocity=(0, 0, 0), spin=(0, 0, 0)):
    """Cells moving as one rigid body (equal masses: the centre is their mean) with this velocity and spin."""
    return {"center": np.mean([c["centre"] for c in cells], axis=0), "velocity": np.asarray(velocity, float),
            "angular_velocity": np.asarray(spin, float), "cells": list(cells)}


class ContactAhead(unittest.TestCase):
    margin = 1e-6

    def test_a_falling_cube_meets_the_plane_when_its_lowest_face_does(self):
        # lowest face 1e-5 m up, falling at 0.1 m/s: z(t) = 1e-5 - 0.1 t - g t²/2 reaches the margin at t*
        h, v = 1e-5, 0.1
        ahead = contact_ahead([fragment(cube((0, 0, 1e-4 + h)), velocity=(0, 0, -v))], set(), 1e-3, self.margin)
        expected = (-v + math.sqrt(v * v + 2 * G * (h - self.margin))) / G
        self.assertIsNotNone(ahead)
        self.assertLess(abs(ahead - expected), 1.1e-5)  # within one sample (110 over the horizon)

    def test_a_rising_cube_or_one_touching_the_plane_is_not_a_contact_ahead(self):
        rising = fragment(cube((0, 0, 1e-4 + 1e-7)), velocity=(0, 0, 0.5))
        self.assertIsNone(contact_ahead([rising], set(), 1e-4, self.margin))
        # a fragment on the plane is supported: it falls in the prediction, but is left out of the plane test
        resting = fragment(cube((0, 0, 1e-4)))
        self.assertIsNotNone(contact_ahead([resting], set(), 1e-2, self.margin))
        self.assertIsNone(contact_ahead([resting], {0}, 1e-2, self.margin))

    def test_a_spinning_cube_above_the_plane_swings_a_corner_down(self):
        # a cube resting on nothing, 2e-5 m up, turning about x: its corners swing down by (√2 - 1) half
        spinning = fragment(cube((0, 0, 1e-4 + 2e-5)), spin=(1e4, 0, 0))
        ahead = contact_ahead([spinning], set(), 1e-4, self.margin)
        self.assertIsNotNone(ahead)
        self.assertLess(ahead, math.pi / 4 / 1e4)
        self.assertIsNone(contact_ahead([fragment(cube((0, 0, 1e-4 + 2e-5)))], set(), 1e-4, self.margin))

    def test_fragments_flying_apart_stay_apart_and_approaching_ones_do_not(self):
        a, b = cube((0, 0, 1e-3)), cube((2.2e-4 * math.sqrt(3), 0, 1e-3))
        apart = [fragment(a, velocity=(-1, 0, 0)), fragment(b, velocity=(1, 0, 0))]
        self.assertIsNone(contact_ahead(apart, set(), 1e-4, self.margin))
        # approaching at 2 m/s: the spheres (radius √3·1e-4) touch when the centres are 2√3·1e-4 apart
        closing = [fragment(a, velocity=(1, 0, 0)), fragment(b, velocity=(-1, 0, 0))]
        ahead = contact_ahead(closing, set(), 1e-4, self.margin)
        self.assertIsNotNone(ahead)
        self.assertLess(abs(ahead - (0.2e-4 * math.sqrt(3) - self.margin) / 2), 2e-6)
        # the same two cells in one fragment (their momenta cancel: it is at rest): nothing between fragments to meet
        self.assertIsNone(contact_ahead([fragment(a, b)], set(), 1e-4, self.margin))

    def test_the_slowest_fragments_within_the_negligible_energy_are_left_out(self):
        # ascending energies 1, 2, 3 (indices 2, 0, 1): within 3.5 the first two together, within 0.5 none
        self.assertEqual(negligible_fragments([2.0, 3.0, 1.0], 3.5), {0, 2})
        self.assertEqual(negligible_fragments([2.0, 3.0, 1.0], 0.5), set())
        self.assertEqual(negligible_fragments([2.0, 3.0, 1.0], 6.0), {0, 1, 2})

    def test_a_negligible_fragment_falling_on_the_plane_holds_nothing(self):
        falling = [fragment(cube((0, 0, 1e-4 + 1e-5)), velocity=(0, 0, -0.1))]
        self.assertIsNotNone(contact_ahead(falling, set(), 1e-3, self.margin, energies=[1.0], negligible=0.5))
        self.assertIsNone(contact_ahead(falling, set(), 1e-3, self.margin, energies=[1.0], negligible=1.0))

    def test_two_negligible_fragments_may_meet_but_not_one_with_a_fragment_that_counts(self):
        a, b = cube((0, 0, 1e-3)), cube((2.2e-4 * math.sqrt(3), 0, 1e-3))
        closing = [fragment(a, velocity=(1, 0, 0)), fragment(b, velocity=(-1, 0, 0))]
        self.assertIsNone(contact_ahead(closing, set(), 1e-4, self.margin, energies=[1.0, 1.0], negligible=2.0))
        # the energies add up: only the slower one is negligible, and its pair with the other still counts
        self.assertIsNotNone(contact_ahead(closing, set(), 1e-4, self.margin, energies=[1.0, 1.5], negligible=2.0))

    def test_bad_horizon_or_margin_is_refused(self):
        for horizon, margin in ((0, 1e-6), (1e-4, 0), (-1, 1e-6)):
            with self.assertRaises(ValueError):
                contact_ahead([fragment(cube((0, 0, 1)))], set(), horizon, margin)
        with self.assertRaises(ValueError):
            contact_ahead([fragment(cube((0, 0, 1)))], set(), 1e-4, 1e-6, energies=[1.0], negligible=-1.0)
        with self.assertRaises(ValueError):
            contact_ahead([fragment(cube((0, 0, 1)))], set(), 1e-4, 1e-6, energies=[1.0, 2.0], negligible=1.0)


if __name__ == "__main__":
    unittest.main()
