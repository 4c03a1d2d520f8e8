"""The add-on's plain-Python core (no bpy): what it reports after Generate.
Run with /usr/bin/python3 tests/python/test_core.py (PYTHONPATH=addon)."""

import unittest

from nurbs_atlas.core import figures
from nurbs_atlas.core.native import native
from nurbs_atlas.core.options import DEFAULTS, PREFERENCE_OPTIONS, RANGES, option_value, stored_texture_size


class StretchWarnings(unittest.TestCase):
    def test_names_the_worst_patches_first(self):
        l2 = [1.0, 2.5, 1.2, 7.0, 2.5, 3.0, 2.0]
        labels = [f"patch {p}" for p in range(len(l2))]
        w = figures.stretch_warnings(l2, labels, "WEAK")
        self.assertEqual(len(w), 4)
        self.assertTrue(w[0].startswith("patch 3: L2 stretch 7.00"))
        self.assertTrue(w[1].startswith("patch 5: L2 stretch 3.00"))
        self.assertTrue(w[2].startswith("patch 1: L2 stretch 2.50"))  # a tie goes by patch
        self.assertEqual(w[3], "1 more patches stretch over 2")
        self.assertIn("strictness None", w[0])

    def test_at_the_limit_or_below_nothing(self):
        self.assertEqual(figures.stretch_warnings([1.0, 2.0, 1.9], ["a", "b", "c"], "STRONG"), [])

    def test_advice_follows_the_strictness(self):
        self.assertIn("holds its rotation", figures.stretch_warnings([3.0], ["a"], "STRONG")[0])
        none = figures.stretch_warnings([3.0], ["a"], "NONE")[0]
        self.assertNotIn("strictness None", none)
        self.assertIn("grid cells", none)


class OptionRanges(unittest.TestCase):
    """The add-on's sliders stay inside what the core accepts (its one table, options.h): a
    value the add-on offers is never refused by build_atlas."""

    def test_within_the_core(self):
        core = native().atlas_option_ranges()
        self.assertEqual(sorted(core), ["grid_cells", "margin", "texture_height", "texture_size", "texture_width",
                                        "threshold", "tiles"])
        for name, (lo, hi) in RANGES.items():
            if name not in core:
                continue  # tessellation options: the add-on's own
            self.assertGreaterEqual(lo, core[name]["min"], name)
            self.assertLessEqual(hi, core[name]["max"], name)
            self.assertTrue(lo <= DEFAULTS.get(name, DEFAULTS["texture_width"]) <= hi, name)
        self.assertTrue(set(core) <= set(RANGES))


class StoredTextureSize(unittest.TestCase):
    """The image size a stored atlas's sewing pattern needs, from its stored options."""

    def test_both_sides_or_one_square(self):
        self.assertEqual(stored_texture_size({"texture_width": 1024, "texture_height": 256}), (1024, 256))
        self.assertEqual(stored_texture_size({"texture_size": 512}), (512, 512))
        self.assertEqual(stored_texture_size({}), (DEFAULTS["texture_width"], DEFAULTS["texture_height"]))


class OptionPrecedence(unittest.TestCase):
    """One rule for which value an option takes: the operator's argument, then the scene's
    own value, then the add-on preference (for the options it holds), then the scene's."""

    def test_argument_first(self):
        self.assertEqual(option_value("threshold", argument=0.5, scene=0.2, scene_own=True, preference=0.3), 0.5)

    def test_then_the_scene_where_it_has_its_own(self):
        self.assertEqual(option_value("threshold", scene=0.2, scene_own=True, preference=0.3), 0.2)

    def test_then_the_preference(self):
        self.assertEqual(option_value("threshold", scene=0.2, scene_own=False, preference=0.3), 0.3)
        self.assertEqual(option_value("strictness", scene="WEAK", preference="NONE"), "NONE")

    def test_the_scene_for_what_the_preferences_do_not_hold(self):
        self.assertNotIn("texture_width", PREFERENCE_OPTIONS)
        self.assertEqual(option_value("texture_width", scene=1024, preference=4096), 1024)
        self.assertEqual(option_value("margin"), DEFAULTS["margin"])

    def test_an_argument_equal_to_the_default_still_wins(self):
        # Given is given: a script asking for 0.1 gets 0.1 whatever the preference says.
        self.assertEqual(option_value("threshold", argument=DEFAULTS["threshold"], preference=0.3),
                         DEFAULTS["threshold"])


if __name__ == "__main__":
    unittest.main(verbosity=1)
