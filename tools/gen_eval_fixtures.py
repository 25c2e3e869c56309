#!/usr/bin/env python3
"""Reference values for the eval and pose crates' tests, computed with numpy / scipy (run once;
the outputs are committed under crates/eval/tests/fixtures/ (metrics, regression) and
crates/pose/tests/fixtures/ (npz archives) so the tests need no Python).

    python tools/gen_eval_fixtures.py                 # writes the fixtures
    python tools/gen_eval_fixtures.py --check-rust    # numpy loads the Rust-written .npz

Writes:
  metrics_cases.json  per-frame, per-joint MPJPE / mean-shift MPJPE / PMPJPE / N-MPJPE of
                      random poses; PMPJPE from scipy's Rotation.align_vectors (proper
                      rotation) with the closed-form optimal scale, plus the reflection-allowed
                      value from scipy.linalg.orthogonal_procrustes for mirrored predictions.
  regression_case.json  numpy.linalg.lstsq without bias and the ridge closed form with an
                      intercept (alpha 1, sklearn's Ridge), their predictions on test inputs.
  numpy_written.npz / numpy_written_compressed.npz  a keypoint archive as numpy.savez (and
                      savez_compressed) writes it, with its values in numpy_written.json.
"""

import json
import pathlib
import sys

import numpy as np
from scipy.linalg import orthogonal_procrustes
from scipy.spatial.transform import Rotation

CRATES = pathlib.Path(__file__).resolve().parent.parent / "crates"
OUT = CRATES / "eval" / "tests" / "fixtures"
POSE_OUT = CRATES / "pose" / "tests" / "fixtures"


def frame_metrics(p, g):
    """Per-joint errors of one frame, p and g [J, 3]."""
    pc, gc = p - p.mean(0), g - g.mean(0)
    mpjpe = np.linalg.norm(p - g, axis=1)
    shift = np.linalg.norm(pc - gc, axis=1)
    # Proper rotation R minimizing sum |gc_i - R pc_i|^2, then the optimal scale given R.
    rotation, _ = Rotation.align_vectors(gc, pc)
    rpc = rotation.apply(pc)
    scale = np.sum(rpc * gc) / np.sum(pc * pc)
    pmpjpe = np.linalg.norm(scale * rpc - gc, axis=1)
    # Reflection allowed: orthogonal R minimizing |pc R - gc|, optimal scale.
    r_any, _ = orthogonal_procrustes(pc, gc)
    s_any = np.sum((pc @ r_any) * gc) / np.sum(pc * pc)
    reflected = np.linalg.norm(s_any * (pc @ r_any) - gc, axis=1)
    n_scale = np.sum(pc * gc) / np.sum(pc * pc)
    n_mpjpe = np.linalg.norm(n_scale * pc - gc, axis=1)
    return {
        "mpjpe": mpjpe.tolist(),
        "mean_shift_mpjpe": shift.tolist(),
        "pmpjpe": pmpjpe.tolist(),
        "n_mpjpe": n_mpjpe.tolist(),
        "pmpjpe_reflection_allowed": reflected.tolist(),
        "reflection_det": float(np.linalg.det(r_any)),
    }


def metrics_cases(rng):
    cases = []
    for kind in ["random", "noisy_similarity", "mirrored"]:
        for _ in range(4):
            g = rng.normal(size=(7, 3)) * 100.0 + rng.normal(size=3) * 500.0
            if kind == "random":
                p = rng.normal(size=(7, 3)) * 80.0
            else:
                r = Rotation.random(random_state=rng)
                p = 0.7 * r.apply(g) + rng.normal(size=3) * 50.0 + rng.normal(size=(7, 3)) * 10.0
                if kind == "mirrored":
                    p[:, 0] = -p[:, 0]
            cases.append({"kind": kind, "prediction": p.tolist(), "truth": g.tolist(), **frame_metrics(p, g)})
    return cases


