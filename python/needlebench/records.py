"""Trial records: trials.jsonl as dicts, and flat rows for pandas (pandas.DataFrame(rows(r)))."""

import json


def read_trials(path):
    """The records of a trials.jsonl file (or of a run directory's experiment folder), as dicts."""
    if not str(path).endswith(".jsonl"):
        path = f"{path}/trials.jsonl"
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def rows(records):
    """One flat dict per record: every scalar field, the releases summarised (count of the
    handoffs that reached their closure, largest snap angle and displacement, largest
    re-orientation by a receiving closure). pandas.DataFrame(rows(records)) is a table of the trials."""
    out = []
    for r in records:
        row = {k: v for k, v in r.items() if not isinstance(v, (list, dict))}
        releases = r.get("releases", [])
        row["releases"] = len(releases)
        row["max_snap_angle"] = max((m["angle"] for m in releases), default=0.0)
        row["max_snap_displacement"] = max((m["displacement"] for m in releases), default=0.0)
        row["max_closure_angle"] = max((m["closure"]["angle"] for m in releases if "closure" in m),
                                       default=0.0)
        out.append(row)
    return sorted(out, key=lambda x: (x.get("experiment", ""), x["condition"], x["trial"]))
