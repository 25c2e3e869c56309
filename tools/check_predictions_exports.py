"""Hands the sample predictions folders of crates/predictions (every format) to the tools
users take the keypoints further with, once, and commits what they did as fixtures for the
Rust tests (crates/predictions/tests/tools_read_exports.rs):

- anipose 1.1.24 (its own venv): `filter-3d` (`anipose.filter_3d.filter_pose` with anipose's
  default configuration), the point selection of `label-3d` (`visualize_labels`, run up to
  the video writer) and of `label-2d-proj` (`project_2d.get_projected_points`, through an
  aniposelib CameraGroup of the folder's cameras), on each pose-3d CSV as written and, for
  the record, with `_error` NaN as bkind3d wrote it before;
- keypoint-MoSeq: `kpms.load_keypoints(folder, "anipose")` (default: recursive) and
  `kpms.load_keypoints(folder, "nwb")` on the predictions folder, and the same anipose call on
  a copy with the DeepLabCut-3D CSVs where bkind3d wrote them before (`dlc3d/` inside);
- nwbinspector with DANDI's configuration (`nwbinspector PATH --config dandi`), and
  `dandi organize` (the file names DANDI gives the NWB files);
- movement: `load_poses.from_nwb_file`, `from_anipose_file`, `from_dlc_file`.

Run once, in venvs outside the repository (nothing here runs at build or test time):

    python3 -m venv /tmp/exports-anipose && /tmp/exports-anipose/bin/pip install anipose==1.1.24
    python3 -m venv /tmp/exports-nwb && /tmp/exports-nwb/bin/pip install pynwb==4.2.0 \\
        ndx-pose==0.4.0 nwbinspector==0.7.2 dandi==0.83.0 movement==0.15.0 keypoint-moseq==0.8.1
    cargo run -p bkind3d-predictions --example write_predictions_samples -- /tmp/exports-work/pred
    /tmp/exports-nwb/bin/python tools/check_predictions_exports.py /tmp/exports-work/pred \\
        --anipose-python /tmp/exports-anipose/bin/python

Writes crates/predictions/tests/fixtures/{anipose_checked.json, moseq_checked.json,
nwbinspector_checked.json, movement_checked.json}.
"""

import contextlib
import hashlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile

from check_exports import versions  # tools/, the folder of this script

FIXTURES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates",
                        "predictions", "tests", "fixtures")
SESSIONS = ["s01-d1", "S9/Walking-1"]


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def write(name, value):
    with open(os.path.join(FIXTURES, name), "w") as f:
        json.dump(value, f, indent=1)
        f.write("\n")


# ---- anipose (run in anipose's venv) ----------------------------------------------------

