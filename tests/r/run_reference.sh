#!/usr/bin/env bash
# Regenerate tests/r/expected/*.json with R (Rscript, car, MASS, jsonlite). Not needed to run
# the tests; run after changing a fixture (PYTHONPATH=src python tests/r/make_fixtures.py).
set -euo pipefail
cd "$(dirname "$0")"
for csv in fixtures/*.csv; do
  name=$(basename "$csv" .csv)
  case "$name" in survey_*) continue ;; esac
  survey=()
  [[ -f "fixtures/survey_$name.csv" ]] && survey=("fixtures/survey_$name.csv")
  Rscript reference.R "$csv" "fixtures/$name.perm.txt" "expected/$name.json" "${survey[@]}"
  echo "expected/$name.json"
done
