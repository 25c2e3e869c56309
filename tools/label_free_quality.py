#!/usr/bin/env python3
"""Validates bkind3d's label-free quality figures against the labelled metric on trained runs.

For every run folder given (each with `predictions/` and the `evaluation.json` that
`bkind3d evaluate --run` wrote), runs `bkind3d check RUN --split test --json` (which reads
the predictions, the cameras and the frames, never ground truth), and reads the run's test
MPJPE-ms (the mean-shift MPJPE of the linear protocol) from evaluation.json. Writes a
markdown table of the per-run figures and the Spearman rank correlation over runs between
each figure and MPJPE-ms.

    python3 tools/label_free_quality.py --bin target/debug/bkind3d --out results.md RUN...

Optional `--data-for PREFIX=DIR` gives the dataset of the runs whose path starts with
PREFIX (when a run's config.toml points at a dataset that is no longer there).
Standard library only.
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

# (name, how to read it from check's JSON, the sign it should have against MPJPE-ms: +1 when
# a larger figure means a worse run).
FIGURES = [
    ("jitter", lambda q: q["summary"]["jitter"]["all"], +1),
    ("jitter still", lambda q: q["summary"]["jitter"]["still"], +1),
    ("jitter moving", lambda q: q["summary"]["jitter"]["moving"], +1),
    ("still share", lambda q: q["summary"]["still_share"], 0),
    ("swap share", lambda q: q["summary"]["swap_share"], +1),
    ("inside share", lambda q: q["summary"]["inside_share"], -1),
    ("out of view", lambda q: q["summary"]["out_of_view_share"], +1),
]


def ranks(values):
    """Ranks from 1, ties sharing their mean rank."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    result = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            result[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return result


def pearson(x, y):
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    if sxx == 0 or syy == 0:
        return float("nan")
    return sxy / (sxx * syy) ** 0.5


def spearman(x, y):
    """Spearman's rho over the pairs where both values are known."""
    pairs = [(a, b) for a, b in zip(x, y) if a is not None and b is not None]
    if len(pairs) < 3:
        return float("nan"), len(pairs)
    xs, ys = zip(*pairs)
    return pearson(ranks(list(xs)), ranks(list(ys))), len(pairs)


def model_row(split):
    return next(r for r in split["rows"] if r["name"] == "model")


def labelled(run):
    evaluation = json.loads((run / "evaluation.json").read_text())
    test = model_row(evaluation)
    return {
        "mpjpe_ms": test["errors"]["mean"]["mean_shift_mpjpe"],
        "on_body": evaluation["on_body"]["share"],
    }


def dataset_of(run):
    """The last folder of the dataset the run's config.toml names."""
    for line in (run / "config.toml").read_text().splitlines():
        if line.startswith("data = "):
            return Path(line.split("=", 1)[1].strip().strip('"')).name
    return "?"


def correlations(rows, title):
    """The table of each figure's Spearman rho against MPJPE-ms and the on-body share."""
    lines = [
        "",
        f"{title} ({len(rows)} runs):",
        "",
        "| figure | expected sign | Spearman vs MPJPE-ms | vs on-body share |",
        "|---|---|---:|---:|",
    ]
    mpjpe = [r["mpjpe_ms"] for r in rows]
    on_body = [r["on_body"] for r in rows]
    for name, _, sign in FIGURES:
        values = [r[name] for r in rows]
        rho, _ = spearman(values, mpjpe)
        rho_body, _ = spearman(values, on_body)
        expected = {+1: "+", -1: "-", 0: "none"}[sign]
        lines.append(f"| {name} | {expected} | {rho:+.2f} | {rho_body:+.2f} |")
    return lines


def check(binary, run, frames, data):
    command = [binary, "check", str(run), "--split", "test", "--frames", str(frames), "--json"]
    if data:
        command += ["--data", data]
    started = time.monotonic()
    out = subprocess.run(command, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(command)} failed:\n{out.stderr}")
    return json.loads(out.stdout), time.monotonic() - started


def fmt(value, digits=2):
    return "-" if value is None else f"{value:.{digits}f}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", required=True)
    parser.add_argument("--out", required=True, type=Path)
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--data-for", action="append", default=[])
    parser.add_argument("runs", nargs="+", type=Path)
    args = parser.parse_args()
    data_for = [tuple(d.split("=", 1)) for d in args.data_for]
    rows = []
    for run in args.runs:
        data = next((d for prefix, d in data_for if str(run).startswith(prefix)), None)
        quality, seconds = check(args.bin, run, args.frames, data)
        row = {"run": run, "dataset": dataset_of(run), "seconds": seconds, **labelled(run)}
        for name, read, _ in FIGURES:
            row[name] = read(quality)
        rows.append(row)
        print(f"{run}: MPJPE-ms {row['mpjpe_ms']:.1f}, {seconds:.1f} s", file=sys.stderr)
    lines = [
        "| run | dataset | MPJPE-ms (test) | on body | "
        + " | ".join(name for name, _, _ in FIGURES)
        + " | check s |",
        "|---|---|---:|---:|" + "---:|" * len(FIGURES) + "---:|",
    ]
    for row in rows:
        name = "/".join(row["run"].parts[-4:])
        cells = [fmt(row["mpjpe_ms"], 1), fmt(100 * row["on_body"], 0) + " %"]
        for figure, _, _ in FIGURES:
            value = row[figure]
            shares = ("share" in figure) or figure == "out of view"
            cells.append("-" if value is None else (f"{100 * value:.1f} %" if shares else fmt(value)))
        cells.append(f"{row['seconds']:.1f}")
        lines.append(f"| {name} | {row['dataset']} | " + " | ".join(cells) + " |")
    lines += correlations(rows, "All runs")
    for dataset in sorted({r["dataset"] for r in rows}):
        group = [r for r in rows if r["dataset"] == dataset]
        if len(group) >= 6:
            lines += correlations(group, f"Runs on {dataset} only")
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
