#!/usr/bin/env python3
"""Side-by-side table from interleaved runs of the two harnesses (docs/performance/dynamics.md).

Input: the output of `for r in 1 2 3; do taskset -c 1 $B --bench; taskset -c 1 /tmp/pin_bench_dyn $PWD; done`
(ours: `benches/side_by_side.rs`, Pinocchio: `benches/pinocchio/bench.cpp`), in a file or on stdin.
Output: one markdown row per robot and algorithm, `ours / Pinocchio` per round and the range of
ours ÷ Pinocchio; crba and minv are compared with Pinocchio's crba / computeMinverse followed by
the symmetrisation (ours return the full symmetric matrix).

    python3 crates/ballast-dynamics/benches/pinocchio/ratio.py /tmp/sbs.txt
"""
import collections
import sys

PAIRS = [("rnea", "rnea"), ("crba", "crba+sym"), ("gravity", "gravity"),
         ("coriolis", "coriolis"), ("aba", "aba"), ("nle", "nle"), ("minv", "minv+sym")]


def parse(lines):
    ours, pin = collections.defaultdict(list), collections.defaultdict(list)
    for line in lines:
        t = line.split()
        if len(t) < 4 or not t[1].startswith("nv="):
            continue
        kv, i = {}, 2
        while i + 1 < len(t) and not t[i].startswith("("):
            kv[t[i]] = float(t[i + 1])
            i += 2
        (pin if "crba+sym" in kv else ours)[t[0]].append(kv)
    return ours, pin


def main():
    src = open(sys.argv[1]) if len(sys.argv) > 1 else sys.stdin
    ours, pin = parse(src)
    print("| robot | algorithm | " + " | ".join(
        "round %d" % (k + 1) for k in range(max(map(len, ours.values())))) + " | ours ÷ Pinocchio |")
    print("|---|---|" + "---|" * (max(map(len, ours.values())) + 1))
    for name in ours:
        for a, b in PAIRS:
            rounds = [(o[a], p[b]) for o, p in zip(ours[name], pin[name]) if o.get(a)]
            if not rounds:
                continue
            r = [x / y for x, y in rounds]
            cells = " | ".join("%.3f / %.3f" % xy for xy in rounds)
            print("| %s | %s | %s | %.2f–%.2f |" % (name, a, cells, min(r), max(r)))


if __name__ == "__main__":
    main()