def anipose_part(folder):
    """What anipose's filter-3d, label-3d and label-2d-proj keep of each pose-3d CSV."""
    import sys as _sys
    import types

    import numpy as np
    import pandas as pd
    from aniposelib.cameras import Camera, CameraGroup
    from anipose import filter_3d, project_2d
    from anipose.anipose import load_config

    config = load_config(os.path.join(folder, "no-config.toml"))  # anipose's defaults

    # label-3d draws with mayavi, which is not needed to see which points it keeps: a stub
    # lets the module import, and the video writer it opens after choosing the points ends
    # the run there.
    class Reached(Exception):
        pass

    mayavi = types.ModuleType("mayavi")
    mayavi.mlab = types.ModuleType("mayavi.mlab")
    mayavi.mlab.options = types.SimpleNamespace()
    _sys.modules["mayavi"] = mayavi
    _sys.modules["mayavi.mlab"] = mayavi.mlab
    from anipose import label_videos_3d

    drawn = {}

    class Numpy:
        def __getattr__(self, name):
            return getattr(np, name)

        def percentile(self, values, *args, **kwargs):
            drawn["points"] = int(len(values))
            return np.percentile(values, *args, **kwargs)

    def writer(*args, **kwargs):
        raise Reached()

    label_videos_3d.np = Numpy()
    label_videos_3d.skvideo.io.FFmpegWriter = writer

    archive = np.load(os.path.join(folder, "s01-d1.npz"))
    cameras = []
    import cv2
    for c, name in enumerate(archive["camera_names"]):
        rvec, _ = cv2.Rodrigues(archive["camera_rotations"][c])
        cameras.append(Camera(matrix=archive["camera_matrices"][c],
                              dist=archive["camera_distortions"][c],
                              size=tuple(int(v) for v in archive["camera_sizes"][c]),
                              rvec=rvec.ravel(), tvec=archive["camera_translations"][c],
                              name=str(name)))
    group = CameraGroup(cameras)
    offsets = {str(n): (0, 0) for n in archive["camera_names"]}

    def run(csv):
        data = pd.read_csv(csv)
        bodyparts = [c[:-len("_error")] for c in data.columns if c.endswith("_error")]
        known = np.array([np.isfinite(data[f"{bp}_x"]) for bp in bodyparts])
        with tempfile.TemporaryDirectory() as scratch:
            out = os.path.join(scratch, "filtered.csv")
            with contextlib.redirect_stdout(io.StringIO()):
                filter_3d.filter_pose(config, csv, out)
            filtered = pd.read_csv(out)
        kept = np.array([np.isfinite(filtered[f"{bp}_x"]) for bp in bodyparts])
        moved = max(float(np.nanmax(np.abs(filtered[f"{bp}_{v}"] - data[f"{bp}_{v}"])))
                    if (known[i] & kept[i]).any() else 0.0
                    for i, bp in enumerate(bodyparts) for v in "xyz")
        drawn.clear()
        printed = io.StringIO()
        try:
            with contextlib.redirect_stdout(printed):
                label_videos_3d.visualize_labels(config, csv, os.devnull)
        except Reached:
            pass
        _, projected, _ = project_2d.get_projected_points(config, csv, group, offsets)
        projected_known = np.isfinite(projected[..., 0])
        return {
            "points": int(known.size),
            "known": int(known.sum()),
            "filter_3d_kept": int((known & kept).sum()),
            "filter_3d_kept_share": float((known & kept).sum() / known.sum()),
            "filter_3d_max_move": moved,
            "label_3d_points": drawn.get("points", 0),
            "label_3d_printed": printed.getvalue().strip(),
            "label_2d_proj_points": int(projected_known.sum()),
            "label_2d_proj_share": float(projected_known.sum() / (known.sum() * len(cameras))),
        }

    found = {"versions": versions(["anipose", "aniposelib", "numpy", "pandas", "scipy"]),
             "config": {"filter3d": config["filter3d"],
                        "triangulation_optim": config["triangulation"]["optim"]},
             "calls": {
                 "filter-3d": "anipose.filter_3d.filter_pose(load_config(None-file), csv, out)",
                 "label-3d": "anipose.label_videos_3d.visualize_labels(config, csv, out): "
                             "the points it draws",
                 "label-2d-proj": "anipose.project_2d.get_projected_points(config, csv, "
                                  "CameraGroup, offsets)"},
             "sessions": {}}
    for session in SESSIONS:
        csv = os.path.join(folder, session + ".csv")
        before = os.path.join(tempfile.mkdtemp(), "before.csv")
        data = pd.read_csv(csv)
        for column in [c for c in data.columns if c.endswith("_error")]:
            data[column] = np.nan
        data.to_csv(before, index=False)
        found["sessions"][session] = {"csv_sha256": sha256(csv), "as_written": run(csv),
                                      "with_error_nan_as_before": run(before)}
    json.dump(found, sys.stdout)


# ---- keypoint-MoSeq ----------------------------------------------------------------------

def moseq_part(folder):
    import keypoint_moseq as kpms
    import numpy as np

    def load(path, fmt):
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            coordinates, confidences, bodyparts = kpms.load_keypoints(path, fmt)
        return {
            "bodyparts": list(bodyparts),
            "coordinates_shape": {k: list(v.shape) for k, v in sorted(coordinates.items())},
            "confidences_shape": {k: list(v.shape) for k, v in sorted(confidences.items())},
            "nan_coordinates": {k: int(np.isnan(v).any(axis=-1).sum())
                                for k, v in sorted(coordinates.items())},
        }

    found = {"versions": versions(["keypoint-moseq", "jax", "pynwb", "ndx-pose", "pandas"]),
             "listing": sorted(os.path.relpath(os.path.join(r, f), folder)
                               for r, _, fs in os.walk(folder) for f in fs),
             "anipose": dict(call="kpms.load_keypoints(predictions, 'anipose')",
                             **load(folder, "anipose")),
             "nwb": dict(call="kpms.load_keypoints(predictions, 'nwb')", **load(folder, "nwb"))}
    with tempfile.TemporaryDirectory() as scratch:
        old = os.path.join(scratch, "predictions")
        shutil.copytree(folder, old)
        shutil.copytree(folder + "-dlc3d", os.path.join(old, "dlc3d"))
        try:
            load(old, "anipose")
            found["before_dlc3d_inside"] = {"ok": True}
        except Exception as e:  # what the earlier layout did
            found["before_dlc3d_inside"] = {"ok": False, "error": f"{type(e).__name__}: {e}"}
    return found


