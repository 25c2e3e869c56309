"""Scores `bkind3d locate` against ground truth (evaluation only; nothing here feeds training):
the distance from each frame's track point to the mean of the true joints, as a median and
90th percentile, in world units and in % of a given side.

Usage (any Python with numpy): python3 tools/locate_error.py DATASET SIDE [DATASET SIDE ...]
where DATASET holds ground-truth/<session>.csv and bkind3d-locate/<session>.csv.
"""

import glob
import os
import sys

import numpy as np


def session_errors(dataset):
    errors = []
    for track_path in sorted(glob.glob(os.path.join(dataset, "bkind3d-locate", "*.csv"))):
        session = os.path.basename(track_path)[:-4]
        rows = [line for line in open(track_path) if not line.startswith("#")]
        track = np.genfromtxt(rows, delimiter=",", names=True)
        truth = np.genfromtxt(os.path.join(dataset, "ground-truth", session + ".csv"),
                              delimiter=",", names=True)
        joints = np.stack([truth[c] for c in truth.dtype.names[1:]], 1)
        centroid = np.nanmean(joints.reshape(len(truth), -1, 3), axis=1)
        by_frame = dict(zip(truth["frame"].astype(int), centroid))
        for frame, x, y, z in zip(track["frame"].astype(int), track["x"], track["y"], track["z"]):
            if frame in by_frame:
                errors.append(np.linalg.norm(np.array([x, y, z]) - by_frame[frame]))
    return np.array(errors)


def main(args):
    if len(args) % 2 or not args:
        sys.exit(__doc__)
    for dataset, side in zip(args[::2], args[1::2]):
        e = session_errors(dataset)
        side = float(side)
        print(f"{dataset}: {len(e)} frames, median {np.median(e):.1f} "
              f"({100 * np.median(e) / side:.2f} % of {side:g}), "
              f"90th percentile {np.percentile(e, 90):.1f}")


if __name__ == "__main__":
    main(sys.argv[1:])
