#!/usr/bin/env python3
"""Learning curves of finished runs: at every checkpoint, the validation and test MPJPE-ms
(labelled, for judging a stopping rule, never for making one) beside label-free signals a
stopping rule may read: the training reconstruction loss (mean of the 100 steps up to the
checkpoint) and how far the predicted keypoints moved since the previous checkpoint (mean
over every frame of every session and every keypoint, in % of the keypoints' spread about
their centroid), plainly and after the best affine map from the previous checkpoint's
keypoints to these (the part of the change the evaluation's linear regressor cannot undo).

Each checkpoint is predicted with `bkind3d predict --step N` into a scratch folder and scored
with `bkind3d evaluate --json` against the dataset's ground truth and split. Standard library
only. One JSON line per (run, step) on standard output:

    tools/checkpoint_curve.py --bkind3d target/release/bkind3d --data DATA RUN... > curve.jsonl
"""

import argparse
import csv
import json
import math
import pathlib
import subprocess
import sys
import tempfile


def checkpoint_steps(run):
    steps = []
    for sidecar in (run / "checkpoints").glob("step-*.json"):
        steps.append(int(sidecar.stem.split("-")[1]))
    return sorted(steps)


def recon_before(run, step, window=100):
    values = []
    with open(run / "metrics.jsonl") as log:
        for line in log:
            row = json.loads(line)
            if step - window < row["step"] <= step:
                values.append(row["recon"])
    return sum(values) / len(values) if values else float("nan")


def read_keypoints(folder):
    """Per session, per frame, the list of (x, y, z) of every keypoint."""
    sessions = {}
    for path in sorted(folder.glob("*.csv")):
        with open(path) as f:
            reader = csv.reader(f)
            header = next(reader)
            columns = [i for i, name in enumerate(header) if name.endswith(("_x", "_y", "_z"))]
            frames = []
            for row in reader:
                values = [float(row[i]) for i in columns]
                frames.append([values[k : k + 3] for k in range(0, len(values), 3)])
            sessions[path.stem] = frames
    return sessions


def movement(previous, current):
    """Mean keypoint displacement between two predictions, in % of the current spread."""
    moved, spread, count = 0.0, 0.0, 0
    for session, frames in current.items():
        for before, now in zip(previous.get(session, []), frames):
            centre = [sum(p[a] for p in now) / len(now) for a in range(3)]
            spread += math.sqrt(sum(math.dist(p, centre) ** 2 for p in now) / len(now))
            moved += sum(math.dist(a, b) for a, b in zip(before, now)) / len(now)
            count += 1
    return 100.0 * moved / spread if count and spread > 0 else float("nan")


def solve(matrix, vectors):
    """Solves matrix X = vectors (Gaussian elimination with partial pivoting, a small ridge)."""
    n = len(matrix)
    rows = [matrix[i][:] + vectors[i][:] for i in range(n)]
    for i in range(n):
        rows[i][i] += 1e-9 * (1.0 + abs(rows[i][i]))
    for col in range(n):
        pivot = max(range(col, n), key=lambda r: abs(rows[r][col]))
        rows[col], rows[pivot] = rows[pivot], rows[col]
        for r in range(n):
            if r != col and rows[r][col] != 0.0:
                factor = rows[r][col] / rows[col][col]
                rows[r] = [a - factor * b for a, b in zip(rows[r], rows[col])]
    return [[v / rows[i][i] for v in rows[i][n:]] for i in range(n)]


def unexplained(previous, current):
    """RMS change per keypoint after the best affine map previous -> current, in % of the
    current spread."""
    xs, ys = [], []
    for session, frames in current.items():
        for before, now in zip(previous.get(session, []), frames):
            xs.append([v for p in before for v in p] + [1.0])
            ys.append([v for p in now for v in p])
    if not xs:
        return float("nan")
    d, k = len(xs[0]), len(ys[0])
    xtx = [[sum(x[i] * x[j] for x in xs) for j in range(d)] for i in range(d)]
    xty = [[sum(x[i] * y[j] for x, y in zip(xs, ys)) for j in range(k)] for i in range(d)]
    w = solve(xtx, xty)
    residual, spread = 0.0, 0.0
    for x, y in zip(xs, ys):
        fit = [sum(x[i] * w[i][j] for i in range(d)) for j in range(k)]
        residual += sum((a - b) ** 2 for a, b in zip(fit, y))
        points = [y[c : c + 3] for c in range(0, k, 3)]
        centre = [sum(p[a] for p in points) / len(points) for a in range(3)]
        spread += sum(math.dist(p, centre) ** 2 for p in points)
    return 100.0 * math.sqrt(residual / spread)


def mpjpe_ms(evaluation):
    def model_row(rows):
        return next(r for r in rows if r["name"] == "model")["errors"]["mean"]["mean_shift_mpjpe"]

    test = model_row(evaluation["rows"])
    validation = evaluation.get("validation")
    return test, model_row(validation["rows"]) if validation else float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bkind3d", required=True)
    parser.add_argument("--data", required=True, type=pathlib.Path)
    parser.add_argument("--keep", type=pathlib.Path,
                        help="keep each checkpoint's predictions under KEEP/<run name>/step-N")
    parser.add_argument("runs", nargs="+", type=pathlib.Path)
    args = parser.parse_args()
    for run in args.runs:
        previous = None
        with tempfile.TemporaryDirectory() as scratch:
            for step in checkpoint_steps(run):
                base = args.keep / run.parent.name / run.name if args.keep else pathlib.Path(scratch)
                out = base / f"step-{step}"
                subprocess.run(
                    [args.bkind3d, "predict", "--run", str(run), "--step", str(step),
                     "--data", str(args.data), "--out", str(out), "--device", "cpu"],
                    check=True, stderr=subprocess.DEVNULL,
                )
                scored = subprocess.run(
                    [args.bkind3d, "evaluate", "--pred", str(out),
                     "--gt", str(args.data / "ground-truth"),
                     "--split", str(args.data / "split.toml"), "--json"],
                    check=True, capture_output=True, text=True,
                )
                test, validation = mpjpe_ms(json.loads(scored.stdout))
                current = read_keypoints(out)
                row = {
                    "run": str(run),
                    "step": step,
                    "validation_mpjpe_ms": validation,
                    "test_mpjpe_ms": test,
                    "recon": recon_before(run, step),
                    "moved_percent": movement(previous, current) if previous else None,
                    "unexplained_percent": unexplained(previous, current) if previous else None,
                }
                print(json.dumps(row), flush=True)
                previous = current


if __name__ == "__main__":
    sys.exit(main())
