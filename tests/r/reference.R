# R reference for myotact.stats: the stats.json of SYSTEM.md §9 computed with R.
#
#   Rscript tests/r/reference.R PARTICIPANTS.csv PERM.txt OUT.json [SURVEY.csv]
#
# Levene: car::leveneTest; Welch: t.test; Wilcoxon: wilcox.test; MANOVA: manova +
# summary.manova; LDA: MASS::lda (+ predict, CV = TRUE). The nonparametric MANOVA is a base-R
# transcription of reference/np_manova.md (npmv is not in Debian). The permutation p-value uses
# the label replicates of PERM.txt (one line per replicate: group codes, 0 = standard,
# 1 = tactile, of the np-MANOVA complete cases in file order), written by make_fixtures.py
# from myotact.stats.permutation_labels, so that R and Python count over the same replicates.
# Tests that cannot be computed are {"n": N, "not_computable": true, "reason": "<R's reason>"}.
suppressPackageStartupMessages({library(car); library(MASS); library(jsonlite)})

args <- commandArgs(trailingOnly = TRUE)
csv <- args[1]; perm_file <- args[2]; out <- args[3]
survey_csv <- if (length(args) >= 4) args[4] else NA

d <- read.csv(csv, na.strings = c("", "NA", "NaN", "nan"), stringsAsFactors = FALSE,
              check.names = FALSE)
d$condition <- factor(d$condition, levels = c("standard", "tactile"))
metrics <- c("score", "time_remaining", "look_away", "exploration_rate", "fast_slip_rate")

nc <- function(n, why) list(n = n, not_computable = TRUE, reason = why)
finite_all <- function(x) all(is.finite(unlist(x)))
guarded <- function(n, expr) {
  res <- tryCatch(expr, error = function(e) nc(n, conditionMessage(e)))
  if (is.null(res$not_computable) && !finite_all(res[sapply(res, is.numeric)]))
    res <- nc(n, "non-finite result in R")
  res
}
groups_ok <- function(g) all(table(factor(g, levels = c("standard", "tactile"))) >= 2)

levene1 <- function(y, g, center) {
  ok <- is.finite(y); y <- y[ok]; g <- droplevels(g[ok], except = 1:2)
  n <- length(y)
  if (!groups_ok(g)) return(nc(n, "a group has fewer than 2 participants"))
  guarded(n, {
    lt <- car::leveneTest(y ~ g, center = center)
    list(n = n, center = deparse(substitute(center)), statistic = lt[1, "F value"],
         df1 = lt[1, "Df"], df2 = lt[2, "Df"], pvalue = lt[1, "Pr(>F)"])
  })
}

welch1 <- function(y, g) {
  ok <- is.finite(y); xs <- y[ok & g == "standard"]; xt <- y[ok & g == "tactile"]
  n <- length(xs) + length(xt)
  if (length(xs) < 2 || length(xt) < 2) return(nc(n, "a group has fewer than 2 participants"))
  guarded(n, {
    tt <- t.test(xs, xt)
    t <- unname(tt$statistic); df <- unname(tt$parameter)
    list(n = n, statistic = t, df = df, pvalue = tt$p.value, r = sqrt(t^2 / (t^2 + df)),
         mean_standard = mean(xs), se_standard = sd(xs) / sqrt(length(xs)),
         mean_tactile = mean(xt), se_tactile = sd(xt) / sqrt(length(xt)))
  })
}

wilcox1 <- function(y, g) {
  ok <- is.finite(y); xs <- y[ok & g == "standard"]; xt <- y[ok & g == "tactile"]
  n1 <- length(xs); n2 <- length(xt); n <- n1 + n2
  if (n1 < 2 || n2 < 2) return(nc(n, "a group has fewer than 2 participants"))
  guarded(n, {
    wt <- suppressWarnings(wilcox.test(xs, xt))
    W <- unname(wt$statistic)
    r <- rank(c(xs, xt)); nties <- table(r)
    sigma <- sqrt((n1 * n2 / 12) * ((n + 1) - sum(nties^3 - nties) / (n * (n - 1))))
    if (!(sigma > 0)) stop("all values are tied")
    zz <- W - n1 * n2 / 2
    z <- (zz - sign(zz) * 0.5) / sigma
    list(n = n, statistic = W, pvalue = wt$p.value, r = z / sqrt(n))
  })
}

cc_rows <- function(vars) complete.cases(d[, vars])

manova1 <- function(vars) {
  dd <- d[cc_rows(vars), ]; n <- nrow(dd)
  if (!groups_ok(dd$condition)) return(nc(n, "a group has fewer than 2 participants"))
  guarded(n, {
    fit <- manova(as.matrix(dd[, vars]) ~ condition, data = dd)
    one <- function(test) {
      s <- summary(fit, test = test)$stats
      list(statistic = s[1, 2], F = s[1, 3], df1 = s[1, 4], df2 = s[1, 5], pvalue = s[1, 6])
    }
    list(dvs = vars, n = n, pillai = one("Pillai"), wilks = one("Wilks"),
         hotelling_lawley = one("Hotelling-Lawley"), roy = one("Roy"))
  })
}

