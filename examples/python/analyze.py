#!/usr/bin/python3
"""Reads a run's trials.jsonl and plots it with matplotlib (no notebook):
success rate per condition with Wilson 95 % intervals, and the outcome classes stacked.

usage: examples/python/analyze.py OUT/EXPERIMENT [--png FILE]
(e.g. after `needlebench run experiments/smoke.yaml --out out/smoke`: out/smoke/smoke).
Only the standard library and matplotlib; with needlebench importable its read_trials is used.
"""

import argparse
import collections
import json
import math
import os

CODES = "SFIMDTE"


def read_trials(path):
    if os.path.isdir(path):
        path = os.path.join(path, "trials.jsonl")
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def wilson(k, n, z=1.96):
    if n == 0:
        return 0.0, 0.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def summarise(records):
    by = collections.OrderedDict()
    for r in sorted(records, key=lambda r: (r["condition"], r["trial"])):
        by.setdefault((r["condition"], r["label"]), collections.Counter())[r["outcome"]] += 1
    return by


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="an experiment folder of a run (holding trials.jsonl)")
    ap.add_argument("--png", help="output image (default: RUN/analysis.png)")
    a = ap.parse_args()
    records = read_trials(a.run)
    by = summarise(records)
    for (k, label), counts in by.items():
        n = sum(counts.values())
        lo, hi = wilson(counts["S"], n)
        print("%d %-24s %2d/%-2d S  [%3.0f, %3.0f] %%  %s" % (
            k, label, counts["S"], n, 100 * lo, 100 * hi,
            " ".join("%s%d" % (c, counts[c]) for c in CODES[1:] if counts[c])))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [label for (_, label) in by]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    for i, counts in enumerate(by.values()):
        n = sum(counts.values())
        lo, hi = wilson(counts["S"], n)
        p = counts["S"] / n
        # At 0 % or 100 % one of the interval's ends is p itself, up to rounding.
        below, above = max(0.0, p - lo), max(0.0, hi - p)
        left.errorbar(i, 100 * p, yerr=[[100 * below], [100 * above]], fmt="o", capsize=4)
        bottom = 0
        for c in CODES:
            right.bar(i, counts[c], bottom=bottom, label=c if i == 0 else None,
                      color=plt.cm.tab10(CODES.index(c)))
            bottom += counts[c]
    for ax in (left, right):
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=20, ha="right")
    left.set_ylabel("success rate (%), Wilson 95 %")
    left.set_ylim(-5, 105)
    right.set_ylabel("trials")
    right.legend(title="outcome", fontsize="small", loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.suptitle(records[0]["experiment"] if records else "")
    fig.tight_layout()
    out = a.png or os.path.join(a.run if os.path.isdir(a.run) else os.path.dirname(a.run),
                                "analysis.png")
    fig.savefig(out, dpi=100)
    print("wrote", out)


if __name__ == "__main__":
    main()
