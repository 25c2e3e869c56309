"""Do the discovered keypoints tell the subject's head from its tail? An evaluation-side
diagnostic: it reads the ground truth, like `bkind3d evaluate`, and nothing it prints feeds
training.

Each frame's keypoints are placed in that frame's true body frame (origin at the joint ORIGIN,
x along the yaw of FRONT - BACK in the world's x-y plane, y to its left, z the world's
height). The reference layout is the median of those places over the frames of the first
session whose heading (that yaw) lies in [0, 90) degrees. A frame is "turned" when its
keypoints fit the reference better after a half turn about the vertical (x, y -> -x, -y): the
keypoint that sits on the head in the reference sits on the tail there. Keypoints that know
head from tail are turned in no frame (or in all of them), whatever the heading; keypoints
that only follow the body's axis, and pick its end by a direction fixed in the room, are
turned in every frame of some headings and in no frame of the others.

It prints, for each session and for all sessions together, the share of turned frames in
each 45-degree bin of the true heading.

Usage (any Python with numpy):
    python3 tools/orientation_by_session.py DATASET RUN [FRONT BACK ORIGIN]
DATASET holds ground-truth/SESSION.csv; RUN holds predictions/SESSION.csv (anipose columns
kpNN_x/_y/_z). FRONT, BACK and ORIGIN are joint names (default spine_front, tail_base and
spine_mid, the synthetic rodent's).
"""

import sys
from pathlib import Path

import numpy as np

from regressor_heading import read_points

BIN_DEGREES = 45


def body_frame(keypoints, joints, names, front, back, origin):
    """([frames, keypoints, 3] keypoints in each frame's true body frame, [frames] heading in
    degrees)."""
    heading = joints[:, names.index(front)] - joints[:, names.index(back)]
    yaw = np.arctan2(heading[:, 1], heading[:, 0])
    cos, sin = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    offset = keypoints - joints[:, None, names.index(origin)]
    along = cos * offset[..., 0] + sin * offset[..., 1]
    left = -sin * offset[..., 0] + cos * offset[..., 1]
    return np.stack([along, left, keypoints[..., 2]], -1), np.degrees(yaw) % 360


def turned(layout):
    """The layout turned by half a turn about the vertical."""
    return layout * np.array([-1.0, -1.0, 1.0])


def misfit(a, b):
    """Mean distance between the matching keypoints of two layouts (..., keypoints, 3)."""
    return np.linalg.norm(a - b, axis=-1).mean(-1)


def by_heading(turned_frames, heading):
    """Percent of turned frames in each heading bin ('-' for an empty bin)."""
    bins = (heading // BIN_DEGREES).astype(int)
    cells = []
    for b in range(360 // BIN_DEGREES):
        inside = turned_frames[bins == b]
        cells.append(f"{100 * inside.mean():4.0f}" if len(inside) else "   -")
    return " ".join(cells)


def main():
    dataset, run = Path(sys.argv[1]), Path(sys.argv[2])
    front, back, origin = sys.argv[3:6] if len(sys.argv) >= 6 else ("spine_front", "tail_base", "spine_mid")
    sessions = sorted(p.stem for p in (run / "predictions").glob("*.csv"))
    placed = {}
    for session in sessions:
        names, joints = read_points(dataset / "ground-truth" / f"{session}.csv")
        _, keypoints = read_points(run / "predictions" / f"{session}.csv")
        frames = min(len(joints), len(keypoints))
        layout, heading = body_frame(keypoints[:frames], joints[:frames], names, front, back, origin)
        finite = np.isfinite(layout).all((1, 2)) & np.isfinite(heading)
        placed[session] = (layout[finite], heading[finite])
    first, first_heading = placed[sessions[0]]
    reference = np.median(first[first_heading < 90], 0)
    header = " ".join(f"{b:4d}" for b in range(0, 360, BIN_DEGREES))
    print(f"turned frames (%) by true heading (degrees, bin start), against {sessions[0]}'s layout at 0-90")
    print(f"{'session':10s} {header}   all")
    everything = []
    for session in sessions:
        layout, heading = placed[session]
        turned_frames = misfit(layout, turned(reference)) < misfit(layout, reference)
        everything.append((turned_frames, heading))
        print(f"{session:10s} {by_heading(turned_frames, heading)}  {100 * turned_frames.mean():4.0f}")
    pooled = np.concatenate([t for t, _ in everything])
    pooled_heading = np.concatenate([h for _, h in everything])
    print(f"{'all':10s} {by_heading(pooled, pooled_heading)}  {100 * pooled.mean():4.0f}")


if __name__ == "__main__":
    main()
