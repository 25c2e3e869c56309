"""Checks crates/export's files with the software users read them with, once, and commits
what that software read as fixtures for the Rust tests (tests/nwb.rs, tests/dlc.rs):

- the NWB files (`export::write_nwb`) with pynwb, with ndx-pose imported and without it
  (ndx-pose blocked from import, so that only the specifications cached in the file
  describe its types), and with pynwb's validator (`pynwb.validate` and `pynwb-validate`);
  nwbinspector's best-practice findings are recorded (informational);
- the DeepLabCut-3D CSV (`export::write_dlc3d_csv`) with pandas,
  `pd.read_csv(path, header=[0, 1, 2], index_col=0)`, and pandas' own `to_csv` of what it
  read (DeepLabCut writes its 3D CSV with `df_3d.to_csv`), which must give the same bytes.

Each value read is compared with `expected.json` (what the Rust side meant to write); any
difference, a validator error or a read failure ends the script with an error, writing no
fixture.

    python3 -m venv /work/scratch/export/venv
    /work/scratch/export/venv/bin/pip install pynwb==4.2.0 hdmf==6.2.0 ndx-pose==0.4.0 \
        pandas==3.1.2 nwbinspector==0.7.2 dandi==0.83.0
    cargo run -p bkind3d-export --example write_export_samples -- /work/scratch/export/samples
    /work/scratch/export/venv/bin/python tools/check_exports.py /work/scratch/export/samples

Writes crates/export/tests/fixtures/{nwb_checked.json, dlc3d_checked.json, dlc3d.csv}.
"""

import builtins
import io
import json
import math
import os
import shutil
import subprocess
import sys
from importlib import metadata

FIXTURES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates", "export",
                        "tests", "fixtures")
NWB_FILES = ["sample.nwb", "sample_one_camera.nwb", "sample_regular.nwb"]  # sample_many_keypoints.nwb: validated only


def number(value):
    """A float as the fixtures hold it: NaN as null, infinities as strings."""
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


def text(value):
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


NWB_PACKAGES = ["pynwb", "hdmf", "ndx-pose", "h5py", "numpy", "pandas", "nwbinspector", "dandi"]


def versions(names=NWB_PACKAGES):
    """Python's version and that of each package of `names` installed."""
    found = {"python": sys.version.split()[0]}
    for name in names:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return found


