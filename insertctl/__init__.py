"""insertctl: declarative experiment runner for contact-rich insertion in pybullet."""

import os as _os

__version__ = "0.1.0"


def _pin_blas_kernels() -> None:
    """OpenBLAS picks its kernels for the CPU it loads on, and kernels differ in their last
    bits: on two machines the collaborative kind's impedance law (numpy products of the arm's
    Jacobians) then drifts apart through the contact, and BIC may choose another K. On every
    x86-64 CPU with AVX2 and FMA (all current ones) the same Haswell kernels are asked for, so
    such machines compute the same bits; the machines that ran the committed tables picked
    them anyway. It takes effect where numpy has not been loaded yet (a process started by
    `insertctl`, and every worker it starts, which inherits the variable); a user's own
    OPENBLAS_CORETYPE is kept. The manifests record the kernels a run used."""
    import platform
    import sys

    if "OPENBLAS_CORETYPE" in _os.environ or "numpy" in sys.modules:
        return
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line.split() for line in f if line.startswith("flags")), [])
    except OSError:
        return
    if "avx2" in flags and "fma" in flags:
        _os.environ["OPENBLAS_CORETYPE"] = "Haswell"


_pin_blas_kernels()