lda1 <- function(vars) {
  dd <- d[cc_rows(vars), ]; n <- nrow(dd)
  if (!groups_ok(dd$condition)) return(nc(n, "a group has fewer than 2 participants"))
  guarded(n, {
    x <- as.matrix(dd[, vars]); g <- dd$condition
    fit <- MASS::lda(x, g)
    a <- fit$scaling[, 1]
    if (sum((fit$means["tactile", ] - fit$means["standard", ]) * a) < 0) a <- -a
    names(a) <- vars
    resub <- mean(predict(fit)$class != g)
    loo <- mean(MASS::lda(x, g, CV = TRUE)$class != g)
    list(dvs = vars, n = n, coefficients = as.list(a), error_resubstitution = resub,
         error_loo = loo)
  })
}

# ---- nonparametric MANOVA, np_manova.md (a groups; here a = 2) ----
tr <- function(m) sum(diag(m))
np_stats <- function(R, g) {
  lev <- levels(g); a <- length(lev); N <- nrow(R); p <- ncol(R)
  ni <- sapply(lev, function(l) sum(g == l))
  Rb <- t(sapply(lev, function(l) colMeans(R[g == l, , drop = FALSE])))
  S <- lapply(lev, function(l) { D <- sweep(R[g == l, , drop = FALSE], 2, colMeans(R[g == l, , drop = FALSE])); t(D) %*% D })
  grand <- rep((N + 1) / 2, p); Rt <- colMeans(Rb)
  Hyp <- Reduce(`+`, lapply(1:a, function(i) ni[i] * outer(Rb[i, ] - grand, Rb[i, ] - grand)))
  E <- Reduce(`+`, S)
  H2 <- Reduce(`+`, lapply(1:a, function(i) outer(Rb[i, ] - Rt, Rb[i, ] - Rt))) / (a - 1)
  G3 <- Reduce(`+`, lapply(1:a, function(i) S[[i]] / (ni[i] * (ni[i] - 1)))) / a
  list(a = a, N = N, p = p, ni = ni, Hyp = Hyp, E = E, H2 = H2, G3 = G3, Rb = Rb)
}
ats_of <- function(m) tr(m$H2) / tr(m$G3)

np1 <- function(vars, perm_file) {
  dd <- d[cc_rows(vars), ]; N <- nrow(dd)
  if (!groups_ok(dd$condition)) return(nc(N, "a group has fewer than 2 participants"))
  R <- sapply(vars, function(v) rank(dd[[v]]))
  g <- dd$condition
  m <- np_stats(R, g); a <- m$a; p <- m$p; q <- a - 1
  fin <- function(x) if (finite_all(x) && x$df1 > 0 && x$df2 > 0) x else nc(N, "F approximation undefined")
  ats_ok <- tr(m$G3) > 0
  if (ats_ok) {
    fA <- ats_of(m)
    f <- (a - 1) * tr(m$G3)^2 / tr(m$G3 %*% m$G3)
    f0 <- a^2 / ((a - 1) * sum(1 / (m$ni - 1))) * f
    ats <- fin(list(statistic = fA, df1 = f, df2 = f0,
                    pvalue = pf(fA, f, f0, lower.tail = FALSE),
                    pvalue_df2_inf = pf(fA, f, Inf, lower.tail = FALSE)))
  } else ats <- nc(N, "tr(G3) = 0")
  E <- m$E; Hyp <- m$Hyp
  if (qr(E)$rank < p) {
    lh <- bnp <- wl <- nc(N, "E is singular")
  } else {
    U <- tr(Hyp %*% solve(E)); K <- p * q
    B <- (N - p - 2) * (N - a - 1) / ((N - a - p) * (N - a - p - 3))
    D <- 4 + (K + 2) / (B - 1)
    gg <- p * q * (D - 2) / ((N - a - p - 1) * D)
    lh <- fin(list(statistic = U / gg, df1 = K, df2 = D,
                   pvalue = suppressWarnings(pf(U / gg, K, D, lower.tail = FALSE))))
    V <- tr(Hyp %*% solve(Hyp + E)); gam <- min(a - 1, p)
    cc <- gam * (N - a + gam - p) * (N + 2) * (N - 1) / ((N - a) * (N - p)) - 2
    nu1 <- p * (a - 1) / (gam * (N - 1)) * cc; nu2 <- (N - a + gam - p) / N * cc
    Fb <- ((V / gam) / nu1) / ((1 - V / gam) / nu2)
    bnp <- fin(list(statistic = Fb, df1 = nu1, df2 = nu2,
                    pvalue = suppressWarnings(pf(Fb, nu1, nu2, lower.tail = FALSE))))
    L <- det(E) / det(E + Hyp)
    rr <- (N - a) - (p - q + 1) / 2; u <- (p * q - 2) / 4
    tt <- if (p^2 + q^2 - 5 > 0) sqrt((p^2 * q^2 - 4) / (p^2 + q^2 - 5)) else 1
    df1 <- p * q; df2 <- rr * tt - 2 * u
    Fw <- (1 - L^(1 / tt)) / L^(1 / tt) * df2 / df1
    wl <- fin(list(statistic = Fw, df1 = df1, df2 = df2,
                   pvalue = suppressWarnings(pf(Fw, df1, df2, lower.tail = FALSE))))
  }
  # permutation over the replicates of perm_file (ATS), counting F* >= F (relative tol 1e-10)
  if (is.null(ats$not_computable)) {
    lines <- readLines(perm_file)
    fstar <- vapply(lines, function(s) {
      codes <- as.integer(strsplit(s, "")[[1]])
      ats_of(np_stats(R, factor(c("standard", "tactile")[codes + 1], levels = levels(g))))
    }, numeric(1))
    cnt <- sum(fstar >= fA - 1e-10 * abs(fA), na.rm = TRUE)
    perm <- list(reps = length(lines), seed = 0L, pvalue = (cnt + 1) / (length(lines) + 1))
  } else perm <- nc(N, "ATS not computable")
  list(dvs = vars, n = N, anova_type = ats, wilks_type = wl, lawley_hotelling_type = lh,
       pillai_type = bnp, permutation = perm)
}

