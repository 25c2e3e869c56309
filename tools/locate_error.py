"""The localiser's error against the ground truth: per session, the median and 90th
percentile of the distance from `bkind3d locate`'s centre to the mean of the true joints,
the subject size and the frames measured; then over all sessions. Reads ground truth, so
it is an evaluation tool only (nothing in training reads it).

    bkind3d synth --arena 1000 --out arena1000 && bkind3d locate --data arena1000
    python3 tools/locate_error.py arena1000 [TRACKS_DIR]
"""

import csv
import math
import os
import sys


def read_track(path):
    """The `# key = value` header and the rows (frame, x, y, z, confidence) of a track."""
    header, rows = {}, []
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                key, _, value = line[2:].partition(" = ")
                header[key.strip()] = value.strip()
            else:
                rows.append(line.strip().split(","))
    return header, rows[1:]


def joint_mean(row):
    values = [float(v) for v in row[1:]]
    joints = [values[i : i + 3] for i in range(0, len(values), 3)]
    return [sum(j[a] for j in joints) / len(joints) for a in range(3)]


def percentile(sorted_values, p):
    return sorted_values[min(int(p * len(sorted_values)), len(sorted_values) - 1)]


def main():
    root = sys.argv[1]
    tracks = sys.argv[2] if len(sys.argv) > 2 else os.path.join(root, "bkind3d-locate")
    everything = []
    for name in sorted(f for f in os.listdir(tracks) if f.endswith(".csv")):
        header, rows = read_track(os.path.join(tracks, name))
        with open(os.path.join(root, "ground-truth", name)) as f:
            truth = list(csv.reader(f))[1:]
        errors = sorted(
            math.dist(joint_mean(t), [float(v) for v in r[1:4]]) for r, t in zip(rows, truth)
        )
        everything += errors
        print(
            f"{name[:-4]}: median {percentile(errors, 0.5):.1f}, 90th percentile "
            f"{percentile(errors, 0.9):.1f}; size {float(header['size']):.0f}; measured "
            f"{header['measured']} of {header['processed']} frames"
        )
    everything.sort()
    print(
        f"all: median {percentile(everything, 0.5):.1f}, 90th percentile "
        f"{percentile(everything, 0.9):.1f}"
    )


if __name__ == "__main__":
    main()
