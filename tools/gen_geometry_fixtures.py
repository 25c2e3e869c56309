#!/usr/bin/env python3
"""Generates the test vectors and files of crates/geometry/tests/fixtures/ (run once, commit
the output; the Rust tests need no Python).

    .venv/bin/pip install numpy scipy opencv-python-headless
    .venv/bin/python tools/gen_geometry_fixtures.py

Made with opencv-python-headless 5.1.0.95, numpy 2.4, scipy 1.17. OpenCV 5 folded
undistortPointsIter into undistortPoints(..., criteria): the vectors use it with
(COUNT + EPS, 1000 iterations, eps 1e-15), i.e. converged, not the 5-iteration default.

Outputs:
  opencv_vectors.json   projection (pinhole with distortion, fisheye, points near the image
                        edges), undistortion, Rodrigues, 2-view triangulation (OpenCV) and
                        N-view weighted DLT (numpy SVD of the same system)
  dannce_like.mat, dannce_like_compressed.mat      `params` cell of camera structs + camnames
  rat7m_like.mat, rat7m_like_compressed.mat        `cameras.CameraN` structs, shuffled fields
  mat_expected.json     the OpenCV cameras in those files and cv2.projectPoints of test points
  matv5_types.mat, matv5_types_compressed.mat      one variable of each kind the reader decodes
                        (the expected values are written out in tests/mat_files.rs)
  bad_dannce_k_shape.mat, bad_rat7m_missing_field.mat   invalid calibrations for error tests
"""

import json
import pathlib

import cv2
import numpy as np
import scipy.io

OUT = pathlib.Path(__file__).resolve().parent.parent / "crates" / "geometry" / "tests" / "fixtures"
RNG = np.random.default_rng(20230601)
CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 1000, 1e-15)


def look_at(eye, target, up=(0.0, 0.0, 1.0)):
    """OpenCV world->camera (R, t) of a camera at eye looking at target."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    r = np.stack([right, down, forward])
    return r, -r @ eye


def camera(name, size, fx, fy, cx, cy, eye, target, dist, fisheye=False):
    """A camera without skew: OpenCV's projectPoints and undistortPoints ignore K[0][1]."""
    r, t = look_at(eye, target)
    k = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    rvec = cv2.Rodrigues(r)[0].ravel()
    r = cv2.Rodrigues(rvec)[0]  # the exact matrix of the stored vector
    return dict(name=name, size=size, k=k, dist=np.asarray(dist, float), r=r, rvec=rvec, t=t, fisheye=fisheye)


def edge_points(cam, depth_range, n_grid=5):
    """World points whose ideal pixels cover the image up to (and a little past) the edges."""
    w, h = cam["size"]
    k_inv = np.linalg.inv(cam["k"])
    points = []
    for u in np.linspace(-0.5, w - 0.5, n_grid):
        for v in np.linspace(-0.5, h - 0.5, n_grid):
            depth = RNG.uniform(*depth_range)
            ray = k_inv @ np.array([u, v, 1.0])
            points.append(cam["r"].T @ (ray * depth - cam["t"]))
    return np.array(points)


def project(cam, points):
    if cam["fisheye"]:
        out, _ = cv2.fisheye.projectPoints(points.reshape(-1, 1, 3), cam["rvec"], cam["t"], cam["k"], cam["dist"])
    else:
        out, _ = cv2.projectPoints(points, cam["rvec"], cam["t"], cam["k"], cam["dist"])
    return out.reshape(-1, 2)


def undistort(cam, pixels):
    src = pixels.reshape(-1, 1, 2)
    if cam["fisheye"]:
        out = cv2.fisheye.undistortPoints(src, cam["k"], cam["dist"], R=np.eye(3), P=cam["k"], criteria=CRITERIA)
    else:
        out = cv2.undistortPoints(src, cam["k"], cam["dist"], R=np.eye(3), P=cam["k"], criteria=CRITERIA)
    return out.reshape(-1, 2)


def camera_json(cam):
    return dict(
        name=cam["name"],
        size=list(cam["size"]),
        k=cam["k"].tolist(),
        distortion=cam["dist"].tolist(),
        fisheye=cam["fisheye"],
        rvec=cam["rvec"].tolist(),
        r=cam["r"].tolist(),
        t=cam["t"].tolist(),
    )


