"""Checks, once, that the files `bkind3d predict --format anipose,npz,nwb,dlc3d` wrote into a
predictions folder read back with the values predicted, in the software users hand them to:

- `<session>.nwb` with pynwb + ndx-pose (keypoints, confidence, times = frame / fps, unit,
  skeleton nodes and edges, the cameras as CalibratedCamera devices, subject), pynwb's
  validator and nwbinspector (its findings are printed, not judged);
- `<folder>-dlc3d/<session>.csv` with `pandas.read_csv(path, header=[0, 1, 2], index_col=0)`;
- the folder with keypoint-MoSeq, with its defaults: `load_keypoints(folder, "anipose")` and
  `load_keypoints(folder, "nwb")`;

each compared with `<session>.npz` (numpy) and `manifest.toml`. Run with the venvs of
tools/check_exports.py and tools/check_exports_moseq.py:

    /work/scratch/export/venv/bin/python tools/check_predictions_folder.py RUN/predictions FPS
    /work/scratch/export/venv-moseq/bin/python tools/check_predictions_folder.py \
        RUN/predictions FPS --moseq

Prints what was checked; exits with an error on the first difference.
"""

import os
import sys
import tomllib

import numpy as np


def same(a, b, what):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
        sys.exit(f"DIFFERENT {what}: {a.shape} vs {b.shape}\n{a}\n{b}")


def check_nwb(path, archive, fps, manifest):
    import pynwb
    import ndx_pose  # noqa: F401  registers the ndx-pose classes
    keypoints = archive["keypoints"]
    names = [str(n) for n in archive["keypoint_names"]]
    with pynwb.NWBHDF5IO(path, "r", load_namespaces=True) as io:
        nwb = io.read()
        estimation = nwb.processing["behavior"]["PoseEstimation"]
        skeleton = nwb.processing["behavior"]["Skeletons"].skeletons["skeleton"]
        assert list(estimation.pose_estimation_series) == names, "series order"
        units = set()
        for k, name in enumerate(names):
            series = estimation.pose_estimation_series[name]
            same(series.data[:], keypoints[:, k], f"{path} {name} data")
            same(series.confidence[:], archive["confidence"][:, k], f"{path} {name} confidence")
            times = (series.timestamps[:] if series.timestamps is not None
                     else series.starting_time + np.arange(len(series.data)) / series.rate)
            same(times, archive["frames"] / fps, f"{path} {name} times")
            units.add(series.unit)
        assert [str(n) for n in skeleton.nodes[:]] == names, "skeleton nodes"
        same(skeleton.edges[:], archive["edges"], f"{path} skeleton edges")
        devices = sorted(nwb.devices)
        assert devices == sorted(manifest["cameras"]), (devices, manifest["cameras"])
        for name, device in nwb.devices.items():
            c = [str(n) for n in archive["camera_names"]].index(name)
            same(device.intrinsic_matrix[:], archive["camera_matrices"][c], f"{name} K")
            same(device.rotation_matrix[:], archive["camera_rotations"][c], f"{name} R")
            same(device.translation_vector[:], archive["camera_translations"][c], f"{name} t")
        summary = (f"{os.path.basename(path)}: {len(names)} series x {keypoints.shape[0]} "
                   f"frames equal to the npz, unit {units}, subject "
                   f"{nwb.subject.subject_id!r}, devices {devices}, "
                   f"source {estimation.source_software} {estimation.source_software_version}, "
                   f"{len(skeleton.edges[:])} edges")
    errors = [str(e) for e in pynwb.validate(path=path)]
    if errors:
        sys.exit(f"{path}: pynwb.validate: {errors}")
    from nwbinspector import inspect_nwbfile
    findings = [f"{m.importance.name}: {m.check_function_name}: {m.message}"
                for m in inspect_nwbfile(nwbfile_path=path)]
    return summary + "; pynwb.validate: no errors; nwbinspector: " + (
        "; ".join(findings) if findings else "nothing")


def check_dlc(path, archive):
    import pandas as pd
    frame = pd.read_csv(path, header=[0, 1, 2], index_col=0)
    names = [str(n) for n in archive["keypoint_names"]]
    assert list(frame.columns.get_level_values(0).unique()) == ["bkind3d"], "scorer"
    assert list(frame.columns.get_level_values(1).unique()) == names, "bodyparts"
    same(frame.index.to_numpy(), archive["frames"], f"{path} index")
    values = frame.to_numpy().reshape(len(frame), len(names), 3)
    same(values, archive["keypoints"], f"{path} values")
    return f"{path}: pandas read {frame.shape} equal to the npz"


def check_moseq(folder, archives):
    import keypoint_moseq as kpms
    lines = []
    for call in [dict(format="anipose"), dict(format="nwb")]:
        coordinates, confidences, bodyparts = kpms.load_keypoints(folder, **call)
        assert sorted(coordinates) == sorted(archives), (sorted(coordinates), sorted(archives))
        for session, archive in archives.items():
            same(coordinates[session], archive["keypoints"], f"kpms {call} {session}")
            same(confidences[session], archive["confidence"], f"kpms {call} {session} conf")
        lines.append(f"kpms.load_keypoints(folder, {call}): {sorted(coordinates)}, "
                     f"bodyparts {bodyparts}, equal to the npz")
    return lines


def main():
    folder, fps = sys.argv[1], float(sys.argv[2])
    with open(os.path.join(folder, "manifest.toml"), "rb") as f:
        manifest = tomllib.load(f)
    archives = {s: dict(np.load(os.path.join(folder, f"{s}.npz")))
                for s in manifest["sessions"]}
    if "--moseq" in sys.argv:
        for line in check_moseq(folder, archives):
            print(line)
        return
    for session, archive in archives.items():
        print(check_nwb(os.path.join(folder, f"{session}.nwb"), archive, fps, manifest))
        print(check_dlc(os.path.join(folder.rstrip(os.sep) + "-dlc3d", f"{session}.csv"),
                        archive))
    print(f"checked {len(archives)} session(s) of {folder}: ok")


if __name__ == "__main__":
    main()