# ---- nwbinspector and dandi ---------------------------------------------------------------

def inspector_part(folders):
    from nwbinspector import inspect_nwbfile, load_config
    found = {"versions": versions(["nwbinspector", "dandi", "pynwb", "ndx-pose"]),
             "call": "nwbinspector PATH --config dandi "
                     "(inspect_nwbfile(nwbfile_path=PATH, config=load_config('dandi')))",
             "files": {}, "dandi_organize": {}}
    for label, folder in folders.items():
        for session in SESSIONS:
            path = os.path.join(folder, session + ".nwb")
            findings = sorted(f"{m.importance.name} {m.check_function_name} {m.location}: "
                              f"{m.message}"
                              for m in inspect_nwbfile(nwbfile_path=path,
                                                       config=load_config("dandi")))
            found["files"][f"{label}/{session}.nwb"] = findings
        with tempfile.TemporaryDirectory() as scratch:
            dandiset = os.path.join(scratch, "000000")
            os.makedirs(dandiset)
            with open(os.path.join(dandiset, "dandiset.yaml"), "w") as f:
                f.write("identifier: DANDI:000000\nname: bkind3d sample\n")
            files = [os.path.join(folder, s + ".nwb") for s in SESSIONS]
            run = subprocess.run([os.path.join(os.path.dirname(sys.executable), "dandi"),
                                  "organize", "-d", dandiset, "--files-mode", "copy",
                                  "--required-field", "subject_id", *files],
                                 capture_output=True, text=True)
            organized = sorted(os.path.relpath(os.path.join(r, f), dandiset)
                               for r, _, fs in os.walk(dandiset) for f in fs
                               if f.endswith(".nwb"))
            found["dandi_organize"][label] = {
                "call": "dandi organize -d DANDISET --files-mode copy *.nwb",
                "returncode": run.returncode, "files": organized}
    return found


# ---- movement ---------------------------------------------------------------------------

def movement_part(folder):
    from movement.io import load_poses

    def summary(ds):
        return {"dims": {k: int(v) for k, v in ds.sizes.items()},
                "individuals": [str(i) for i in ds.individuals.values],
                "keypoints": [str(k) for k in ds.keypoints.values],
                "fps": float(ds.attrs["fps"]) if ds.attrs.get("fps") is not None else None,
                "source_software": ds.attrs.get("source_software")}

    found = {"versions": versions(["movement", "pynwb", "ndx-pose", "pandas"]), "sessions": {}}
    for session in SESSIONS:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            found["sessions"][session] = {
                "from_nwb_file": summary(load_poses.from_nwb_file(
                    os.path.join(folder, session + ".nwb"))),
                "from_anipose_file": summary(load_poses.from_anipose_file(
                    os.path.join(folder, session + ".csv"), fps=30)),
                "from_dlc_file": summary(load_poses.from_dlc_file(
                    os.path.join(folder + "-dlc3d", session + ".csv"), fps=30)),
            }
    return found


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--anipose-part":
        anipose_part(sys.argv[2])
        return
    root = os.path.abspath(sys.argv[1])
    anipose_python = sys.argv[sys.argv.index("--anipose-python") + 1]
    plain = os.path.join(root, "plain", "predictions")
    described = os.path.join(root, "described", "predictions")
    child = subprocess.run([anipose_python, os.path.abspath(__file__), "--anipose-part", plain],
                           capture_output=True, text=True)
    if child.returncode != 0:
        sys.exit(f"anipose failed:\n{child.stderr}")
    anipose = json.loads(child.stdout)
    moseq = moseq_part(plain)
    inspector = inspector_part({"plain": plain, "described": described})
    movement = movement_part(plain)
    os.makedirs(FIXTURES, exist_ok=True)
    write("anipose_checked.json", anipose)
    write("moseq_checked.json", moseq)
    write("nwbinspector_checked.json", inspector)
    write("movement_checked.json", movement)
    for session, checked in anipose["sessions"].items():
        print(f"anipose {session}: {checked['as_written']}\n"
              f"   before (error NaN): {checked['with_error_nan_as_before']}")
    print("keypoint-MoSeq anipose:", moseq["anipose"]["coordinates_shape"],
          "nwb:", moseq["nwb"]["coordinates_shape"],
          "before:", moseq["before_dlc3d_inside"])
    for name, findings in inspector["files"].items():
        print(f"nwbinspector --config dandi {name}: {len(findings)}")
        for finding in findings:
            print("   ", finding)
    print("dandi organize:", inspector["dandi_organize"])
    print("movement:", json.dumps(movement["sessions"]["s01-d1"]["from_nwb_file"]))


if __name__ == "__main__":
    main()
