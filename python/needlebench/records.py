"""Trial records: trials.jsonl as dicts, and flat rows for pandas (pandas.DataFrame(rows(r)))."""

import json

from ._core import InputError

# The fields rows() and the analysis scripts rely on, with their types (bool is not a number).
_REQUIRED = {"experiment": str, "condition": int, "trial": int, "outcome": str}
_RELEASE_NUMBERS = ("angle", "displacement")


def _number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_record(record, where):
    """Raises InputError "FILE:LINE: key 'K': ..." unless `record` is a trial record as
    needlebench writes it (the fields rows() reads, of their types)."""
    if not isinstance(record, dict):
        raise InputError(f"{where}: corrupt trial record (not a JSON object)")
    for key, kind in _REQUIRED.items():
        if key not in record:
            raise InputError(f"{where}: corrupt trial record (key '{key}': missing)")
        value = record[key]
        if not isinstance(value, kind) or isinstance(value, bool):
            raise InputError(f"{where}: corrupt trial record (key '{key}': expected "
                             f"{kind.__name__}, got {type(value).__name__})")
    for key in ("condition", "trial"):
        if record[key] < 0:
            raise InputError(f"{where}: corrupt trial record (key '{key}': negative)")
    releases = record.get("releases", [])
    if not isinstance(releases, list):
        raise InputError(f"{where}: corrupt trial record (key 'releases': expected a list)")
    for n, m in enumerate(releases):
        at = f"releases[{n}]"
        if not isinstance(m, dict):
            raise InputError(f"{where}: corrupt trial record (key '{at}': expected an object)")
        for key in _RELEASE_NUMBERS:
            if not _number(m.get(key)):
                raise InputError(f"{where}: corrupt trial record (key '{at}.{key}': expected a "
                                 "number)")
        closure = m.get("closure", {"angle": 0.0})
        if not isinstance(closure, dict) or not _number(closure.get("angle")):
            raise InputError(f"{where}: corrupt trial record (key '{at}.closure.angle': "
                             "expected a number)")


def read_trials(path):
    """The records of a trials.jsonl file (or of a run directory's experiment folder), as dicts.

    As needlebench reads it on --resume and merge: blank lines are skipped, and a last line
    without its newline (torn: the writer was killed) is ignored. Anything else that is not a
    trial record raises needlebench.InputError "FILE:LINE: corrupt trial record (...)", naming the
    key where there is one; a missing file raises InputError "FILE: cannot open (...)"."""
    path = str(path)
    if not path.endswith(".jsonl"):
        path = f"{path}/trials.jsonl"
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise InputError(f"{path}: cannot open ({e.strerror})") from None
    lines = data.split(b"\n")
    torn = lines.pop()  # b"" when the file ends in a newline
    records = []
    for n, raw in enumerate(lines, start=1):
        if not raw.strip(b" \t\r"):
            continue
        where = f"{path}:{n}"
        try:
            record = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
        except UnicodeDecodeError as e:
            raise InputError(f"{where}: corrupt trial record (invalid UTF-8 at byte {e.start})"
                             ) from None
        except json.JSONDecodeError as e:
            raise InputError(f"{where}: corrupt trial record (malformed JSON: {e.msg} at column "
                             f"{e.colno})") from None
        except ValueError as e:  # a bare NaN or Infinity
            raise InputError(f"{where}: corrupt trial record ({e})") from None
        _check_record(record, where)
        records.append(record)
    del torn  # a torn last line, as needlebench ignores it
    return records


def _no_constant(name):
    # NaN and infinities are written as null; a bare NaN / Infinity is not needlebench's JSON.
    raise ValueError(f"{name} is not JSON")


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

