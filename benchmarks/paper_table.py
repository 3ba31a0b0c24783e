"""The paper's Results beside one or more simulated studies, as Markdown tables.

    PYTHONPATH=src python benchmarks/paper_table.py STUDY_DIR [STUDY_DIR ...]

Reads each folder's ``stats.json`` (written by ``myotact study``: group means and SEs are its
Welch entries) and ``run.json``; the paper's values are ``myotact.report.paper``'s.
Prints, for the first folder, the per-metric table of the README (mean ± SE per group, Welch,
Levene) and, for all folders, one row per study with every group mean ± SE, Levene's p of the
score and whether each group difference has the paper's direction; with several folders, a
summary: per metric, how many studies have the paper's direction and the direction of the mean
difference over them, and how many have Levene p < 0.05 on the score; then the targets of
SYSTEM.md §10 ("the paper's table") with their hit rates over the studies and their misses by
how much. A folder may be a ``myotact study`` folder or a ``myotact power`` study
(``studies/N<N>-S<seed>``, whose seed is in its name).
"""
import csv
import json
import math
import sys
from pathlib import Path

from myotact.report.paper import PAPER_GROUP_VALUES

#: the paper's Results (§III): mean, SE per group, as printed
PAPER = {m: (g.mean_standard, g.se_standard, g.mean_tactile, g.se_tactile)
         for m, g in PAPER_GROUP_VALUES.items()}
LABEL = {"score": "score", "time_remaining": "time remaining (s)", "look_away": "look-away",
         "exploration_rate": "exploration rate (1/s)", "fast_slip_rate": "fast slip rate (1/s)"}
DIGITS = {"score": 3, "time_remaining": 2, "look_away": 3, "exploration_rate": 3,
          "fast_slip_rate": 3}


def group_stats(stats: dict, metric: str):
    """(mean, SE) per condition: from the folder's participants.csv when it has one (also where
    Welch's test is not computable), else from stats.json's Welch entry; NaN where missing."""
    table = stats.get("_participants")
    if table is not None:
        out = {}
        for c in ("standard", "tactile"):
            v = [float(r[metric]) for r in table if r["condition"] == c and r[metric] != ""]
            v = [x for x in v if math.isfinite(x)]
            m = sum(v) / len(v) if v else math.nan
            sd = (math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1
                  else math.nan)
            out[c] = (m, sd / math.sqrt(len(v)) if v else math.nan)
        return out
    w = stats["welch"].get(metric, {})
    return {c: (w.get(f"mean_{c}", math.nan), w.get(f"se_{c}", math.nan))
            for c in ("standard", "tactile")}


def fmt(m, se, d):
    return f"{m:.{d}f} ± {se:.{d}f}"


def main(dirs):
    rows = []
    for i, d in enumerate(map(Path, dirs)):
        st = json.loads((d / "stats.json").read_text())
        if (d / "participants.csv").exists():
            with open(d / "participants.csv", newline="") as f:
                st["_participants"] = list(csv.DictReader(f))
        run = json.loads((d / "run.json").read_text()) if (d / "run.json").exists() else {}
        if i == 0:
            print(f"### {d} (seed {run.get('seed', '?')}, {run.get('trials', '?')} trials)\n")
            print("| metric | paper standard | paper tactile | bench standard | bench tactile "
                  "| Welch (bench) | Levene (bench) |")
            print("|---|---|---|---|---|---|---|")
            for m, (ps, pse, pt, pte) in PAPER.items():
                g = group_stats(st, m)
                w, lv = st["welch"].get(m, {}), st["levene"].get(m, {})
                wt = (f"t({w['df']:.2f}) = {w['statistic']:.2f}, p = {w['pvalue']:.3g}"
                      if "statistic" in w else "n/a")
                lt = (f"F({lv['df1']:.0f},{lv['df2']:.0f}) = {lv['statistic']:.2f}, "
                      f"p = {lv['pvalue']:.3g}" if "statistic" in lv else "n/a")
                dd = DIGITS[m]
                print(f"| {LABEL[m]} | {ps} ± {pse} | {pt} ± {pte} | {fmt(*g['standard'], dd)} | "
                      f"{fmt(*g['tactile'], dd)} | {wt} | {lt} |")
            print()
        row = {"seed": run.get("seed", d.name)}
        same = 0
        row["missed"] = []
        for m, (ps, _, pt, _) in PAPER.items():
            g = group_stats(st, m)
            row[m] = (g["standard"], g["tactile"])
            ok = (g["tactile"][0] - g["standard"][0]) * (float(pt) - float(ps)) > 0
            same += ok
            if not ok:
                row["missed"].append(LABEL[m])
        row["levene_p"] = st["levene"]["score"].get("pvalue", math.nan)
        row["manova_p"] = st.get("manova", {}).get("hotelling_lawley", {}).get("pvalue", math.nan)
        row["np_manova_p"] = st.get("np_manova", {}).get("anova_type", {}).get("pvalue_df2_inf",
                                                                                math.nan)
        row["same_direction"] = same
        rows.append(row)
    head = " | ".join(f"{LABEL[m]} std | tac" for m in PAPER)
    print(f"| seed | {head} | Levene p (score) | MANOVA p | np-MANOVA p | directions as the "
          "paper (missed) |")
    print("|---" * (2 + 2 * len(PAPER) + 3) + "|")
    print("| paper | " + " | ".join(f"{ps}±{pse} | {pt}±{pte}" for ps, pse, pt, pte in
                                     PAPER.values()) + " | < 0.05 | < 0.05 | < 0.05 | 5 / 5 |")
    for r in rows:
        cells = []
        for m in PAPER:
            (ms, ss), (mt, st_) = r[m]
            d = DIGITS[m]
            cells.append(f"{ms:.{d}f}±{ss:.{d}f} | {mt:.{d}f}±{st_:.{d}f}")
        missed = f" ({', '.join(r['missed'])})" if r["missed"] else ""
        print(f"| {r['seed']} | " + " | ".join(cells) +
              f" | {r['levene_p']:.4f} | {r['manova_p']:.3g} | {r['np_manova_p']:.3g} | "
              f"{r['same_direction']} / 5{missed} |")
    if len(rows) > 1:
        summary(rows)