def regression_case(rng):
    n, d, k = 300, 9, 6
    x = rng.normal(size=(n, d)) * 50.0 + 20.0
    w = rng.normal(size=(d, k))
    b = rng.normal(size=k) * 30.0
    y = x @ w + b + rng.normal(size=(n, k)) * 2.0
    x_test = rng.normal(size=(20, d)) * 50.0 + 20.0
    w_lstsq = np.linalg.lstsq(x, y, rcond=None)[0]
    alpha = 1.0
    xm, ym = x.mean(0), y.mean(0)
    xc, yc = x - xm, y - ym
    w_ridge = np.linalg.solve(xc.T @ xc + alpha * np.eye(d), xc.T @ yc)
    b_ridge = ym - xm @ w_ridge
    return {
        "x": x.tolist(),
        "y": y.tolist(),
        "x_test": x_test.tolist(),
        "alpha": alpha,
        "lstsq_weights": w_lstsq.tolist(),
        "lstsq_test": (x_test @ w_lstsq).tolist(),
        "ridge_weights": w_ridge.tolist(),
        "ridge_intercept": b_ridge.tolist(),
        "ridge_test": (x_test @ w_ridge + b_ridge).tolist(),
    }


def keypoint_archive(rng):
    t, j = 4, 3
    keypoints = rng.normal(size=(t, j, 3)) * 10.0
    keypoints[2, 1, 0] = np.nan
    r = Rotation.from_rotvec([0.1, -0.2, 0.3]).as_matrix()
    return {
        "keypoints": keypoints,
        "frames": np.array([10, 11, 13, 20], dtype=np.int64),
        "keypoint_names": np.array(["kp00", "kp01", "tail_base"]),
        "edges": np.array([[0, 1], [1, 2]], dtype=np.int64),
        "edge_weights": np.array([0.75, 1.5]),
        "camera_names": np.array(["cam_1", "Camera10"]),
        "camera_sizes": np.array([[640, 480], [1328, 1048]], dtype=np.int64),
        "camera_matrices": np.array([[[500.0, 0, 320], [0, 510, 240], [0, 0, 1]],
                                     [[1400.0, 0, 660], [0, 1390, 520], [0, 0, 1]]]),
        "camera_distortions": np.array([[0.1, -0.05, 0.001, 0.002, 0.01], [0.2, 0.03, -0.01, 0.004, 0.0]]),
        "camera_fisheye": np.array([False, True]),
        "camera_rotations": np.stack([np.eye(3), r]),
        "camera_translations": np.array([[0.0, 0.0, 1000.0], [100.0, -50.0, 1500.0]]),
    }


def json_ready(arrays):
    return {k: (v.tolist() if v.dtype.kind != "f" else np.where(np.isnan(v), None, v).tolist())
            for k, v in arrays.items()}


def check_rust():
    """numpy loads the archive the Rust writer produced from numpy_written.npz (committed by
    the pose tests) and finds the same arrays."""
    with np.load(POSE_OUT / "rust_written.npz") as rust, np.load(POSE_OUT / "numpy_written.npz") as ref:
        assert sorted(rust.files) == sorted(ref.files), (rust.files, ref.files)
        for name in ref.files:
            a, b = rust[name], ref[name]
            assert a.shape == b.shape and a.dtype.kind == b.dtype.kind, (name, a.dtype, b.dtype)
            np.testing.assert_array_equal(a, b, err_msg=name)
        print(f"numpy loaded rust_written.npz: {len(rust.files)} arrays equal to numpy_written.npz")


def main():
    if "--check-rust" in sys.argv:
        check_rust()
        return
    rng = np.random.default_rng(20230501)
    OUT.mkdir(parents=True, exist_ok=True)
    POSE_OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "metrics_cases.json").write_text(json.dumps(metrics_cases(rng)))
    (OUT / "regression_case.json").write_text(json.dumps(regression_case(rng)))
    archive = keypoint_archive(rng)
    np.savez(POSE_OUT / "numpy_written.npz", **archive)
    np.savez_compressed(POSE_OUT / "numpy_written_compressed.npz", **archive)
    (POSE_OUT / "numpy_written.json").write_text(json.dumps(json_ready(archive)))
    print(f"wrote fixtures to {OUT} and {POSE_OUT}")


if __name__ == "__main__":
    main()
