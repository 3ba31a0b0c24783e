"""Power analysis by simulating many studies on Dask (SYSTEM.md §11).

    from myotact.pipelines.power import run_power
    table = run_power("myotact-power", participants=(8, 16), studies=50, trials=20, seed=0)

Study j (0 … K−1) at N participants is the study of seed S+j, exactly as ``myotact study
--participants N --trials T --seed S+j --conditions A,B`` would run it: the same cohort, the
same sessions (one Dask task each, all studies' sessions in one pool of tasks), the same
``finish_study`` (``trials.csv``, ``participants.csv``, ``stats.json``; no report) in
``studies/N<N>-S<seed>/``. A study's sessions are deleted once its ``stats.json`` is written
(``keep_sessions`` keeps them). Resume: finished studies (``stats.json`` there) are read back,
the others resume from the sessions already in their folder.

Outputs: ``studies.csv`` (one row per study: the p-values of §11), ``power.csv`` (per N and
test: studies, hits at p < 0.05, power and its Wilson 95 % interval from
``statsmodels.stats.proportion.proportion_confint``), ``power.png``, and ``sweep.json`` (the
settings, checked when resuming).
"""
from __future__ import annotations

import json
import math
import shutil
import time
from pathlib import Path
from typing import Any, Sequence

from myotact.config import Config
from myotact.pipelines.finish import finish_study
from myotact.study.progress import SessionProgress
from myotact.study.recording import SessionReader
from myotact.study.runner import (StudyError, check_run_args, default_workers, session_client,
                                  folder_lock, make_folder, parse_conditions, plan_study,
                                  run_jobs, terminate_raises)

__all__ = ["run_power", "TESTS", "STUDIES_COLUMNS", "POWER_COLUMNS", "study_pvalues",
           "power_table", "parse_participants", "ALPHA"]

#: test name → how its p-value is read from stats.json (SYSTEM.md §11)
TESTS = {
    "levene_score": ("levene", "score", "pvalue"),
    "manova": ("manova", "hotelling_lawley", "pvalue"),
    "welch_score": ("welch", "score", "pvalue"),
    "np_manova": ("np_manova", "anova_type", "pvalue_df2_inf"),
}
STUDIES_COLUMNS = ("participants", "seed", "levene_score_p", "manova_p", "welch_score_p",
                   "np_manova_p")
POWER_COLUMNS = ("participants", "test", "studies", "hits", "power", "ci_low", "ci_high")
#: a hit is p < ALPHA
ALPHA = 0.05


def parse_participants(text: str | Sequence[int]) -> tuple[int, ...]:
    """``"8,12,16"`` → (8, 12, 16): distinct even counts ≥ 4 (two groups of ≥ 2)."""
    try:
        ns = tuple(int(s) for s in (text.split(",") if isinstance(text, str) else text))
    except ValueError:
        raise StudyError(f"--participants {text}: expected comma-separated integers, "
                         "e.g. 8,12,16") from None
    bad = [n for n in ns if n < 4 or n % 2]
    if not ns or bad or len(set(ns)) != len(ns):
        raise StudyError(f"--participants {text}: expected distinct even counts ≥ 4 "
                         "(two balanced groups of at least 2)")
    return tuple(sorted(ns))


def study_pvalues(stats: dict | None) -> dict[str, float]:
    """The four p-values of §11 from a stats.json (NaN where absent or not computable)."""
    out = {}
    for test, (a, b, c) in TESTS.items():
        try:
            v = stats[a][b][c]
            out[test] = float(v) if v is not None else math.nan
        except (KeyError, TypeError, ValueError):
            out[test] = math.nan
    return out


def power_table(studies: "Any") -> "Any":
    """power.csv's rows from studies.csv's (a DataFrame): a hit is p < 0.05; a p-value that is
    missing (not computable) counts as a study without a hit."""
    import pandas as pd
    from statsmodels.stats.proportion import proportion_confint

    rows = []
    for n, g in studies.groupby("participants", sort=True):
        for test in TESTS:
            p = g[f"{test}_p"].to_numpy(dtype=float)
            k, hits = len(p), int((p < ALPHA).sum())        # NaN < 0.05 is False
            lo, hi = proportion_confint(hits, k, alpha=0.05, method="wilson")
            rows.append({"participants": int(n), "test": test, "studies": k, "hits": hits,
                         "power": hits / k, "ci_low": float(lo), "ci_high": float(hi)})
    return pd.DataFrame(rows, columns=list(POWER_COLUMNS))