def projection_cases():
    cams = [
        camera("pinhole_barrel", [1328, 1048], 1450.0, 1452.5, 663.2, 520.9, [1800, -900, 1100], [0, 0, 80],
               [-0.21, 0.09, 0.0012, -0.0008, -0.015]),
        camera("pinhole_pincushion", [640, 480], 520.0, 515.0, 318.7, 241.3, [-2.5, 1.5, 1.8], [0.1, 0, 0.2],
               [0.08, -0.02, -0.0015, 0.002, 0.004]),
        camera("fisheye", [1280, 1024], 610.0, 608.0, 640.5, 511.0, [0, 2000, 1500], [0, 0, 0],
               [0.031, -0.012, 0.0021, -0.0004], fisheye=True),
    ]
    cases = []
    for cam in cams:
        depth = np.linalg.norm(cam["r"].T @ cam["t"])
        on_axis = cam["r"].T @ (np.array([0.0, 0.0, depth]) - cam["t"])
        points = np.vstack([edge_points(cam, (0.6 * depth, 1.4 * depth)), on_axis])
        pixels = project(cam, points)
        pinhole = dict(cam, dist=np.zeros(5), fisheye=False)
        ideal = project(pinhole, points)
        cases.append(dict(
            camera=camera_json(cam),
            points=points.tolist(),
            distorted=pixels.tolist(),
            ideal=ideal.tolist(),
            undistorted=undistort(cam, pixels).tolist(),
        ))
    return cams, cases


def rodrigues_cases():
    axis = np.array([0.36, -0.48, 0.8])
    axis /= np.linalg.norm(axis)
    vectors = [axis * a for a in (0.0, 1e-12, 1e-7, 1e-3, 0.4, 1.7, 3.0, np.pi - 1e-6, np.pi - 1e-3)]
    vectors += [RNG.normal(size=3) for _ in range(6)]
    out = []
    for v in vectors:
        m = cv2.Rodrigues(np.asarray(v, float))[0]
        out.append(dict(rvec=list(map(float, v)), matrix=m.tolist(), back=cv2.Rodrigues(m)[0].ravel().tolist()))
    return out


def dlt(cams, pixels, weights):
    """The weighted DLT of bkind3d's triangulate, solved with numpy's SVD."""
    rows = []
    for cam, (u, v), w in zip(cams, pixels, weights):
        p = cam["k"] @ np.hstack([cam["r"], cam["t"][:, None]])
        rows += [w * (u * p[2] - p[0]), w * (v * p[2] - p[1])]
    h = np.linalg.svd(np.array(rows))[2][-1]
    return h[:3] / h[3]


def triangulation_cases(cams):
    rig = [
        camera(f"tri_{i}", [1328, 1048], 1400.0 + 20 * i, 1400.0 + 20 * i, 664.0 - 3 * i, 524.0 + 2 * i,
               [1600 * np.cos(a), 1600 * np.sin(a), 900 + 100 * i], [0, 0, 100],
               [-0.18 + 0.02 * i, 0.05, 0.001, -0.0005 * i, 0.0])
        for i, a in enumerate(np.linspace(0, 2 * np.pi, 5)[:-1])
    ]
    cases = []
    for _ in range(8):
        truth = RNG.uniform([-150, -150, 0], [150, 150, 250])
        distorted = np.array([project(c, truth[None])[0] for c in rig]) + RNG.normal(scale=0.7, size=(4, 2))
        ideal = np.array([undistort(c, d[None])[0] for c, d in zip(rig, distorted)])
        p0 = rig[0]["k"] @ np.hstack([rig[0]["r"], rig[0]["t"][:, None]])
        p1 = rig[1]["k"] @ np.hstack([rig[1]["r"], rig[1]["t"][:, None]])
        h = cv2.triangulatePoints(p0, p1, ideal[0].reshape(2, 1), ideal[1].reshape(2, 1)).ravel()
        weights = RNG.uniform(0.2, 2.0, size=4)
        cases.append(dict(
            truth=truth.tolist(),
            distorted=distorted.tolist(),
            opencv_two_view=(h[:3] / h[3]).tolist(),
            weights=weights.tolist(),
            weighted_dlt=dlt(rig, ideal, weights).tolist(),
        ))
    return [camera_json(c) for c in rig], cases


def shuffled(d):
    keys = list(d)
    RNG.shuffle(keys)
    return {k: d[k] for k in keys}


def mat_cameras():
    cams = []
    for i, a in enumerate(np.linspace(0, 2 * np.pi, 4)[:-1]):
        cams.append(camera(f"Camera{i + 1}", [1328, 1048], 1500.0 + 30 * i, 1498.0 + 30 * i, 660.0 + 5 * i,
                           525.0 - 4 * i, [1400 * np.cos(a), 1400 * np.sin(a), 800], [0, 0, 60],
                           [-0.2 + 0.03 * i, 0.1 - 0.02 * i, 0.0007 * i, -0.0009, 0.01 * i]))
    return cams


