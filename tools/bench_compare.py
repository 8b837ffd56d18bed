#!/usr/bin/env python3
"""Compares two `make bench` folders (tools/bench.sh): per benchmark, the median and p99 of
its repetitions' real time, old and new, and new / old (> 1: slower); per task of
budget.json, its median and p99 step() time. First, where each folder was measured.

  tools/bench_compare.py OLD_DIR NEW_DIR

p99 is nearest-rank over the repetitions (with 5 repetitions, the slowest). A suite with
aggregates only (no repetitions in its file) gives its median aggregate and no p99.
Python 3 standard library only. Exit 0 when compared, 2 on a missing folder or bad file.
"""
import json
import math
import os
import sys

CONTEXT_KEYS = [  # (label, Google Benchmark context key, budget.json context key)
    ("host", "host_name", "host_name"),
    ("cpu", "cpu_model", "cpu_model"),
    ("cores", "num_cpus", "num_cpus"),
    ("load avg", "load_avg", "load_avg"),
    ("compiler", "compiler", "compiler"),
    ("build type", "build_type", "build_type"),
    ("commit", "commit", "git_describe"),
    ("date", "date", "date"),
]
TO_NS = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}


class BadInput(Exception):
    pass


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise BadInput(f"{path}: {e}")


def nearest_rank(values, q):
    s = sorted(values)
    k = math.ceil(q * len(s))
    return s[min(len(s) - 1, max(k, 1) - 1)]


def suite_times(doc, path):
    """{benchmark: (median_ns, p99_ns or None)} of one Google Benchmark JSON file."""
    if not isinstance(doc.get("benchmarks"), list):
        raise BadInput(f"{path}: no 'benchmarks' list (not Google Benchmark JSON?)")
    runs, medians = {}, {}
    for b in doc["benchmarks"]:
        try:
            name = b.get("run_name", b["name"])
            t = float(b["real_time"]) * TO_NS[b.get("time_unit", "ns")]
        except (KeyError, TypeError, ValueError) as e:
            raise BadInput(f"{path}: benchmark {b.get('name', '?')}: {e}")
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") == "median":
                medians[name] = t
        else:
            runs.setdefault(name, []).append(t)
    out = {name: (nearest_rank(v, 0.5), nearest_rank(v, 0.99)) for name, v in runs.items()}
    for name, m in medians.items():
        out.setdefault(name, (m, None))
    return out


def budget_times(doc, path):
    try:
        return {"budget/" + t["task"]: (float(t["median_ms"]) * 1e6, float(t["p99_ms"]) * 1e6)
                for t in doc["tasks"]}
    except (KeyError, TypeError, ValueError) as e:
        raise BadInput(f"{path}: tasks: {e}")


def read_folder(folder):
    """({benchmark: (median_ns, p99_ns)}, {file: context}) of one folder."""
    if not os.path.isdir(folder):
        raise BadInput(f"{folder}: not a folder")
    times, contexts = {}, {}
    names = sorted(n for n in os.listdir(folder) if n.endswith(".json"))
    if not names:
        raise BadInput(f"{folder}: no .json file (not a `make bench` folder?)")
    for name in names:
        path = os.path.join(folder, name)
        doc = load(path)
        if not isinstance(doc, dict):
            raise BadInput(f"{path}: not a JSON object")
        contexts[name] = doc.get("context", {})
        if name == "budget.json":
            times.update(budget_times(doc, path))
        else:
            suite = name[: -len(".json")]
            times.update({f"{suite}/{b}": t for b, t in suite_times(doc, path).items()})
    return times, contexts


def context_line(contexts):
    """The machine of a folder, from its first file that says (budget.json keys differ)."""
    parts = []
    for label, gbench_key, budget_key in CONTEXT_KEYS:
        value = None
        for name, c in sorted(contexts.items()):
            v = c.get(budget_key if name == "budget.json" else gbench_key)
            if v not in (None, ""):
                value = v
                break
        if isinstance(value, list):
            value = " ".join(f"{x:.2f}" for x in value)
        parts.append(f"{label} {value if value is not None else '?'}")
    return "; ".join(parts)


def fmt_time(ns):
    if ns is None:
        return "-"
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("us", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3f} {unit}"
    return f"{ns:.1f} ns"


def fmt_ratio(old, new):
    if old is None or new is None or old <= 0:
        return "-"
    return f"{new / old:.3f}"


def compare(old_dir, new_dir, out=sys.stdout):
    old, old_ctx = read_folder(old_dir)
    new, new_ctx = read_folder(new_dir)
    print(f"old: {old_dir}: {context_line(old_ctx)}", file=out)
    print(f"new: {new_dir}: {context_line(new_ctx)}", file=out)
    rows = [("benchmark", "old median", "new median", "ratio", "old p99", "new p99", "ratio")]
    for name in sorted(set(old) & set(new)):
        (om, op), (nm, np_) = old[name], new[name]
        rows.append((name, fmt_time(om), fmt_time(nm), fmt_ratio(om, nm), fmt_time(op),
                     fmt_time(np_), fmt_ratio(op, np_)))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        print("  ".join([r[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(r[1:], widths[1:])]),
              file=out)
    for name in sorted(set(old) - set(new)):
        print(f"only in old: {name}", file=out)
    for name in sorted(set(new) - set(old)):
        print(f"only in new: {name}", file=out)
    print("ratio = new / old (> 1: slower); p99 nearest-rank over the repetitions", file=out)


def main(argv):
    if len(argv) != 3 or argv[1] in ("-h", "--help"):
        print(__doc__.strip(), file=sys.stderr if len(argv) != 2 else sys.stdout)
        return 0 if len(argv) == 2 else 2
    try:
        compare(argv[1], argv[2])
    except BadInput as e:
        print(f"bench_compare: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader (head, less) stopped early
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
