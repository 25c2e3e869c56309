#!/usr/bin/env python3
"""Reference values for the smooth crate's tests, computed with scipy.signal (run once; the
output is committed as crates/smooth/tests/fixtures/butterworth.json so the tests need no
Python). Needs numpy and scipy (for example in a throwaway venv:
`python3 -m venv /tmp/fx && /tmp/fx/bin/pip install numpy scipy`).

    python tools/gen_smooth_fixtures.py

Each case: a noisy track (a slow sine, a step and uniform noise) of `frames` values at `fps`,
scipy.signal.butter(order, cutoff_hz, fs=fps, output='sos') and the track after
scipy.signal.sosfiltfilt(sos, track) (odd padding of 3 * taps, scipy's default).
"""

import json
import pathlib

import numpy as np
import scipy
from scipy import signal

CASES = [
    {"fps": 30.0, "cutoff_hz": 6.0, "order": 4, "frames": 200},
    {"fps": 60.0, "cutoff_hz": 6.0, "order": 4, "frames": 50},
    {"fps": 100.0, "cutoff_hz": 10.0, "order": 2, "frames": 40},
    {"fps": 30.0, "cutoff_hz": 3.0, "order": 8, "frames": 120},
]


def main():
    rng = np.random.default_rng(0)
    cases = []
    for case in CASES:
        t = np.arange(case["frames"]) / case["fps"]
        track = 50.0 * np.sin(2 * np.pi * 0.7 * t) + 20.0 * (t > t[-1] / 2)
        track = track + rng.uniform(-5.0, 5.0, size=track.shape)
        sos = signal.butter(case["order"], case["cutoff_hz"], fs=case["fps"], output="sos")
        filtered = signal.sosfiltfilt(sos, track)
        cases.append(
            dict(case, track=track.tolist(), sos=sos.tolist(), filtered=filtered.tolist())
        )
    out = pathlib.Path(__file__).resolve().parent.parent / "crates/smooth/tests/fixtures"
    out.mkdir(parents=True, exist_ok=True)
    document = {"scipy": scipy.__version__, "cases": cases}
    (out / "butterworth.json").write_text(json.dumps(document, indent=1) + "\n")


if __name__ == "__main__":
    main()
