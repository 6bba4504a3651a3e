"""The ellipsoid study's conclusions checked one by one (sandbox.studies.ellipsoid.CHECK_PARTS):
the third that gives way last, each part confirmed on its own over the three reruns
(sandbox.studies.confirm with ``parts``), and the page's words for them."""

from __future__ import annotations

import pandas as pd

from sandbox.studies import ASPECTS, confirm
from sandbox.studies import ellipsoid as study
from sandbox.studies.pages import ellipsoid as words

DEFECTS, LAST, FIRST = study.CHECK_PARTS


def test_the_last_third_to_give_way():
    edges = {"low K": (0.3, 0.6), "middle K": (0.6, 0.9), "high K": (0.9, 1.3)}
    assert study.last_to_give_way(edges) == "high K"
    assert study.last_to_give_way({**edges, "middle K": (0.9, 1.3)}) == "middle K and high K"
    assert study.last_to_give_way({**edges, "low K": None}) == "low K"  # never leaves: last
    assert study.last_to_give_way(dict.fromkeys(study.REGIONS)) == "low K and middle K and high K"
    assert study.last_to_give_way({}) == "none"


def _check(aspect: str, parts: tuple, step: str = "dt 20") -> pd.DataFrame:
    """A check table of one seed, rerun changing ``aspect``, with the verdicts ``parts``."""
    row = {"seed": 0, **dict(zip(study.CHECK_PARTS, parts, strict=True))}
    row[study.CHECK_VERDICT] = all(p is not False for p in parts)
    row |= {a: a == aspect for a in ASPECTS}
    row |= {"time step": "dt 20", "time step rerun": step}
    return pd.DataFrame([row])


def test_each_conclusion_is_confirmed_on_its_own():
    """The finer grid changes the first give-way (its Σe), the other two reruns keep
    everything: the defects' verdict and the last third are confirmed, the first
    give-way and the whole are not; a part a rerun does not reach is not confirmed."""
    checks = [
        _check("finer grid", (True, True, False)),
        _check("longer", (True, True, True)),
        _check("tighter time step", (True, True, True), step="dt 10"),
    ]
    table = confirm(checks, study.CHECK_KEYS, study.CHECK_VERDICT, parts=study.CHECK_PARTS)
    row = table.iloc[0]
    assert not row["confirmed"]
    assert row[f"confirmed: {DEFECTS}"] and row[f"confirmed: {LAST}"]
    assert not row[f"confirmed: {FIRST}"]
    checks[1] = _check("longer", (True, None, True))  # the longer rerun stopped early
    table = confirm(checks, study.CHECK_KEYS, study.CHECK_VERDICT, parts=study.CHECK_PARTS)
    assert not table.iloc[0][f"confirmed: {LAST}"]
    assert table.iloc[0][f"confirmed: {DEFECTS}"]
    lines = words.confirmation_findings(table)
    assert (
        "Confirmed (kept on a finer grid, for longer and at a tighter time step): 0 of 1." in lines
    )
    assert f"Confirmed, {words.PART_WORDS[DEFECTS]}: 1 of 1 seeds (seed 0)." in lines
    assert f"Confirmed, {words.PART_WORDS[LAST]}: 0 of 1 seeds." in lines
    assert f"Confirmed, {words.PART_WORDS[FIRST]}: 0 of 1 seeds." in lines


def test_a_rerun_in_words_names_what_it_kept():
    row = {
        "seed": 0, "shape": "576x288", "shape_rerun": "720x360",
        "n_disclinations": 152, "n_disclinations_rerun": 150,
        "mean_K_quantile": 0.579, "mean_K_quantile_rerun": 0.549,
        "p_high_K": 0.16, "p_high_K_rerun": 0.28,
        "first to give way": "low K and middle K", "first to give way_rerun": "low K",
        "sigma_e first non-hexagonal": 0.6, "sigma_e first non-hexagonal_rerun": 0.9,
        "last to give way": "high K", "last to give way_rerun": "high K",
        "sigma_e last non-hexagonal": 1.3, "sigma_e last non-hexagonal_rerun": 1.3,
        "sigma_e reached_rerun": 1.3, "give-way compared": True,
        DEFECTS: True, LAST: True, FIRST: False, study.CHECK_VERDICT: False,
        "finer grid": True, "longer": False, "tighter time step": False,
        "time step": "dt 20", "time step rerun": "dt 20",
    }  # fmt: skip
    (text,) = words.check_findings(pd.DataFrame([row]))
    assert "0 of 1 seeds keep the conclusions" in text
    assert "first to give way low K and middle K → low K at Σe 0.6 → 0.9" in text
    assert "last to give way high K → high K at Σe 1.3 → 1.3" in text
    kept = f"kept: {words.PART_WORDS[DEFECTS]}, {words.PART_WORDS[LAST]}"
    assert f"{kept}; changed: {words.PART_WORDS[FIRST]}" in text
    row[LAST] = None
    (text,) = words.check_findings(pd.DataFrame([row]))
    assert f"not reached: {words.PART_WORDS[LAST]}" in text