# ---- survey ----
survey1 <- function(path) {
  s <- read.csv(path, na.strings = c("", "NA", "NaN", "nan"), stringsAsFactors = FALSE,
                check.names = FALSE)
  s$condition <- factor(s$condition, levels = c("standard", "tactile"))
  items <- list()
  for (col in setdiff(names(s), c("participant", "condition"))) {
    parts <- strsplit(col, ":")[[1]]; name <- parts[1]; tags <- tolower(parts[-1])
    test <- if (name == "time_pressure") "wilcoxon" else "welch"
    transform <- if (name == "visual_cues") "log" else "none"
    if (any(tags %in% c("welch", "normal"))) test <- "welch"
    if (any(tags %in% c("wilcoxon", "nonnormal"))) test <- "wilcoxon"
    if ("log" %in% tags) transform <- "log"
    if ("log1p" %in% tags) transform <- "log1p"
    if ("raw" %in% tags) transform <- "none"
    y <- s[[col]]; g <- s$condition; ok <- is.finite(y)
    ya <- switch(transform, none = y, log = log(y), log1p = log1p(y))
    summ <- function(x) {
      if (test == "welch") list(n = length(x), mean = mean(x), se = sd(x) / sqrt(length(x)))
      else list(n = length(x), median = median(x), iqr = IQR(x))
    }
    res <- list(test = test, transform = transform, n = sum(ok),
                levene = levene1(ya, g, median))
    res[[test]] <- if (test == "welch") welch1(ya, g) else wilcox1(ya, g)
    res$summary <- list(standard = summ(y[ok & g == "standard"]),
                        tactile = summ(y[ok & g == "tactile"]))
    items[[name]] <- res
  }
  list(n_participants = nrow(s), items = items)
}

lev_list <- function(center) setNames(lapply(metrics, function(m) {
  if (identical(center, "median")) levene1(d[[m]], d$condition, median)
  else levene1(d[[m]], d$condition, mean)
}), metrics)

res <- list(
  n_participants = nrow(d),
  levene = lev_list("median"),
  manova = manova1(c("score", "time_remaining")),
  lda = list(score_time = lda1(c("score", "time_remaining")),
             explore_slip_score = lda1(c("exploration_rate", "fast_slip_rate", "score"))),
  welch = setNames(lapply(metrics, function(m) welch1(d[[m]], d$condition)), metrics),
  wilcoxon = setNames(lapply(metrics, function(m) wilcox1(d[[m]], d$condition)), metrics),
  np_manova = np1(c("score", "fast_slip_rate", "exploration_rate"), perm_file)
)
if (!is.na(survey_csv)) res$survey <- survey1(survey_csv)
res$levene_mean <- lev_list("mean")
res$meta <- list(input = basename(csv), survey = if (is.na(survey_csv)) NULL else basename(survey_csv),
                 R_version = R.version.string,
                 packages = list(car = as.character(packageVersion("car")),
                                 MASS = as.character(packageVersion("MASS")),
                                 jsonlite = as.character(packageVersion("jsonlite"))))
writeLines(toJSON(res, auto_unbox = TRUE, digits = NA, pretty = TRUE, null = "null"), out)
