"""Convert R's results for example_study.csv (shared/reference/example_study.R.json, computed
with R 4.2.2, car 3.1.1, MASS 7.3.58.2) into the stats.json layout of SYSTEM.md §9.

Run once: python make_example_stats.py /path/to/example_study.R.json > example_stats.json
The report tests use the output as a stats.json with real, R-computed numbers.
"""
import json
import sys

METRICS = ["score", "time_remaining", "look_away", "exploration_rate", "fast_slip_rate"]


def convert(r: dict) -> dict:
    out = {"n_participants": r["n_participants"],
           "source": "R results of shared/reference/example_study.R.json, §9 layout"}
    out["levene"] = {m: {"n": r["levene"][m]["n"], "center": "median",
                         "statistic": r["levene"][m]["median"]["F"],
                         "df1": r["levene"][m]["median"]["df1"],
                         "df2": r["levene"][m]["median"]["df2"],
                         "pvalue": r["levene"][m]["median"]["p"]} for m in METRICS}
    man = r["manova_score_time"]
    out["manova"] = {"dvs": ["score", "time_remaining"], "n": man["n"]}
    for key, rkey in (("pillai", "Pillai"), ("wilks", "Wilks"),
                      ("hotelling_lawley", "Hotelling-Lawley"), ("roy", "Roy")):
        e = man[rkey]
        out["manova"][key] = {"statistic": e["statistic"], "F": e["approx_F"], "df1": e["df1"],
                              "df2": e["df2"], "pvalue": e["p"]}
    out["lda"] = {k: {"dvs": v["vars"], "n": v["n"], "coefficients": v["coefficients"],
                      "error_resubstitution": v["resub_error"], "error_loo": v["loo_error"]}
                  for k, v in r["lda"].items()}
    out["welch"] = {}
    for m in METRICS:
        w = r["welch"][m]
        g = w["groups"]
        out["welch"][m] = {"n": g["standard"]["n"] + g["tactile"]["n"], "statistic": w["t"],
                           "df": w["df"], "pvalue": w["p"], "r": w["r"],
                           "mean_standard": g["standard"]["mean"],
                           "se_standard": g["standard"]["se"],
                           "mean_tactile": g["tactile"]["mean"],
                           "se_tactile": g["tactile"]["se"]}
    out["wilcoxon"] = {m: {"n": r["wilcoxon"][m]["n"], "statistic": r["wilcoxon"][m]["W"],
                           "pvalue": r["wilcoxon"][m]["p"], "r": r["wilcoxon"][m]["r"]}
                       for m in METRICS}
    npm = r["np_manova"]
    out["np_manova"] = {
        "dvs": npm["vars"], "n": npm["n"],
        "anova_type": {"statistic": npm["ATS"]["statistic"], "df1": npm["ATS"]["df1"],
                       "df2": npm["ATS"]["df2"], "pvalue": npm["ATS"]["p"],
                       "pvalue_df2_inf": npm["ATS"]["p_df2_inf"]},
        "wilks_type": {k: npm["WL"][k] for k in ("statistic", "df1", "df2")} |
                      {"pvalue": npm["WL"]["p"]},
        "lawley_hotelling_type": {k: npm["LH"][k] for k in ("statistic", "df1", "df2")} |
                                 {"pvalue": npm["LH"]["p"]},
        "pillai_type": {k: npm["BNP"][k] for k in ("statistic", "df1", "df2")} |
                       {"pvalue": npm["BNP"]["p"]},
        "permutation": {"reps": npm["permutation"]["reps"], "seed": npm["permutation"]["seed"],
                        "pvalue": npm["permutation"]["p_plus1"]["ATS"]},
    }
    return out


if __name__ == "__main__":
    with open(sys.argv[1]) as f:
        json.dump(convert(json.load(f)), sys.stdout, indent=2)
        sys.stdout.write("\n")
