"""Chapter 7's sentence on the re-synthesis of the cached best plant, one test per case."""

import math

from jibcrane_core.book.plant_recovery import confirmation_sentence


def test_positive_margin_is_certified_and_identical_gain_exact():
    text = confirmation_sentence(2.4e-11, [1.0, 2.0], [1.0, 2.0])
    assert "certified" in text and "not certified" not in text
    assert "2.4 × 10⁻¹¹" in text and "exactly" in text


def test_negative_margin_is_never_called_certified():
    text = confirmation_sentence(-2.4e-11, [1.0, 2.0], [1.0, 2.0001])
    assert "not certified" in text and "−2.4 × 10⁻¹¹" in text
    assert "relative 5 × 10⁻⁵" in text


def test_undefined_margin_and_gain():
    text = confirmation_sentence(math.nan, [math.nan, 1.0], [1.0, 2.0])
    assert "not evaluated" in text and "does not give a finite" in text
