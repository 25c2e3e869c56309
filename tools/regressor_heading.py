"""Does the evaluation's regressor get the subject's heading from the discovered keypoints, and
does its fit carry over to unseen sessions? An evaluation-side diagnostic: it reads the ground
truth, like `bkind3d evaluate`, and nothing it prints feeds training.

It refits the paper's regressor (least squares from the flattened keypoints to the flattened
joints, no bias) and prints, for the train and the test split, MPJPE-ms and the error of the
regressed heading (the yaw of FRONT - BACK in the world's x-y plane), then MPJPE-ms of each
session when the regressor is fitted on all the other sessions (leave one session out).

Usage (any Python with numpy):
    python3 tools/regressor_heading.py DATASET RUN [FRONT BACK]
DATASET holds split.toml and ground-truth/SESSION.csv; RUN holds predictions/SESSION.csv
(anipose columns kpNN_x/_y/_z). FRONT and BACK are joint names (default spine_front and
tail_base, the synthetic rodent's).
"""

import sys
import tomllib

import numpy as np


def read_points(path):
    """[frames, points, 3] from a CSV whose point columns end in _x, _y, _z."""
    table = np.genfromtxt(path, delimiter=",", names=True)
    names = [n[:-2] for n in table.dtype.names if n.endswith("_x")]
    points = [np.stack([table[f"{n}_{axis}"] for axis in "xyz"], -1) for n in names]
    return names, np.stack(points, 1)


def fit_and_predict(keypoints, joints, queries):
    weights, *_ = np.linalg.lstsq(
        keypoints.reshape(len(keypoints), -1), joints.reshape(len(joints), -1), rcond=None
    )
    return (queries.reshape(len(queries), -1) @ weights).reshape(len(queries), -1, 3)


def mean_shift_mpjpe(predicted, truth):
    error = predicted - truth
    error -= error.mean(1, keepdims=True)
    return np.linalg.norm(error, axis=-1).mean()


def heading_error_degrees(predicted, truth, front, back):
    def yaw(poses):
        v = poses[:, front] - poses[:, back]
        return np.arctan2(v[:, 1], v[:, 0])

    return np.abs(np.degrees(np.angle(np.exp(1j * (yaw(predicted) - yaw(truth))))))


def main():
    if len(sys.argv) not in (3, 5):
        sys.exit(__doc__)
    dataset, run = sys.argv[1], sys.argv[2]
    front_name, back_name = sys.argv[3:5] if len(sys.argv) == 5 else ("spine_front", "tail_base")
    with open(f"{dataset}/split.toml", "rb") as f:
        split = tomllib.load(f)
    sessions = {}
    for name in split["train"] + split["test"]:
        joint_names, truth = read_points(f"{dataset}/ground-truth/{name}.csv")
        _, keypoints = read_points(f"{run}/predictions/{name}.csv")
        frames = min(len(truth), len(keypoints))
        complete = np.isfinite(truth[:frames]).all((1, 2)) & np.isfinite(keypoints[:frames]).all((1, 2))
        sessions[name] = (keypoints[:frames][complete], truth[:frames][complete])
    front, back = joint_names.index(front_name), joint_names.index(back_name)

    def stacked(names):
        return tuple(np.concatenate([sessions[n][i] for n in names]) for i in (0, 1))

    train_keypoints, train_truth = stacked(split["train"])
    print(f"heading: yaw of {front_name} - {back_name}; regressor fitted on {', '.join(split['train'])}")
    for label in ("train", "test"):
        keypoints, truth = stacked(split[label])
        predicted = fit_and_predict(train_keypoints, train_truth, keypoints)
        heading = heading_error_degrees(predicted, truth, front, back)
        print(
            f"{label:5s}: MPJPE-ms {mean_shift_mpjpe(predicted, truth):6.1f}; heading error "
            f"median {np.median(heading):5.1f} deg, 90th percentile {np.percentile(heading, 90):5.1f}, "
            f"over 90 deg in {100 * (heading > 90).mean():4.1f} % of {len(heading)} frames"
        )
    names = split["train"] + split["test"]
    left_out = []
    for name in names:
        keypoints, truth = stacked([n for n in names if n != name])
        predicted = fit_and_predict(keypoints, truth, sessions[name][0])
        left_out.append(f"{name} {mean_shift_mpjpe(predicted, sessions[name][1]):.1f}")
    print("leave one session out, MPJPE-ms: " + "; ".join(left_out))


if __name__ == "__main__":
    main()
