"""Chapter 3's choice of the gain with a common P of eq. (15), and its sentence per outcome."""

import pytest

from jibcrane_core.book import chapter3 as c3
from jibcrane_core.mathematics.model import CraneParameters, UncertaintyBox
from jibcrane_core.mathematics.printed import PAPER_Q_DIAG

BOX = UncertaintyBox((0.1, 0.7), (-0.2609, 0.2609), (-2.0218, 2.0218))


def _choice(plant, gain="paper"):
    return c3.gain_with_common_P(gain, plant, BOX, PAPER_Q_DIAG, 1.0, "paper", (0.1, 0.7))


def test_default_plant_keeps_the_papers_gain_and_says_nothing():
    choice = _choice(CraneParameters(2.5, 1.0, 25.0))
    assert choice.status == "requested" and choice.used == "paper" and not choice.failures
    assert choice.P_res.p_margin > 0.999
    assert c3.gain_sentence(choice, "paper") == ""


def test_other_plant_without_common_P_falls_back_and_names_gain():
    # issue 32: m_j 5, m_p 2, k_t 40 -- eq. (15) has no certified common P for eq. (32)'s K
    choice = _choice(CraneParameters(5.0, 2.0, 40.0))
    assert choice.status == "fallback" and choice.used == "synthesized"
    assert choice.failures["paper"].startswith("no common P")
    text = c3.gain_sentence(choice, "paper")
    assert "parameter `gain`" in text and "carries on with the gain of Theorem 1" in text
    assert "not a proof that none exists" in text
    assert choice.as_dict()["status"] == "fallback"


def test_no_gain_with_a_P_is_said_so():
    choice = c3.GainWithP("paper", None, None, None, "no gain", None,
                          {"paper": "no common P of eq. (15) (infeasible): ...",
                           "synthesized": "not certified (infeasible): ..."})
    text = c3.gain_sentence(choice, "augmented")
    assert choice.status == "none"
    assert "No gain tried (eq. (32) and Theorem 1) has a certified common $P$" in text


def test_a_given_gain_that_does_not_stabilise_is_refused_naming_gain():
    with pytest.raises(ValueError, match="gain"):
        _choice(CraneParameters(2.5, 1.0, 25.0), gain=[0.0, 0.0, 0.0, 0.0, 0.0])
