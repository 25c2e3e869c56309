"""Writes the NWB namespace specifications that crates/export embeds in every NWB file it
writes (under /specifications, as pynwb's `cache_spec` does), taken from pynwb itself.

The texts are the JSON that pynwb stores in a file it writes: a small NWB file with one
ndx-pose object is written with pynwb + ndx-pose, and each dataset under
/specifications/<namespace>/<version>/ is copied byte for byte to
crates/export/specs/<namespace>/<version>/<name>.json. The licence files shipped in the
same wheels are copied beside them, and specs/versions.json records the package versions.

Run once in a venv outside the repository (nothing here runs at build or test time):
    python3 -m venv /work/scratch/export/venv
    /work/scratch/export/venv/bin/pip install pynwb==4.2.0 hdmf==6.2.0 ndx-pose==0.4.0 pandas
    /work/scratch/export/venv/bin/python tools/gen_export_fixtures.py
Then check the results with tools/check_exports.py.
"""

import datetime
import json
import os
import shutil
import sys
import tempfile
from importlib import metadata

import h5py
import hdmf
import ndx_pose
import numpy as np
import pynwb
from ndx_pose import PoseEstimation, PoseEstimationSeries, Skeleton, Skeletons

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates", "export")
SPECS = os.path.join(ROOT, "specs")


def write_reference(path):
    """A minimal NWB file that uses ndx-pose, so pynwb caches all four namespaces."""
    nwb = pynwb.NWBFile(
        session_description="reference",
        identifier="reference",
        session_start_time=datetime.datetime(2024, 1, 1, tzinfo=datetime.timezone.utc),
    )
    skeleton = Skeleton(name="skeleton", nodes=["a"], edges=np.zeros((0, 2), dtype="uint8"))
    series = PoseEstimationSeries(
        name="a", data=np.zeros((1, 3)), unit="mm", reference_frame="world", timestamps=[0.0]
    )
    behavior = nwb.create_processing_module(name="behavior", description="behaviour")
    behavior.add(Skeletons(skeletons=[skeleton]))
    behavior.add(PoseEstimation(pose_estimation_series=[series], skeleton=skeleton))
    with pynwb.NWBHDF5IO(path, "w") as io:
        io.write(nwb)


def main():
    with tempfile.TemporaryDirectory() as scratch:
        reference = os.path.join(scratch, "reference.nwb")
        write_reference(reference)
        if os.path.isdir(SPECS):
            for entry in os.listdir(SPECS):
                full = os.path.join(SPECS, entry)
                if os.path.isdir(full):
                    shutil.rmtree(full)
        written = []
        with h5py.File(reference, "r") as f:
            for namespace, versions in f["specifications"].items():
                for version, sources in versions.items():
                    folder = os.path.join(SPECS, namespace, version)
                    os.makedirs(folder, exist_ok=True)
                    for name, dataset in sources.items():
                        text = dataset[()]
                        text = text.decode("utf-8") if isinstance(text, bytes) else text
                        json.loads(text)  # it is JSON, as readers expect
                        with open(os.path.join(folder, name + ".json"), "w", encoding="utf-8") as out:
                            out.write(text)
                        written.append(f"{namespace}/{version}/{name}")
    site = os.path.dirname(pynwb.__file__)
    shutil.copy(os.path.join(site, "nwb-schema", "license.txt"),
                os.path.join(SPECS, "LICENSE-nwb-schema.txt"))
    shutil.copy(os.path.join(os.path.dirname(hdmf.__file__), "common", "hdmf-common-schema",
                             "license.txt"),
                os.path.join(SPECS, "LICENSE-hdmf-common-schema.txt"))
    pose_licence = [f for f in metadata.distribution("ndx-pose").files
                    if f.name.upper().startswith("LICENSE")]
    shutil.copy(pose_licence[0].locate(), os.path.join(SPECS, "LICENSE-ndx-pose.txt"))
    versions = {
        "python": sys.version.split()[0],
        "pynwb": pynwb.__version__,
        "hdmf": hdmf.__version__,
        "ndx-pose": metadata.version("ndx-pose"),
        "h5py": h5py.__version__,
        "specifications": written,
    }
    with open(os.path.join(SPECS, "versions.json"), "w") as out:
        json.dump(versions, out, indent=1)
        out.write("\n")
    print("\n".join(written))


if __name__ == "__main__":
    main()
