"""Chapter 4's sentence functions (jibcrane_core.book.chapter4), one test per case they name."""

import re

from jibcrane_core.book import chapter4 as c4


def _no_e_notation(text):
    assert not re.search(r"\d\.?\d*e[-+]?\d", text), text


def test_span_phrase_equal_and_spread():
    assert c4.span_phrase([-1.818181, -1.818182], 6) == "equals −1.81818 at every vertex"
    assert c4.span_phrase([1.0, 2.0]) == "lies in [1, 2]"


def test_closed_form_sentence_positive_and_not():
    text = c4.closed_form_sentence(8, 5.5e-5, 5e-5, 2.8e-14, [-1.818] * 8, [1.0] * 8)
    _no_e_notation(text)
    assert "18180" in text and "2.8 × 10⁻¹⁴" in text and "equals 1 at every vertex" in text
    assert "certifies nothing" not in text
    zero = c4.closed_form_sentence(8, 5.5e-5, 0.0, 1e-14, [0.0] * 8, [0.0] * 8)
    assert "certifies nothing" in zero


def test_margins_sentence_at_least_and_below_the_closed_form():
    text = c4.margins_sentence(1.1308e-5, 1.073e-5, 1.16e-7, 1e-12)
    _no_e_notation(text)
    assert "1.1308 × 10⁻⁵ 1/s" in text and "ratio 1.054" in text and "below" not in text
    assert "should at least reach" in c4.margins_sentence(1e-5, 2e-5, 1e-7, 1e-12)


def test_no_certificate_sentence_sigma_zero_and_not():
    assert "as the next section explains" in c4.no_certificate_sentence(0.0, 3)
    text = c4.no_certificate_sentence(5e-5, 3)
    assert "solver failure, not a proof" in text and "5 × 10⁻⁵" in text


def test_sigma_zero_sentence():
    text = c4.sigma_zero_sentence(8, 8, 3, 3, -4.6e-13, 1e-8)
    _no_e_notation(text)
    assert "−4.6 × 10⁻¹³ 1/s" in text and "1 × 10⁻⁸" in text and "3 of its 3 passes" in text


def test_triangle_sentence_cases():
    assert "no certificate is found either" in c4.triangle_sentence(None, None, 1e-5, 8)
    same = c4.triangle_sentence(12, 1.13081e-5, 1.13079e-5, 8)
    assert "the same as at the paper's 8 vertices to four digits" in same
    other = c4.triangle_sentence(12, 1.0e-5, 1.2e-5, 8)
    assert "against 1.2 × 10⁻⁵ 1/s at the paper's 8 vertices" in other
    assert c4.triangle_sentence(12, 1.0e-5, None, 8).endswith("1/s.")
