"""insertctl: declarative experiment runner for contact-rich insertion in pybullet."""

import os as _os

__version__ = "0.1.0"


# INSERTCTL_KERNELS=portable: each numerical library's own switch to the kernels that every
# x86-64 CPU with AVX2 and FMA runs, whatever else the CPU has (AVX-512 among them)
PORTABLE = {
    "OPENBLAS_CORETYPE": "Haswell",  # numpy's matrix products (OpenBLAS)
    # numpy's SIMD loops (float64 exp, log1p and arccos differ in their last bits on AVX-512);
    # the names of numpy 2.4 and of earlier releases, each unknown one ignored
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR AVX512F AVX512CD AVX512_KNL "
    "AVX512_KNM AVX512_SKX AVX512_CLX AVX512_CNL",
    "ATEN_CPU_CAPABILITY": "avx2",  # torch's own vectorised kernels
    "ONEDNN_MAX_CPU_ISA": "AVX2",  # torch's convolutions (oneDNN)
    "MKL_CBWR": "COMPATIBLE",  # torch's matrix products (MKL's one branch for every vendor)
}
TORCH_SWITCHES = ("ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_CBWR")  # read as torch loads
KERNEL_MODES = ("native", "portable")


def _pin_kernels() -> None:
    """The libraries pick their kernels for the CPU they load on, and kernels differ in their
    last bits: on two machines the collaborative kind's impedance law (numpy products of the
    arm's Jacobians) then drifts apart through the contact, and BIC may choose another K.

    native (the default): on every x86-64 CPU with AVX2 and FMA (all current ones) OpenBLAS's
    Haswell kernels are asked for, which the machines that ran the committed tables picked
    anyway; numpy's SIMD loops and torch keep the CPU's best kernels. portable
    (INSERTCTL_KERNELS=portable): every library in PORTABLE is held to AVX2, so that machines
    with and without AVX-512 run the same kernels (`python -m insertctl.bench.kernels` measures
    what it costs). Either takes effect where numpy and torch have not been loaded yet (a
    process started by `insertctl`, and every worker it starts, which inherits the variables);
    a user's own setting of a variable is kept. The manifests record the kernels a run used."""
    import platform
    import sys

    if platform.machine().lower() not in ("x86_64", "amd64"):
        return
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line.split() for line in f if line.startswith("flags")), [])
    except OSError:
        return
    if not ("avx2" in flags and "fma" in flags):
        return
    portable = _os.environ.get("INSERTCTL_KERNELS", "native") == "portable"
    for name, value in PORTABLE.items() if portable else [("OPENBLAS_CORETYPE", "Haswell")]:
        loaded = ("torch" if name in TORCH_SWITCHES else "numpy") in sys.modules
        if not loaded:
            _os.environ.setdefault(name, value)


_pin_kernels()
