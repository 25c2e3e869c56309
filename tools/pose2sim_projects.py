#!/usr/bin/env python3
"""Builds anipose-style projects of the real multi-view recordings that ship in the PyPI
package pose2sim (BSD-3-Clause; version pinned below), for trying bkind3d on real footage:

    Demo_SinglePerson  one person on a treadmill, 4 cameras (1080-1088 x 1920, 60 fps), 100 frames
    Demo_MultiPerson   the same room with two people, 4 cameras
    Demo_Batch         two trials of the first (Trial_1, Trial_2), one calibration

Each project gets `config.toml` (anipose keys; cameras named cam01..cam04),
`calibration/calibration.toml` (the demo's Qualisys `calibration/Calib.qca.txt`, converted by
`bkind3d calib convert`) and `videos-raw/<trial>/camNN.mp4`. Nothing is committed: the wheel
(51 MB) is fetched with pip from PyPI into the cache and the projects are made there.

    python3 tools/pose2sim_projects.py [--out DIR] [--bkind3d PATH]
    # default DIR: $XDG_CACHE_HOME/bkind3d/real or ~/.cache/bkind3d/real
"""

import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

VERSION = "0.10.49"
DEMOS = {
    "pose2sim-single": ("Demo_SinglePerson", {"single": "videos"}),
    "pose2sim-multi": ("Demo_MultiPerson", {"multi": "videos"}),
    "pose2sim-batch": ("Demo_Batch", {"trial1": "Trial_1/videos", "trial2": "Trial_2/videos"}),
}
CONFIG = """project = "{name}"
video_extension = "mp4"

[triangulation]
cam_regex = "(cam[0-9]+)"
"""


def cache_dir() -> pathlib.Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "bkind3d" / "real"


def wheel(into: pathlib.Path) -> pathlib.Path:
    found = sorted(into.glob(f"pose2sim-{VERSION}-*.whl"))
    if found:
        return found[0]
    pip = pathlib.Path(__file__).resolve().parent.parent / ".venv" / "bin" / "pip"
    command = [str(pip), "download"] if pip.exists() else [sys.executable, "-m", "pip", "download"]
    subprocess.run(command + [f"pose2sim=={VERSION}", "--no-deps", "-q", "-d", str(into)], check=True)
    return sorted(into.glob(f"pose2sim-{VERSION}-*.whl"))[0]


def build(archive: zipfile.ZipFile, out: pathlib.Path, name: str, bkind3d: str) -> None:
    demo, trials = DEMOS[name]
    project = out / name
    staging = out / f".{name}.partial"
    shutil.rmtree(staging, ignore_errors=True)
    (staging / "calibration").mkdir(parents=True)
    (staging / "config.toml").write_text(CONFIG.format(name=name))
    for trial, folder in trials.items():
        target = staging / "videos-raw" / trial
        target.mkdir(parents=True)
        prefix = f"Pose2Sim/{demo}/{folder}/"
        for member in archive.namelist():
            if member.startswith(prefix) and member.endswith(".mp4"):
                (target / pathlib.Path(member).name).write_bytes(archive.read(member))
    qca = staging / "calibration" / "Calib.qca.txt"
    qca.write_bytes(archive.read(f"Pose2Sim/{demo}/calibration/Calib.qca.txt"))
    subprocess.run(
        [bkind3d, "calib", "convert", str(qca), str(staging / "calibration" / "calibration.toml")],
        check=True,
    )
    shutil.rmtree(project, ignore_errors=True)
    staging.rename(project)
    print(f"{project}: {', '.join(trials)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=cache_dir())
    parser.add_argument("--bkind3d", default=shutil.which("bkind3d") or "target/release/bkind3d")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(wheel(args.out)) as archive:
        for name in DEMOS:
            build(archive, args.out, name, args.bkind3d)


if __name__ == "__main__":
    main()
