"""How often each discovered keypoint projects into the subject's silhouette, per view and in
all views at once (images and predictions only: no ground truth is read).

The silhouette here is a simple stand-in for the localiser's: the largest channel difference
to a median background of 32 frames, above THRESHOLD grey levels, within 1 px. Pinhole
cameras without distortion (what `bkind3d synth` writes).

Usage (any Python with numpy and pillow):
    python3 tools/silhouette_hits.py DATASET RUN SESSION [FRAMES] [THRESHOLD]
DATASET holds calibration/calibration.toml and frames/SESSION/<camera>/NNNNNN.png; RUN holds
predictions/SESSION.csv (anipose columns kpNN_x/_y/_z). FRAMES (default 90) are sampled
evenly over the session.
"""

import csv
import sys
import tomllib

import numpy as np
from PIL import Image


def rodrigues(vector):
    vector = np.asarray(vector, dtype=float)
    angle = np.linalg.norm(vector)
    if angle == 0.0:
        return np.eye(3)
    k = vector / angle
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


def project(camera, points):
    in_camera = points @ rodrigues(camera["rotation"]).T + np.asarray(camera["translation"])
    normalized = in_camera[:, :2] / in_camera[:, 2:3]
    matrix = np.asarray(camera["matrix"])
    return normalized @ matrix[:2, :2].T + matrix[:2, 2]


def main(dataset, run, session, frame_count=90, threshold=30):
    calibration = tomllib.load(open(f"{dataset}/calibration/calibration.toml", "rb"))
    cameras = [calibration[key] for key in sorted(calibration) if key.startswith("cam_")]
    rows = list(csv.DictReader(open(f"{run}/predictions/{session}.csv")))
    keypoints = sorted({name[:-2] for name in rows[0] if name.endswith("_x")})

    def load(camera, t):
        path = f"{dataset}/frames/{session}/{camera['name']}/{t:06d}.png"
        return np.asarray(Image.open(path).convert("RGB")).astype(np.int16)

    frames = np.linspace(0, len(rows) - 1, frame_count).astype(int)
    hits = np.zeros((len(keypoints), len(frames), len(cameras)), bool)
    for v, camera in enumerate(cameras):
        samples = np.linspace(0, len(rows) - 1, 32).astype(int)
        background = np.median(np.stack([load(camera, t) for t in samples]), axis=0)
        masks = [np.abs(load(camera, t) - background).max(axis=2) > threshold for t in frames]
        height, width = masks[0].shape
        for k, name in enumerate(keypoints):
            points = np.array([[float(rows[t][f"{name}_{a}"]) for a in "xyz"] for t in frames])
            pixels = np.round(project(camera, points)).astype(int)
            for i, (u, w) in enumerate(pixels):
                if 0 <= u < width and 0 <= w < height:
                    window = masks[i][max(w - 1, 0) : w + 2, max(u - 1, 0) : u + 2]
                    hits[k, i, v] = window.any()
    print(f"{run} {session}: {len(frames)} frames, {len(cameras)} views")
    for k, name in enumerate(keypoints):
        in_all = hits[k].all(axis=1).mean()
        print(f"{name}: in the silhouette in {hits[k].mean():.0%} of views, in all views in {in_all:.0%} of frames")


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    extra = [int(value) for value in sys.argv[4:6]]
    main(sys.argv[1], sys.argv[2], sys.argv[3], *extra)
