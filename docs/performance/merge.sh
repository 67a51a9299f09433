#!/usr/bin/env bash
# Regenerates docs/performance.md from the per-crate sections in docs/performance/
# (run after editing a section: bash docs/performance/merge.sh).
set -e
cd "$(dirname "$0")/../.."
{
cat <<'HDR'
# Performance

Every number here is a side-by-side run against the peer (Pinocchio 4.1 C++, scipy, SLICOT through
slycot, python-control, numpy), on the same 2-core VM in the same sitting, with the commands that
produced it. Most sections were first measured while other builds were running on the machine (load average
5–10): both sides were pinned to the same core with `taskset -c 1` and run back to back, and the spread
between rounds is given; the sections also hold quiet re-runs where one was made (nothing else
running), which is the number to quote. Treat loaded absolute numbers as upper bounds.
Criterion benches live in each crate's `benches/`; run them with `cargo bench -p <crate>`. This page
is generated from `docs/performance/<crate>.md` by `bash docs/performance/merge.sh`.

Contents: [dynamics](#ballast-dynamics) · [riccati](#ballast-riccati) · [control](#ballast-control) ·
[multirotor](#ballast-multirotor) · [simulation](#ballast-sim) · [Python](#ballast-python)

HDR
for c in dynamics riccati control multirotor sim python; do
  f=docs/performance/$c.md
  [ -f "$f" ] || continue
  echo "## ballast-$c"
  echo
  echo "(section source: \`docs/performance/$c.md\`)"
  echo
  # demote headings by one level
  sed -e 's/^# /### /' -e 's/^## /### /' "$f"
  echo
done
} > docs/performance.md
