"""Every field of stats.json against R (tests/r/expected/*.json, made by tests/r/reference.R).

The JSON files were produced by R (car, MASS, stats, a base-R transcription of np_manova.md)
on the fixtures of tests/r/fixtures/; R is not needed to run these tests.
"""
import json
import math

import pytest

from myotact.stats import analyse, read_participants

from pathlib import Path

R_DIR = Path(__file__).resolve().parents[1] / "r"
FIXTURES, EXPECTED = R_DIR / "fixtures", R_DIR / "expected"

RTOL = 1e-6
ABS_FLOOR = 1e-13
CASES = sorted(p.stem for p in EXPECTED.glob("*.json"))


def compare(ours, ref, path, counter):
    if isinstance(ref, dict):
        assert isinstance(ours, dict), f"{path}: expected an object, got {ours!r}"
        if "not_computable" in ref or "not_computable" in ours:
            assert "not_computable" in ref and "not_computable" in ours, (
                f"{path}: R says {ref}, myotact says {ours}")
            assert ours["n"] == ref["n"], f"{path}.n"
            counter.append(path)
            return
        assert set(ours) == set(ref), f"{path}: keys {sorted(ours)} != R's {sorted(ref)}"
        for key in ref:
            compare(ours[key], ref[key], f"{path}.{key}", counter)
    elif isinstance(ref, list):
        assert isinstance(ours, list) and len(ours) == len(ref), f"{path}: {ours} != {ref}"
        for i, (a, b) in enumerate(zip(ours, ref)):
            compare(a, b, f"{path}[{i}]", counter)
    elif isinstance(ref, bool) or isinstance(ref, str):
        assert ours == ref, f"{path}: {ours!r} != R's {ref!r}"
        counter.append(path)
    else:
        assert isinstance(ours, (int, float)) and not isinstance(ours, bool), f"{path}: {ours!r}"
        assert math.isfinite(ours), f"{path}: {ours!r}"
        # ABS_FLOOR: a value that is 0 in exact arithmetic (e.g. the mean of -1, 0, 1) comes
        # out as rounding residue ~1e-17 with different signs in R and numpy
        assert abs(ours - ref) <= RTOL * max(abs(ours), abs(ref)) + ABS_FLOOR, (
            f"{path}: myotact {ours!r} vs R {ref!r} (rel {abs(ours - ref) / max(abs(ref), 1e-300):.2e})")
        counter.append(path)


def _run(name, **kw):
    ref = json.loads((EXPECTED / f"{name}.json").read_text())
    survey = FIXTURES / f"survey_{name}.csv"
    reps = ref["np_manova"].get("permutation", {}).get("reps", 2000)
    ours = analyse(read_participants(FIXTURES / f"{name}.csv"), permutations=reps, seed=0,
                   survey=survey if survey.exists() else None, **kw)
    return ours, ref


@pytest.mark.parametrize("name", CASES)
def test_every_field_matches_r(name):
    ours, ref = _run(name)
    ref_main = {k: v for k, v in ref.items() if k not in ("levene_mean", "meta")}
    fields = []
    compare(ours.to_dict(), ref_main, name, fields)
    assert len(fields) > 50, f"only {len(fields)} fields compared"


@pytest.mark.parametrize("name", CASES)
def test_levene_mean_centre_matches_r(name):
    ours, ref = _run(name, levene_center="mean")
    fields = []
    compare({k: v.to_dict() for k, v in ours.levene.items()}, ref["levene_mean"], name, fields)
    assert len(fields) >= 5


def test_fixture_set_covers_the_issue():
    # ties, missing values, unequal groups, the shared example (+ large N, not computable)
    assert {"ties", "missing", "unequal", "example_study", "large", "sparse", "wide"} <= set(CASES)
    for name in CASES:
        meta = json.loads((EXPECTED / f"{name}.json").read_text())["meta"]
        assert meta["R_version"].startswith("R version") and {"car", "MASS"} <= set(meta["packages"])


def test_fixtures_exercise_both_wilcoxon_paths():
    from myotact.stats import wilcoxon
    exact = {}
    for name in ("unequal", "large", "ties", "wide"):
        df = read_participants(FIXTURES / f"{name}.csv")
        s = df.loc[df.condition == "standard", "score"]
        t = df.loc[df.condition == "tactile", "score"]
        exact[name] = wilcoxon(s, t).exact
    # wide: N = 60 >= 50 but both groups < 50 -> exact, as R (not SYSTEM.md's "N < 50")
    assert exact == {"unequal": True, "large": False, "ties": False, "wide": True}


def test_permutation_files_are_what_the_generator_makes():
    """R counted over tests/r/fixtures/*.perm.txt: they must be myotact's replicates."""
    import numpy as np

    from myotact.stats import NP_MANOVA_DVS, permutation_labels

    for name in CASES:
        lines = (FIXTURES / f"{name}.perm.txt").read_text().split()
        df = read_participants(FIXTURES / f"{name}.csv").dropna(subset=list(NP_MANOVA_DVS))
        codes = (df["condition"] == "tactile").to_numpy().astype(int)
        ours = np.concatenate(list(permutation_labels(codes, len(lines), 0)))
        stored = np.array([[int(c) for c in line] for line in lines])
        np.testing.assert_array_equal(ours, stored)