def write_mat_files(cams):
    dist = lambda c: (c["dist"][[0, 1, 4]], c["dist"][2:4])  # radial (k1 k2 k3), tangential (p1 p2)
    params = np.empty((len(cams), 1), dtype=object)
    for i, c in enumerate(cams):
        radial, tangential = dist(c)
        params[i, 0] = shuffled(dict(K=c["k"].T, r=c["r"].T, t=c["t"][None, :], RDistort=radial[None, :],
                                     TDistort=tangential[None, :]))
    camnames = np.empty((1, len(cams)), dtype=object)
    for i, c in enumerate(cams):
        camnames[0, i] = c["name"]
    dannce = dict(params=params, camnames=camnames, sync=np.zeros((2, 3)))
    cameras = {}
    for c in reversed(cams):  # file order Camera3, Camera2, Camera1
        radial, tangential = dist(c)
        cameras[c["name"]] = shuffled(dict(IntrinsicMatrix=c["k"].T, rotationMatrix=c["r"].T,
                                           translationVector=c["t"][None, :], RadialDistortion=radial[None, :],
                                           TangentialDistortion=tangential[None, :],
                                           frame=np.arange(1.0, 11.0)[:, None]))
    mocap = dict(HeadF=RNG.normal(size=(10, 3)), SpineM=np.full((10, 3), np.nan))
    rat7m = dict(cameras=cameras, mocap=mocap)
    for stem, data in (("dannce_like", dannce), ("rat7m_like", rat7m)):
        scipy.io.savemat(OUT / f"{stem}.mat", data, do_compression=False)
        scipy.io.savemat(OUT / f"{stem}_compressed.mat", data, do_compression=True)
    bad_params = params.copy()
    bad_params[1, 0] = dict(bad_params[1, 0], K=np.ones((2, 3)))
    scipy.io.savemat(OUT / "bad_dannce_k_shape.mat", dict(params=bad_params))
    bad_cameras = dict(cameras)
    bad_cameras["Camera2"] = {k: v for k, v in cameras["Camera2"].items() if k != "rotationMatrix"}
    scipy.io.savemat(OUT / "bad_rat7m_missing_field.mat", dict(cameras=bad_cameras), do_compression=True)
    points = RNG.uniform([-200, -200, 0], [200, 200, 200], size=(6, 3))
    expected = dict(
        cameras=[camera_json(c) for c in cams],
        points=points.tolist(),
        pixels={c["name"]: project(c, points).tolist() for c in cams},
    )
    (OUT / "mat_expected.json").write_text(json.dumps(expected, indent=1))


def write_type_zoo():
    nested = np.empty((1, 2), dtype=object)
    nested[0, 0] = np.array([[1.5, -2.0]])
    nested[0, 1] = "text"
    struct_array = np.zeros((1, 2), dtype=[("a", object), ("b", object)])
    struct_array[0, 0] = (np.array([[1.0]]), "first")
    struct_array[0, 1] = (np.array([[2.0, 3.0]]), "second")
    zoo = dict(
        m23=np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]),
        single=np.array([[0.25, -1.5]], dtype=np.float32),
        i16=np.array([[-300, 7]], dtype=np.int16),
        u8=np.array([[0, 200, 255]], dtype=np.uint8),
        i64=np.array([[-(2 ** 40)]], dtype=np.int64),
        flag=np.array([[True, False]]),
        word="héllo",
        rows=np.array(["ab", "cd"]),
        cells=nested,
        inner=dict(deep=dict(value=np.array([[42.0]]))),
        records=struct_array,
        z=np.array([[1 + 2j, -3.5j]]),
        nothing=np.zeros((0, 0)),
        cube=np.arange(24.0).reshape(2, 3, 4),
    )
    scipy.io.savemat(OUT / "matv5_types.mat", zoo, do_compression=False)
    scipy.io.savemat(OUT / "matv5_types_compressed.mat", zoo, do_compression=True)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    cams, projection = projection_cases()
    tri_rig, tri_cases = triangulation_cases(cams)
    vectors = dict(
        opencv_version=cv2.__version__,
        undistort_criteria=dict(max_count=CRITERIA[1], epsilon=CRITERIA[2]),
        projection=projection,
        rodrigues=rodrigues_cases(),
        triangulation=dict(cameras=tri_rig, cases=tri_cases),
    )
    (OUT / "opencv_vectors.json").write_text(json.dumps(vectors, indent=1))
    write_mat_files(mat_cameras())
    write_type_zoo()


if __name__ == "__main__":
    main()
