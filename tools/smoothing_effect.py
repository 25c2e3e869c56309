#!/usr/bin/env python3
"""How `predict --smooth` changes the keypoints' frame-to-frame noise: for each predictions
folder given, the median over keypoints and frames of the per-frame move |x(t+1) - x(t)| and
of the second difference |x(t+1) - 2 x(t) + x(t-1)| (mm per frame, and per frame squared: the
part of the motion a smooth trajectory does not have), over the sessions named, beside the
same figures for the dataset's ground truth (the motion the subject really made). Needs
numpy. MPJPE-ms comes from `bkind3d evaluate`, not from here.

    python tools/smoothing_effect.py --sessions s07-d1 s08-d1 --truth DATA/ground-truth \
        RUN/predictions SMOOTHED/predictions ...
"""

import argparse
import json
import pathlib

import numpy as np


def figures(tracks):
    """Median per-frame move and second difference of `tracks`, a list of [T, J, 3]."""
    moves = np.concatenate(
        [np.linalg.norm(np.diff(t, axis=0), axis=-1).ravel() for t in tracks]
    )
    bends = np.concatenate(
        [np.linalg.norm(np.diff(t, n=2, axis=0), axis=-1).ravel() for t in tracks]
    )
    return {
        "move_per_frame": float(np.nanmedian(moves)),
        "second_difference": float(np.nanmedian(bends)),
    }


def truth(folder, session):
    rows = np.genfromtxt(folder / f"{session}.csv", delimiter=",", names=True)
    names = [n for n in rows.dtype.names if n != "frame"]
    values = np.stack([rows[n] for n in names], axis=-1)
    return values.reshape(len(rows), len(names) // 3, 3)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=pathlib.Path)
    parser.add_argument("--sessions", nargs="+", required=True)
    parser.add_argument("--truth", type=pathlib.Path, required=True)
    args = parser.parse_args()
    out = {"ground truth": figures([truth(args.truth, s) for s in args.sessions])}
    for folder in args.folders:
        tracks = [np.load(folder / f"{s}.npz")["keypoints"] for s in args.sessions]
        out[str(folder)] = figures(tracks)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
