"""Checks, once, that keypoint-MoSeq loads bkind3d's outputs, and commits what it loaded as
fixtures for the Rust tests (tests/moseq.rs):

- the anipose pose-3d CSV (`pose::write_pose3d_csv`) with `load_keypoints(path, "anipose")`;
- the NWB file (`export::write_nwb`) with `load_keypoints(path, "nwb")`, and
  `setup_project(..., nwb_file=path)`, which takes the bodyparts (and skeleton) from it;
- then `format_data`, the first modelling step, on both.

A user loads them with
    import keypoint_moseq as kpms
    coordinates, confidences, bodyparts = kpms.load_keypoints("run/predictions", "anipose")
or `kpms.load_keypoints("session.nwb", "nwb")`.

    python3 -m venv /work/scratch/export/venv-moseq
    /work/scratch/export/venv-moseq/bin/pip install keypoint-moseq==0.8.1
    cargo run -p bkind3d-export --example write_export_samples -- /work/scratch/export/samples
    /work/scratch/export/venv-moseq/bin/python tools/check_exports_moseq.py \
        /work/scratch/export/samples

Writes crates/export/tests/fixtures/{moseq_checked.json, pose3d.csv}; ends with an error,
writing nothing, when what keypoint-MoSeq loaded differs from `expected.json`.
"""

import hashlib
import json
import math
import os
import shutil
import sys
import tempfile
import traceback
from importlib import metadata

FIXTURES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates", "export",
                        "tests", "fixtures")


def number(value):
    value = float(value)
    if math.isnan(value):
        return None
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return value


def numbers(array):
    import numpy as np
    array = np.asarray(array)
    if array.ndim == 0:
        return number(array)
    return [numbers(a) for a in array]


def versions():
    found = {"python": sys.version.split()[0]}
    for name in ["keypoint-moseq", "jax-moseq", "jax", "jaxlib", "pynwb", "hdmf", "ndx-pose",
                 "pandas", "numpy", "h5py"]:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


def load(kpms, path, format):
    coordinates, confidences, bodyparts = kpms.load_keypoints(path, format)
    return {
        "call": f"kpms.load_keypoints({os.path.basename(path)!r}, {format!r})",
        "names": sorted(coordinates),
        "bodyparts": list(bodyparts),
        "coordinates": {k: numbers(v) for k, v in coordinates.items()},
        "coordinates_shape": {k: list(v.shape) for k, v in coordinates.items()},
        "confidences": {k: numbers(v) for k, v in confidences.items()},
    }, coordinates, confidences


def format_data(kpms, project, coordinates, confidences):
    """The first modelling step on what was loaded; records shapes, or the error."""
    try:
        config = kpms.load_config(project)
        data, metadata_ = kpms.format_data(coordinates, confidences, **config)
        return {"ok": True, "Y_shape": list(data["Y"].shape),
                "mask_shape": list(data["mask"].shape),
                "conf_shape": list(data["conf"].shape)}
    except Exception:
        return {"ok": False, "error": traceback.format_exc().splitlines()[-1]}


def main():
    folder = os.path.abspath(sys.argv[1] if len(sys.argv) > 1
                             else "/work/scratch/export/samples")
    with open(os.path.join(folder, "expected.json")) as f:
        expected = json.load(f)
    import keypoint_moseq as kpms

    csv = os.path.join(folder, "sample_pose3d.csv")
    nwb = os.path.join(folder, "sample.nwb")
    anipose, csv_coordinates, csv_confidences = load(kpms, csv, "anipose")
    from_nwb, nwb_coordinates, nwb_confidences = load(kpms, nwb, "nwb")

    problems = []
    want = {"bodyparts": expected["keypoints"], "coordinates": expected["positions"],
            "confidences": expected["confidence"]}
    for label, got, name in [("anipose", anipose, "sample_pose3d"), ("nwb", from_nwb, "sample")]:
        if got["names"] != [name]:
            problems.append(f"{label}: loaded {got['names']}, not [{name!r}]")
            continue
        for key in ["bodyparts"]:
            if got[key] != want[key]:
                problems.append(f"{label}: {key} {got[key]} != {want[key]}")
        if got["coordinates"][name] != want["coordinates"]:
            problems.append(f"{label}: coordinates differ:\n{got['coordinates'][name]}")
        if got["confidences"][name] != want["confidences"]:
            problems.append(f"{label}: confidences differ:\n{got['confidences'][name]}")

    with tempfile.TemporaryDirectory() as scratch:
        project = os.path.join(scratch, "project")
        kpms.setup_project(project, nwb_file=nwb)
        # keypoint-MoSeq 0.8.1 takes the skeleton from `PoseEstimation.edges`, a field of
        # ndx-pose < 0.2 (now `PoseEstimation.skeleton.edges`): with ndx-pose 0.4.0 it keeps
        # its placeholder skeleton (BODYPART1, ...), which fails its own config check, so the
        # config is read unchecked here and the skeleton set as a user would.
        config = kpms.load_config(project, check_if_valid=False, build_indexes=False)
        setup = {
            "call": "kpms.setup_project(project, nwb_file='sample.nwb')",
            "bodyparts": config["bodyparts"],
            "use_bodyparts": config["use_bodyparts"],
            "skeleton": config.get("skeleton"),
        }
        setup["skeleton_taken_from_nwb"] = all(
            a in expected["keypoints"] and b in expected["keypoints"]
            for a, b in setup["skeleton"] or [])
        if setup["bodyparts"] != expected["keypoints"]:
            problems.append(f"setup_project: bodyparts {setup['bodyparts']}")
        names = expected["keypoints"]
        edges = expected["nwb"]["sample.nwb"]["pose_estimation"]["edges"]
        skeleton = [[names[a], names[b]] for a, b in edges]
        kpms.update_config(project, skeleton=skeleton, anterior_bodyparts=[names[0]],
                           posterior_bodyparts=[names[-1]])
        setup["then"] = (f"kpms.update_config(project, skeleton={skeleton!r}, "
                         f"anterior_bodyparts={[names[0]]!r}, "
                         f"posterior_bodyparts={[names[-1]]!r})")
        formatted = {
            "anipose": format_data(kpms, project, csv_coordinates, csv_confidences),
            "nwb": format_data(kpms, project, nwb_coordinates, nwb_confidences),
        }

    if problems:
        print("\n".join(problems))
        sys.exit(1)
    with open(csv, "rb") as f:
        csv_bytes = f.read()
    checked = {
        "versions": versions(),
        "anipose_csv_sha256": hashlib.sha256(csv_bytes).hexdigest(),
        "anipose": anipose,
        "nwb": from_nwb,
        "setup_project": setup,
        "format_data": formatted,
    }
    os.makedirs(FIXTURES, exist_ok=True)
    with open(os.path.join(FIXTURES, "moseq_checked.json"), "w") as f:
        json.dump(checked, f, indent=1)
        f.write("\n")
    shutil.copy(csv, os.path.join(FIXTURES, "pose3d.csv"))
    print("anipose CSV and NWB loaded as expected:", anipose["coordinates_shape"],
          from_nwb["coordinates_shape"])
    print("setup_project:", setup)
    print("format_data:", formatted)
    print("versions:", json.dumps(checked["versions"]))


if __name__ == "__main__":
    main()