def summary(rows):
    """Over the studies: per metric, in how many the difference has the paper's direction,
    and the direction of the mean difference over them; Levene p < 0.05 count."""
    n = len(rows)
    print(f"\nOver the {n} studies (difference = tactile − standard):\n")
    print("| metric | paper difference | studies with the paper's direction | mean difference "
          "over the studies | its direction |")
    print("|---|---|---|---|---|")
    for m, (ps, _, pt, _) in PAPER.items():
        diffs = [r[m][1][0] - r[m][0][0] for r in rows]
        want = float(pt) - float(ps)
        same = sum(d * want > 0 for d in diffs)
        mean = sum(diffs) / n
        d = DIGITS[m]
        print(f"| {LABEL[m]} | {want:+.{d}f} | {same} / {n} | {mean:+.{d}f} | "
              f"{'as the paper' if mean * want > 0 else 'opposite'} |")
    sig = sum(r["levene_p"] < 0.05 for r in rows)
    print(f"\nLevene p < 0.05 on the score in {sig} of {n} studies.")
    targets(rows)


def _within(value, paper, factor):
    return paper / factor <= value <= paper * factor


def targets(rows):
    """SYSTEM.md §10, "the paper's table": each target, its hit rate over the studies, and the
    pooled figure (mean over the studies of the group means)."""
    n = len(rows)
    cond = ("standard", "tactile")
    pooled = {m: [sum(r[m][i][0] for r in rows) / n for i in (0, 1)] for m in PAPER}
    print(f"\nTargets of SYSTEM.md §10 over the {n} studies:\n")
    print("| target | hits | result |")
    print("|---|---|---|")

    def line(name, hits, need, detail):
        ok = hits / n >= need if need is not None else None
        mark = "" if ok is None else (" ✔" if ok else " ✘")
        print(f"| {name} | {hits} / {n} ({100 * hits / n:.0f} %) | {detail}{mark} |")

    for m, need in (("score", 0.8), ("time_remaining", 0.6)):
        hits = sum(r[m][1][0] > r[m][0][0] for r in rows)
        line(f"{LABEL[m]} higher in tactile, per study (≥ {100 * need:.0f} %)", hits, need,
             f"pooled difference {pooled[m][1] - pooled[m][0]:+.3f}")
    hits = sum(r["levene_p"] < 0.05 for r in rows)
    line("Levene p < 0.05 on the score (≥ 80 %)", hits, 0.8,
         "median p " + f"{sorted(r['levene_p'] for r in rows)[n // 2]:.3g}")
    for key, name in (("manova_p", "MANOVA (Hotelling–Lawley) p < 0.05"),
                      ("np_manova_p", "np-MANOVA (ANOVA-type) p < 0.05")):
        ps = [r[key] for r in rows if math.isfinite(r[key])]
        hits = sum(p < 0.05 for p in ps)
        line(name + " (the paper: p < 0.05)", hits, None,
             f"median p {sorted(ps)[len(ps) // 2]:.3g}" if ps else "not computed")
    for m in ("exploration_rate", "fast_slip_rate"):
        for i, c in enumerate(cond):
            want = float(PAPER[m][2 * i])
            vals = [r[m][i][0] for r in rows]
            hits = sum(_within(v, want, 2.0) for v in vals)
            line(f"{LABEL[m]}, {c}, within × 2 of {want} (pooled)", hits, None,
                 f"pooled {pooled[m][i]:.3f} = {pooled[m][i] / want:.2f} × the paper"
                 + (" ✔" if _within(pooled[m][i], want, 2.0) else " ✘"))
    for m in ("score", "time_remaining"):
        for i, c in enumerate(cond):
            want, se = float(PAPER[m][2 * i]), float(PAPER[m][2 * i + 1])
            vals = [r[m][i][0] for r in rows]
            hits = sum(abs(v - want) <= 2 * se for v in vals)
            p = pooled[m][i]
            line(f"{LABEL[m]}, {c}, within {want} ± 2 × {se} (pooled)", hits, None,
                 f"pooled {p:.3f}, {(p - want) / se:+.1f} SE from the paper"
                 + (" ✔" if abs(p - want) <= 2 * se else " ✘"))
    same = sum((pooled[m][1] - pooled[m][0]) * (float(PAPER[m][2]) - float(PAPER[m][0])) > 0
               for m in PAPER)
    print(f"\nPooled over the studies, {same} of {len(PAPER)} group differences have the "
          "paper's direction.")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