def read_nwb(path, generic):
    """What pynwb reads from `path`, in the layout of the Rust tests' `expected_nwb`.

    `generic`: ndx-pose is not imported (and cannot be); pynwb builds the ndx-pose classes from
    the specifications cached in the file, where field names of nested attributes differ
    (`confidence__definition`, `source_software__version`).
    """
    import pynwb
    if not generic:
        import ndx_pose  # noqa: F401  registers the ndx-pose classes
    with pynwb.NWBHDF5IO(path, "r", load_namespaces=True) as nwb_io:
        nwb = nwb_io.read()
        behavior = nwb.processing["behavior"]
        estimation = behavior["PoseEstimation"]
        skeletons = behavior["Skeletons"]
        skeleton = skeletons.skeletons["skeleton"]

        def field(obj, name, generic_name):
            return getattr(obj, generic_name if generic else name)

        series = {}
        for name, s in estimation.pose_estimation_series.items():
            series[name] = {
                "data": numbers(s.data[:]),
                "unit": s.unit,
                "reference_frame": s.reference_frame,
                "confidence": numbers(s.confidence[:]),
                "confidence_definition": field(s, "confidence_definition",
                                               "confidence__definition"),
                "timestamps": numbers(s.timestamps[:]) if s.timestamps is not None else None,
                "starting_time": number(s.starting_time) if s.timestamps is None else None,
                "rate": number(s.rate) if s.rate is not None else None,
                "conversion": float(s.conversion),
                "offset": float(s.offset),
                "resolution": float(s.resolution),
                "comments": s.comments,
            }
        devices = {}
        for name, device in nwb.devices.items():
            if type(device).__name__ == "Device":
                devices[name] = {"neurodata_type": "Device", "description": device.description}
                continue
            devices[name] = {
                "neurodata_type": type(device).__name__,
                "description": device.description,
                "intrinsic_matrix": numbers(device.intrinsic_matrix[:]),
                "rotation_matrix": numbers(device.rotation_matrix[:]),
                "translation_vector": numbers(device.translation_vector[:]),
                "distortion_coefficients": numbers(device.distortion_coefficients[:]),
            }
        device = estimation.device if not generic else getattr(estimation, "device", None)
        if generic and device is None:
            # the generated class names the link after the spec's link name, "device"
            device = estimation.fields.get("device")
        read = {
            "identifier": nwb.identifier,
            "session_description": nwb.session_description,
            "session_id": nwb.session_id,
            "experimenter": list(nwb.experimenter) if nwb.experimenter is not None else [],
            "institution": nwb.institution,
            "lab": nwb.lab,
            "experiment_description": nwb.experiment_description,
            "keywords": [text(k) for k in nwb.keywords[:]] if nwb.keywords is not None else [],
            "notes": nwb.notes,
            "session_start_time": nwb.session_start_time.isoformat(),
            "timestamps_reference_time": nwb.timestamps_reference_time.isoformat(),
            "subject": {
                "subject_id": nwb.subject.subject_id,
                "species": nwb.subject.species,
                "sex": nwb.subject.sex,
                "age": nwb.subject.age,
                "age_reference": nwb.subject.age__reference if nwb.subject.age is not None
                else None,
                "description": nwb.subject.description,
            },
            "devices": devices,
            "pose_estimation": {
                "description": estimation.description,
                "scorer": estimation.scorer,
                "source_software": estimation.source_software,
                "source_software_version": field(estimation, "source_software_version",
                                                 "source_software__version"),
                "skeleton": estimation.skeleton.name,
                "skeleton_subject": skeleton.subject.name if skeleton.subject is not None
                else None,
                "device": device.name if device is not None else None,
                "nodes": [text(n) for n in skeleton.nodes[:]],
                "edges": [[int(a), int(b)] for a, b in skeleton.edges[:]],
                "series_order": list(estimation.pose_estimation_series.keys()),
                "series": series,
            },
        }
        checks = {
            "file_create_date": [d.isoformat() for d in nwb.file_create_date],
            "classes": {
                "PoseEstimation": type(estimation).__module__ + "." + type(estimation).__name__,
                "PoseEstimationSeries": type(next(iter(
                    estimation.pose_estimation_series.values()))).__module__,
                "Skeleton": type(skeleton).__module__ + "." + type(skeleton).__name__,
            },
            "skeleton_is_linked_object": estimation.skeleton is skeleton,
            "skeleton_subject_is_file_subject": skeleton.subject is nwb.subject,
            "edges_dtype": str(skeleton.edges[:].dtype),
            "data_dtype": str(next(iter(estimation.pose_estimation_series.values())).data.dtype),
            "object_ids_unique": len({o.object_id for o in nwb.objects.values()})
            == len(nwb.objects),
            "typed_objects": sorted(type(o).__name__ for o in nwb.objects.values()),
        }
    return read, checks


def structure(path):
    """Every object, link and attribute, one line each, as the Rust tests' `structure`."""
    import h5py

    def type_name(dtype):
        string = h5py.check_string_dtype(dtype)
        if string is not None:
            return "utf8" if string.encoding == "utf-8" else "ascii"
        if h5py.check_ref_dtype(dtype) is not None:
            return "reference"
        return str(dtype)

    def shape(s):
        return "[" + ", ".join(str(n) for n in s) + "]"

    lines = []

    def attributes(obj, at):
        for name in obj.attrs:
            attr = obj.attrs.get_id(name)
            lines.append(f"{at} @{name} {type_name(attr.dtype)} {shape(attr.shape)}")

    def walk(group, prefix):
        for name in group:
            path = f"{prefix}/{name}"
            link = group.get(name, getlink=True)
            if isinstance(link, h5py.SoftLink):
                lines.append(f"{path} -> {link.path}")
                continue
            obj = group[name]
            if isinstance(obj, h5py.Group):
                lines.append(f"{path} group")
                attributes(obj, path)
                walk(obj, path)
            else:
                lines.append(f"{path} dataset {type_name(obj.dtype)} {shape(obj.shape)}")
                attributes(obj, path)

    with h5py.File(path, "r") as f:
        attributes(f, "/")
        walk(f, "")
        specloc = f[f.attrs[".specloc"]].name
    return sorted(lines), specloc


def validate(path):
    import pynwb
    errors = [str(e) for e in pynwb.validate(path=path)]
    cli = shutil.which("pynwb-validate", path=os.path.dirname(sys.executable))
    run = subprocess.run([cli, path], capture_output=True, text=True)
    return {
        "errors": errors,
        "cli": "pynwb-validate " + os.path.basename(path),
        "cli_returncode": run.returncode,
        "cli_output": (run.stdout + run.stderr).replace(os.path.dirname(path) + os.sep, ""),
    }


