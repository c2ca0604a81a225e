"""Chapter 2's sentence functions (jibcrane_core.book.chapter2), one test per case they name."""

import math

import numpy as np

from jibcrane_core.book import chapter2 as c2

INF = math.inf
K_OURS = [0.158, -0.2012, 0.1673, 0.1576, -0.0327]
K_PAPER = [0.1127, 0.2957, 0.1228, 0.1327, -0.0236]


def test_gain_list_uses_significant_digits():
    assert c2.gain_list(K_OURS) == [0.16, -0.2, 0.17, 0.16, -0.033]
    small = c2.gain_list(np.array(K_OURS) / 250)  # k_t x 250: no entry prints as 0.0
    assert all(v != 0.0 for v in small) and small[0] == 0.00063


def test_vertex_sentence_all_stable_all_dearer():
    text = c2.vertex_sentence([True] * 8, [2.0] * 8, [1.0] * 8, 23970.3)
    assert "stable at all 8 vertices and costs more than ours at every one of them" in text
    assert "our bound is 23970." in text


def test_vertex_sentence_all_unstable_compares_no_infinite_cost():
    # chapter 2 with m_j 50, m_p 20: the paper's K is unstable everywhere, every cost infinite
    text = c2.vertex_sentence([False] * 8, [INF] * 8, [1.0] * 8, 5e4)
    assert "stable at none of the 8 vertices" in text and "unbounded" in text
    assert "not compared" in text and "costs more" not in text


def test_vertex_sentence_some_stable_and_equal_costs():
    text = c2.vertex_sentence([True, True, False, False], [2.0, 1.00001, INF, INF],
                              [1.0, 1.0, 1.0, 1.0], 10.0)
    assert "2 of 4 vertices" in text
    assert "costs more than ours at 1 of the 2 vertices where both costs are finite" in text
    cheaper = c2.vertex_sentence([True] * 2, [1.0, 1.0], [1.0, 2.0], 10.0)
    assert "costs no more than ours at any of the 2 vertices" in cheaper


def test_paper_gain_summary_cases():
    text = c2.paper_gain_summary([True] * 8, True, [2.0] * 8, [1.0] * 8, K_PAPER, K_OURS)
    assert "all 8 vertices and on the whole grid" in text
    assert "K_γ = 0.296 against our −0.201" in text
    none = c2.paper_gain_summary([False] * 8, False, [INF] * 8, [1.0] * 8, K_PAPER, K_PAPER)
    assert "none of the 8 vertices" in none and "no cost is compared" in none
    assert "flat landscape" not in none
    partial = c2.paper_gain_summary([True] * 8, False, [2.0] * 8, [1.0] * 8, K_OURS, K_OURS)
    assert "but not on the whole grid" in partial


def test_invariance_sentence_within_and_beyond_tolerance():
    rows = {"a": (1e-8, 1e-4, 1e-9, 1e-6), "b": (1e-8, 1e-4, 1e-10, 1e-6)}
    assert "to the solver's tolerance" in c2.invariance_sentence(rows)
    rows["a"] = (1.2e-4, 1e-4, 1e-9, 1e-6)
    text = c2.invariance_sentence(rows)
    assert "1 of 2 transformations agree" in text
    assert "a moves $K$ by a relative 1.2 × 10⁻⁴ (tolerance 1 × 10⁻⁴)" in text
    assert "not a failure of the invariance" in text
    rows["b"] = (1e-8, 1e-4, 3e-6, 1e-6)
    assert "the bound by a relative 3 × 10⁻⁶" in c2.invariance_sentence(rows)
