#!/usr/bin/env python3
"""Checks that two needlebench run directories hold the same results, timing aside.

usage: compare_runs.py REFERENCE OTHER [--trials-only EXPERIMENT]

For every experiment directory of REFERENCE (one holding trials.jsonl), OTHER must have
  trials.jsonl  the same trials (by condition and trial), field by field, except the timing
                fields wall_time, planning_time and replanning_time;
  summary.json  equal but for metadata.{wall_time, date, command, jobs} and the conditions'
                means.{wall_time, planning_time, replanning_time};
  summary.csv   equal but for the mean_wall_time column;
  summary.md    equal but for the jobs, wall time and date of its "Run:" line;
and OTHER/README.md equals REFERENCE/README.md but for the same timing and the date it was
written. With --trials-only, only that experiment's trials.jsonl is compared (a shard against
another run of the same shard). Prints what differs and exits 1, or one line and exits 0.
"""

import argparse
import csv
import io
import json
import os
import re
import sys

TRIAL_TIMING = {"wall_time", "planning_time", "replanning_time"}
METADATA_TIMING = {"wall_time", "date", "command", "jobs"}
RUN_LINE_TIMING = re.compile(r", \d+ jobs?, wall time [^,]+, \S+\.$", re.M)
WRITTEN_DATE = re.compile(r"^Written \S+ by", re.M)


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def trials(path):
    by_key = {}
    for n, line in enumerate(read(path).splitlines(), 1):
        record = json.loads(line)
        key = (record["condition"], record["trial"])
        if key in by_key:
            sys.exit(f"compare_runs: {path}:{n}: trial {key} appears twice")
        by_key[key] = {k: v for k, v in record.items() if k not in TRIAL_TIMING}
    return by_key


def compare_trials(ref_path, other_path, problems):
    ref, other = trials(ref_path), trials(other_path)
    if ref.keys() != other.keys():
        problems.append(f"{other_path}: trials {sorted(set(ref) ^ set(other))} differ in presence")
        return 0
    fields = 0
    for key in sorted(ref):
        for field in sorted(set(ref[key]) | set(other[key])):
            fields += 1
            if ref[key].get(field) != other[key].get(field):
                problems.append(f"{other_path}: condition {key[0]} trial {key[1]}: {field} "
                                f"{other[key].get(field)!r}, reference {ref[key].get(field)!r}")
    return fields


def summary_json(path):
    summary = json.loads(read(path))
    for key in METADATA_TIMING:
        summary["metadata"].pop(key, None)
    for condition in summary["conditions"]:
        for key in TRIAL_TIMING:
            condition["means"].pop(key, None)
    return summary


def summary_csv(path):
    rows = list(csv.DictReader(io.StringIO(read(path))))
    for row in rows:
        row.pop("mean_wall_time", None)
    return rows


def markdown(path):
    return WRITTEN_DATE.sub("Written (date) by", RUN_LINE_TIMING.sub(", (timing).", read(path)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("reference")
    parser.add_argument("other")
    parser.add_argument("--trials-only", metavar="EXPERIMENT")
    args = parser.parse_args()
    problems = []
    if args.trials_only:
        experiments = [args.trials_only]
    else:
        experiments = sorted(name for name in os.listdir(args.reference)
                             if os.path.isfile(os.path.join(args.reference, name, "trials.jsonl")))
    if not experiments:
        sys.exit(f"compare_runs: {args.reference}: no experiment directories")
    fields = 0
    for name in experiments:
        ref, other = os.path.join(args.reference, name), os.path.join(args.other, name)
        fields += compare_trials(os.path.join(ref, "trials.jsonl"),
                                 os.path.join(other, "trials.jsonl"), problems)
        if args.trials_only:
            continue
        for file, load in (("summary.json", summary_json), ("summary.csv", summary_csv),
                           ("summary.md", markdown)):
            if load(os.path.join(ref, file)) != load(os.path.join(other, file)):
                problems.append(f"{os.path.join(other, file)} differs from the reference")
    if not args.trials_only and markdown(os.path.join(args.reference, "README.md")) != \
            markdown(os.path.join(args.other, "README.md")):
        problems.append(f"{os.path.join(args.other, 'README.md')} differs from the reference")
    for problem in problems:
        print(problem, file=sys.stderr)
    if problems:
        sys.exit(1)
    what = "trials" if args.trials_only else "trials and summaries"
    print(f"compare_runs: {args.other} equals {args.reference}: {', '.join(experiments)}, "
          f"{fields} trial fields compared ({what}, timing aside)")


if __name__ == "__main__":
    main()