def inspect(path, config=None):
    """nwbinspector's findings, with its default configuration or a named one ("dandi": the
    importance DANDI gives each check, as `nwbinspector PATH --config dandi` reports them)."""
    try:
        from nwbinspector import inspect_nwbfile, load_config
    except ImportError:
        return None
    kwargs = {"config": load_config(config)} if config else {}
    return sorted(f"{m.importance.name} {m.check_function_name} {m.location}: {m.message}"
                  for m in inspect_nwbfile(nwbfile_path=path, **kwargs))


def differences(expected, got, where=""):
    """Paths at which two JSON values differ (floats exactly; null matches null)."""
    if isinstance(expected, dict) and isinstance(got, dict):
        found = []
        for key in sorted(set(expected) | set(got)):
            if key not in expected or key not in got:
                found.append(f"{where}/{key}: only in {'read' if key in got else 'expected'}")
            else:
                found += differences(expected[key], got[key], f"{where}/{key}")
        return found
    if isinstance(expected, list) and isinstance(got, list):
        if len(expected) != len(got):
            return [f"{where}: {len(expected)} items expected, {len(got)} read"]
        found = []
        for i, (e, g) in enumerate(zip(expected, got)):
            found += differences(e, g, f"{where}[{i}]")
        return found
    if expected != got or type(expected) is not type(got) and not (
            isinstance(expected, (int, float)) and isinstance(got, (int, float))):
        return [f"{where}: expected {expected!r}, read {got!r}"]
    return []


def check_dlc(folder, expected):
    import numpy as np
    import pandas as pd
    path = os.path.join(folder, "sample_dlc3d.csv")
    df = pd.read_csv(path, header=[0, 1, 2], index_col=0)
    keypoints = expected["keypoints"]
    columns = [[expected["dlc_scorer"], k, c] for k in keypoints for c in "xyz"]
    read = {
        "column_names": list(df.columns.names),
        "columns": [list(c) for c in df.columns],
        "index_name": df.index.name,
        "index": [int(i) for i in df.index],
        "index_dtype": str(df.index.dtype),
        "dtypes": sorted({str(d) for d in df.dtypes}),
        "values": numbers(df.to_numpy()),
    }
    want = {
        "column_names": ["scorer", "bodyparts", "coords"],
        "columns": columns,
        "index_name": None,
        "index": expected["frames"],
        "index_dtype": "int64",
        "dtypes": ["float64"],
        "values": [[v for p in row for v in p] for row in expected["positions"]],
    }
    problems = differences(want, read, "dlc")
    # DeepLabCut writes its 3D CSV with DataFrame.to_csv: the same frame through pandas
    # must give the same bytes.
    rebuilt = pd.DataFrame(
        np.asarray(df.to_numpy(), dtype=float),
        columns=pd.MultiIndex.from_tuples([tuple(c) for c in columns],
                                          names=["scorer", "bodyparts", "coords"]),
        index=list(df.index),
    )
    buffer = io.StringIO()
    rebuilt.to_csv(buffer)
    with open(path, "r", newline="") as f:
        ours = f.read()
    identical = buffer.getvalue() == ours
    if not identical:
        problems.append("dlc: pandas' to_csv of the same DataFrame differs from our file:\n"
                        + buffer.getvalue())
    # a column accessor users write: df[scorer][bodypart]["x"]
    nose_x = numbers(df[expected["dlc_scorer"]][keypoints[0]]["x"].to_numpy())
    if nose_x != [row[0][0] for row in expected["positions"]]:
        problems.append("dlc: df[scorer][bodypart]['x'] differs")
    read["to_csv_identical"] = identical
    read["read_call"] = "pd.read_csv(path, header=[0, 1, 2], index_col=0)"
    # how pandas (Python's repr) writes floats, for the Rust writer's own formatting
    rng = np.random.default_rng(3)
    values = [0.1 + 0.2, 1e-5, 1e-4, 1e15, 1e16, -0.0, 5e-324, 1.7976931348623157e308]
    values += list(rng.normal(0, 1, 50) * 10.0 ** rng.integers(-12, 20, 50))
    values += list(rng.integers(-10**6, 10**6, 20) / 8.0)
    frame = pd.DataFrame({"v": values})
    read["float_reprs"] = frame.to_csv(index=False).splitlines()[1:]
    if read["float_reprs"] != [repr(float(v)) for v in values]:
        problems.append("pandas does not write floats as repr")
    return read, ours, problems


