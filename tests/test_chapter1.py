"""Chapter 1's sentence functions (jibcrane_core.book.chapter1), one test per case they name."""

from jibcrane_core.book import chapter1 as c1

LD = [-0.26, -0.26, 0.26, 0.26]


def test_linearisation_sentence_has_no_e_notation():
    assert "3.2 × 10⁻⁹" in c1.linearisation_sentence(208, 3.2e-9)


def test_row3_sentence_cases():
    text = c1.row3_sentence(2.1e-13, 18.78, 1)
    assert "2.1 × 10⁻¹³ 1/s" in text and "misses them by up to 18.8 1/s" in text
    assert "1 poles at the origin" in text
    assert c1.row3_sentence(1e-13, 1e-13, 0).endswith("so, at this point, does the printed one.")


def test_swing_sentence_exactly_the_hoisting_vertices():
    text = c1.swing_sentence([0.1, 0.2, -0.1, -0.2], [3.0] * 4, LD, [1, 2, 3, 4])
    assert "exactly the 2 vertices with $\\dot l<0$ (vertices 1 and 2)" in text


def test_swing_sentence_some_other_vertices():
    text = c1.swing_sentence([0.1, -0.2, -0.1, -0.2], [3.0] * 4, LD, [1, 2, 3, 4])
    assert "unstable at 1 of 4 vertices" in text


def test_swing_sentence_no_rope_speed_is_undamped_not_unstable():
    # ld_bounds [0, 0]: the eigenvalues of an undamped pendulum carry rounding only
    text = c1.swing_sentence([1e-15, -1e-15], [3.0, 3.0], [0.0, 0.0], [1, 2])
    assert "stable or undamped at all 2 vertices" in text and "no rope speed" in text
    assert "exactly the 0" not in text


def test_swing_sentence_lowering_only():
    text = c1.swing_sentence([-0.1, -0.2], [3.0, 3.0], [0.2, 0.2], [1, 2])
    assert "stable at all 2 vertices: no vertex of this box hoists" in text