def _plot(power: "Any", path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    for i, (test, g) in enumerate(power.groupby("test", sort=False)):
        x = g.participants.to_numpy() + (i - 1.5) * 0.15
        y = g.power.to_numpy()
        ax.errorbar(x, y, yerr=[y - g.ci_low.to_numpy(), g.ci_high.to_numpy() - y],
                    marker="o", capsize=3, label=test)
    ax.axhline(0.8, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("participants (both groups)")
    ax.set_ylabel("power (p < 0.05), Wilson 95 % CI")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xticks(sorted(power.participants.unique()))
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    tmp = path.with_name(path.name + ".part.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)


def _write_csv(df: "Any", path: Path) -> None:
    tmp = path.with_name(path.name + ".part")
    df.to_csv(tmp, index=False, na_rep="", float_format="%.10g")
    tmp.replace(path)


def _check_sweep(out: Path, settings: dict) -> None:
    path = out / "sweep.json"
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise StudyError(f"{path}: not readable JSON ({exc}); choose another --out") from None
        for k, v in settings.items():
            if old.get(k) != v:
                what = ("another configuration" if k == "config" else
                        f"{k} = {old.get(k)!r} (now {v!r})")
                raise StudyError(f"{path}: this folder holds a sweep with {what}; resume with "
                                 "the same settings or choose another --out")
    tmp = path.with_name("sweep.json.part")
    tmp.write_text(json.dumps(settings, indent=2) + "\n")
    tmp.replace(path)


def run_power(out_dir: str | Path = "myotact-power", *,
              participants: str | Sequence[int] = (8, 12, 16, 24, 32), trials: int = 20,
              studies: int = 100, seed: int = 0,
              conditions: str | Sequence[str] = ("standard", "tactile"),
              workers: int | None = 0, scheduler: str | None = None,
              config: Config | None = None, progress: bool = True, console: Any = None,
              keep_sessions: bool = False, permutations: int = 10000,
              interval_s: float = 30.0) -> "Any":
    """Run (or resume) the sweep in ``out_dir``; returns power.csv as a DataFrame."""
    import pandas as pd

    cfg = config if config is not None else Config.default()
    ns = parse_participants(participants)
    conds = parse_conditions(conditions)
    if len(conds) != 2 or "standard" not in conds:
        raise StudyError(f"--conditions {','.join(conds)}: power compares two groups, "
                         "standard and another condition; give two names, one of them "
                         "standard")
    if studies < 1:
        raise StudyError(f"--studies {studies}: expected at least 1")
    check_run_args(trials=trials, seed=seed, workers=workers, scheduler=scheduler,
                   studies=studies)
    out = Path(out_dir)
    make_folder(out, "studies")
    with folder_lock(out):                  # the folder's lock, for the whole sweep
        _check_sweep(out, {"trials": int(trials), "conditions": list(conds),
                           "permutations": int(permutations),
                           "config": cfg.to_toml(comments=False)})

        dirs = {(n, seed + j): out / "studies" / f"N{n}-S{seed + j}"
                for n in ns for j in range(studies)}
        finished: dict[tuple[int, int], Path] = {}
        plans = {}
        for key, d in dirs.items():
            if (d / "stats.json").exists() or (d / "participants.csv").exists() and \
                    not (d / "sessions").exists():
                finished[key] = d
                continue
            plans[key] = plan_study(d, participants=key[0], trials=trials, seed=key[1],
                                    conditions=conds, config=cfg, study=d.name)
        for key, d in finished.items():
            if not keep_sessions:
                shutil.rmtree(d / "sessions", ignore_errors=True)

        total = sum(n for n, _ in dirs)
        done = sum(n for n, _ in finished) + sum(len(p.done) for p in plans.values())
        known = [float(SessionReader(p).meta.get("simulated_s", 0.0))
                 for plan in plans.values() for p in plan.done]
        left = {key: len(p.jobs) for key, p in plans.items()}
        wall: dict[tuple[int, int], float] = {key: 0.0 for key in plans}
        by_label = {p.out.name: key for key, p in plans.items()}
        n_workers = default_workers() if not workers else int(workers)
        versions: dict[str, str] | None = None

        def finish(key) -> None:
            plan = plans[key]
            finish_study(plan.out, seed=plan.seed, workers=n_workers, wall_s=wall[key],
                         config=cfg, permutations=permutations, report=False,
                         versions=versions, conditions=conds)
            if not keep_sessions:
                shutil.rmtree(plan.sessions, ignore_errors=True)
            finished[key] = plan.out

        def on_result(res: dict) -> None:
            nonlocal versions
            versions = versions or res["versions"]
            key = by_label[res["study"]]
            wall[key] += float(res["wall_s"])
            left[key] -= 1
            if left[key] == 0:
                finish(key)

        jobs = [job for p in plans.values() for job in p.jobs]
        for key in [k for k, n in left.items() if n == 0]:
            finish(key)                      # all sessions were there: only the finishing was left
        if jobs:
            with terminate_raises(), SessionProgress(
                    total=total, done=done, trials=trials, workers=n_workers, config=cfg,
                    console=console, enabled=progress, interval_s=interval_s,
                    known_session_s=known) as bar:
                def result(res: dict) -> None:
                    on_result(res)
                    bar.on_result(res)

                with session_client(workers, scheduler) as client:
                    if scheduler:
                        bar.workers = max(1, len(client.scheduler_info().get("workers", {})))
                    run_jobs(jobs, client, on_event=bar.on_event, on_result=result, tick=bar.tick)

        rows = []
        for (n, s), d in sorted(dirs.items()):
            try:
                stats = json.loads((d / "stats.json").read_text())
            except (OSError, ValueError):
                stats = None                 # analyse failed for this study: p-values missing
            p = study_pvalues(stats)
            rows.append({"participants": n, "seed": s, **{f"{t}_p": p[t] for t in TESTS}})
        table = pd.DataFrame(rows, columns=list(STUDIES_COLUMNS))
        _write_csv(table, out / "studies.csv")
        power = power_table(table)
        _write_csv(power, out / "power.csv")
        _plot(power, out / "power.png", f"{studies} simulated studies per N, {trials} trials, "
              f"{' vs '.join(conds)}, seeds {seed}…{seed + studies - 1}")
        return power