def generic_main(path):
    """Child process: ndx-pose cannot be imported; prints what pynwb read as JSON."""
    real_import = builtins.__import__

    def blocked(name, *args, **kwargs):
        if name == "ndx_pose" or name.startswith("ndx_pose."):
            raise ImportError("ndx_pose is blocked for this check")
        return real_import(name, *args, **kwargs)

    builtins.__import__ = blocked
    sys.modules["ndx_pose"] = None
    read, checks = read_nwb(path, generic=True)
    checks["ndx_pose_imported"] = any(m.startswith("ndx_pose") and sys.modules[m] is not None
                                      for m in sys.modules)
    json.dump({"read": read, "checks": checks}, sys.stdout)


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--generic":
        generic_main(sys.argv[2])
        return
    folder = os.path.abspath(sys.argv[1] if len(sys.argv) > 1
                             else "/work/scratch/export/samples")
    with open(os.path.join(folder, "expected.json")) as f:
        expected = json.load(f)
    problems = []
    checked = {"versions": versions(), "files": {}}
    for name in NWB_FILES:
        path = os.path.join(folder, name)
        read, checks = read_nwb(path, generic=False)
        problems += differences(expected["nwb"][name], read, f"{name} (ndx-pose)")
        child = subprocess.run([sys.executable, os.path.abspath(__file__), "--generic", path],
                               capture_output=True, text=True)
        if child.returncode != 0:
            problems.append(f"{name}: reading without ndx-pose failed:\n{child.stderr}")
            generic = {"read": None, "checks": None}
        else:
            generic = json.loads(child.stdout)
            problems += differences(expected["nwb"][name], generic["read"],
                                    f"{name} (without ndx-pose)")
            if generic["checks"]["ndx_pose_imported"]:
                problems.append(f"{name}: ndx_pose was imported in the generic read")
        validation = validate(path)
        if validation["errors"] or validation["cli_returncode"] != 0:
            problems.append(f"{name}: validator: {validation}")
        lines, specloc = structure(path)
        for flag in ["skeleton_is_linked_object", "skeleton_subject_is_file_subject",
                     "object_ids_unique"]:
            if not checks[flag]:
                problems.append(f"{name}: {flag} is false")
        checked["files"][name] = {
            "read_with_ndx_pose": read,
            "checks_with_ndx_pose": checks,
            "read_without_ndx_pose_equal": generic["read"] == read,
            "checks_without_ndx_pose": generic["checks"],
            "validation": validation,
            "nwbinspector": inspect(path),
            "nwbinspector_dandi": inspect(path, "dandi"),
            "specloc": specloc,
            "structure": lines,
        }
        if generic["read"] != read:
            checked["files"][name]["read_without_ndx_pose"] = generic["read"]
    many = os.path.join(folder, "sample_many_keypoints.nwb")
    many_validation = validate(many)
    if many_validation["errors"] or many_validation["cli_returncode"] != 0:
        problems.append(f"sample_many_keypoints.nwb: validator: {many_validation}")
    many_read, many_checks = read_nwb(many, generic=False)
    checked["many_keypoints"] = {
        "file": "sample_many_keypoints.nwb",
        "validation": many_validation,
        "nodes": len(many_read["pose_estimation"]["nodes"]),
        "series": len(many_read["pose_estimation"]["series"]),
        "edges": many_read["pose_estimation"]["edges"],
        "edges_dtype": many_checks["edges_dtype"],
    }
    if checked["many_keypoints"]["edges"] != expected["many_keypoints"]["edges"] or \
            checked["many_keypoints"]["nodes"] != expected["many_keypoints"]["keypoints"]:
        problems.append(f"sample_many_keypoints.nwb: read {checked['many_keypoints']}")
    dlc, dlc_text, dlc_problems = check_dlc(folder, expected)
    problems += dlc_problems
    if problems:
        print("\n".join(problems))
        sys.exit(1)
    os.makedirs(FIXTURES, exist_ok=True)
    with open(os.path.join(FIXTURES, "nwb_checked.json"), "w") as f:
        json.dump(checked, f, indent=1)
        f.write("\n")
    with open(os.path.join(FIXTURES, "dlc3d_checked.json"), "w") as f:
        json.dump({"versions": versions(), "read": dlc}, f, indent=1)
        f.write("\n")
    with open(os.path.join(FIXTURES, "dlc3d.csv"), "w", newline="") as f:
        f.write(dlc_text)
    for name in NWB_FILES:
        v = checked["files"][name]["validation"]
        print(f"{name}: read back equal with and without ndx-pose; validator: "
              f"{len(v['errors'])} errors; {v['cli_output'].strip()}")
        for finding in checked["files"][name]["nwbinspector"] or []:
            print("   nwbinspector:", finding)
        for finding in checked["files"][name]["nwbinspector_dandi"] or []:
            print("   nwbinspector --config dandi:", finding)
    print(f"sample_dlc3d.csv: pandas read it back equal; to_csv identical: "
          f"{dlc['to_csv_identical']}")
    print("versions:", json.dumps(checked["versions"]))


if __name__ == "__main__":
    main()
