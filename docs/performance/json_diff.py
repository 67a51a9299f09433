#!/usr/bin/env python3
"""Compare two `ballast ... --json` outputs leaf by leaf, ignoring `wall_s`.

usage: json_diff.py BEFORE.json AFTER.json [--tol REL]

Prints every leaf that differs (dotted path, before, after, relative difference
|a - b| / max(|a|, |b|)) and a last line `identical` or `N leaves differ, max rel R`.
Exits 1 if the key structure differs or a non-numeric leaf differs, or if --tol is given
and a numeric difference exceeds it (relative, with an absolute floor of 1e-12 for leaves
that are rounding noise around zero: residual errors of converged runs).
"""
import json
import sys


def leaves(x, path=""):
    if isinstance(x, dict):
        for k in sorted(x):
            yield from leaves(x[k], f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, x


def main():
    args = sys.argv[1:]
    tol = None
    if "--tol" in args:
        i = args.index("--tol")
        tol = float(args[i + 1])
        del args[i : i + 2]
    a, b = (dict(leaves(json.load(open(p)))) for p in args)
    if set(a) != set(b):
        print("key structure differs:", sorted(set(a) ^ set(b)))
        sys.exit(1)
    bad, n, worst = False, 0, 0.0
    for k in a:
        if k.endswith(".wall_s") or a[k] == b[k]:
            continue
        n += 1
        x, y = a[k], b[k]
        if isinstance(x, (int, float)) and isinstance(y, (int, float)):
            rel = abs(x - y) / max(abs(x), abs(y))
            print(f"{k}: {x!r} -> {y!r} (rel {rel:.2e})")
            worst = max(worst, rel)
            if tol is not None and rel > tol and abs(x - y) > 1e-12:
                bad = True
        else:
            print(f"{k}: {x!r} -> {y!r}")
            bad = True
    print("identical" if n == 0 else f"{n} leaves differ, max rel {worst:.2e}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
