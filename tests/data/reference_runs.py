"""Write ``tests/data/reference_runs.npz``: the sampled runs that tests/test_kernel.py and
tests/test_sampled.py compare the simulator against, with stated tolerances.

``python tests/data/reference_runs.py`` (from the repository root, ``.venv/bin/python``).

The runs are those of the two tests (``kernel_scenarios``: four 30 s RK4 runs at h = 1 ms with
the breaks of f_c(xi) outside the travel; ``options_off_scenarios``: four 12 s runs with every
actuator and sensor option off, RK4 at h = 1 ms and the error-controlled default). Every fifth
(kernel) or second (options off) recorded sample of every channel but ``i_loop`` is kept,
float64, to keep the file small; the tests compare the same samples.

Provenance: the RK4 runs are the previous simulators' results. The script refuses to write
unless the full-resolution samples hash (SHA-256 of the float64 bytes, channels without
``i_loop``) to the digests recorded when those simulators ran them -- the RK4 kernel before
the breaks were located as events, and the simulator before the actuator and sensor options
existed -- i.e. unless this machine's run reproduces them bit for bit (it does with
OpenBLAS's own kernel choice and numba's host CPU on an AVX-512 x86-64; it does not with
``OPENBLAS_CORETYPE=Haswell``, where LAPACK's LQR gain differs by ~1e-12 relative). The
default (Dormand-Prince) runs have no earlier route: their digest is the pin recorded with the
options off, and they are stored as such.
"""

import hashlib
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from jibcrane_core.mathematics.model import CraneParameters  # noqa: E402
from jibcrane_core.mathematics.simulate import CHANNELS, simulate_batch  # noqa: E402
from tests import test_kernel, test_sampled  # noqa: E402

OUT = Path(__file__).with_suffix(".npz")
#: SHA-256 recorded by the earlier simulators (see the module docstring).
PREVIOUS_SHA256 = {
    "kernel": "2e4d87fac3b751f42495abb4cd6f0f3f8833b3a445bff4f2512165614f7dcd40",
    "options_off_rk4": "a9f0408655df220652562bbf96a35d076cbb996b624c975e6600a4df248756df",
    "options_off_default": "4790ca4587a51495fda430e1301c49a36a01ddfad55c4b281ea7507ccb224d7e",
}


def main():
    params = CraneParameters()
    runs = {"kernel": test_kernel.run_far_from_breaks(params),
            **{f"options_off_{how}": run for how, run in
               test_sampled.run_options_off(params).items()}}
    keep = [i for i, c in enumerate(CHANNELS) if c != "i_loop"]
    out = {"channels": np.array([CHANNELS[i] for i in keep])}
    for name, batch in runs.items():
        data = np.ascontiguousarray(batch.data[:, keep, :])
        digest = hashlib.sha256(data.tobytes()).hexdigest()
        if digest != PREVIOUS_SHA256[name]:
            raise SystemExit(f"{name}: this machine does not reproduce the recorded run bit for "
                             f"bit (SHA-256 {digest}); run with OPENBLAS_CORETYPE unset")
        every = test_kernel.REFERENCE_EVERY if name == "kernel" else test_sampled.REFERENCE_EVERY
        out[name] = data[:, :, ::every]
    np.savez_compressed(OUT, **out)
    print(f"wrote {OUT} ({OUT.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
