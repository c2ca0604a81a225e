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


def _summary(js=1.2e-8, sv=(3.0, 0.1, 1e-6)):
    import numpy as np
    sv = np.array(sv, dtype=float)
    return {"max_rel_diff": js, "singular_values": sv,
            "sv13": float(sv[0] / sv[2]) if sv[2] > 0 else math.inf,
            "sv12": float(sv[0] / sv[1])}


def test_identifiability_paragraph_default_case():
    from jibcrane_core.book.plant_recovery import identifiability_paragraph
    text = identifiability_paragraph({"default": _summary(), "best": _summary()}, 2.5, 0.18,
                                     "0.5 and 2")
    assert "change by at most 1.2 × 10⁻⁸" in text and "3 × 10⁶ times below" in text
    assert "2.5 kg" in text and "barely depends on the load" in text


def test_identifiability_paragraph_failed_checks_and_zero_singular_value():
    from jibcrane_core.book.plant_recovery import identifiability_paragraph
    nan = _summary(math.nan, (math.nan,) * 3)
    text = identifiability_paragraph({"default": _summary(sv=(3.0, 1.0, 0.0)), "best": nan},
                                     2.5, 0.18, "0.5 and 2")
    assert "nan" not in text.lower().split() and "infinitely far below" in text
    assert "could not be compared" in text and "could not be computed there" in text
    strong = identifiability_paragraph({"default": nan, "best": _summary(sv=(3.0, 1.0, 1e-6))},
                                       2.5, 0.18, "0.5 and 2")
    assert "not measured here" in strong and "still depends on the load" in strong
