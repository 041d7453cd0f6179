"""Sections of ``make demo`` checked on their own: the paper's Section 2 figures (fuzzy numbers,
intersection, union, hypographs) and the captions of the angle contractors alone (Figs. 15, 19)."""

import numpy as np
import pytest

from fuzzloc import demo, demo_fuzzy
from fuzzloc.scenario_read import load_scenario


def test_the_section_2_figures_are_written_from_checked_curves(tmp_path):
    s = demo_fuzzy.section2(tmp_path)
    for name in s["files"]:
        assert (tmp_path / name).stat().st_size > 0, name
    assert (tmp_path / s["image"]).exists()
    lines = s["text"].splitlines()
    assert len(lines) == 4 and lines[0].startswith("intersection of tfn(1, 3, 6) and tfn(2.5, 5, 7): height 0.636")
    # the two triangles cross where (6 - x) / 3 = (x - 2.5) / 2.5: x = 45 / 11, height 7 / 11
    assert f"height {7 / 11:.3f}" in lines[0]


def test_a_curve_that_is_not_its_equation_fails_the_section(tmp_path, monkeypatch):
    monkeypatch.setattr(demo_fuzzy, "_gfn_eq9", lambda x, a, s1, s2: np.exp(-((x - a) ** 2) / (2 * s1 ** 2)))
    with pytest.raises(AssertionError, match="not its equation"):
        demo_fuzzy.section2(tmp_path)


def test_the_captions_say_whether_the_angle_contractor_alone_narrowed_anything():
    """C_az alone narrows Example 4's azimuths; C_br alone narrows none of Example 5's bearings (each
    term of its sum of six would get the width of the other five): the caption of Fig. 19 says so."""
    ex4 = demo._alone_caption(load_scenario(demo.find_data("paper-example-4.json")), "az", "azimuth")
    ex5 = demo._alone_caption(load_scenario(demo.find_data("paper-example-5.json")), "br", "bearing")
    assert ex4.startswith("The azimuths contracted by C_az alone (narrowed by up to 0.1")
    assert ex5.startswith("C_br alone narrows none of these bearings")
