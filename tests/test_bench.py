"""Bench files say where their figures came from: command, code, machine, wall time."""

from __future__ import annotations

import json
import math
import time

from insertctl.bench import provenance, tilt


def test_stamp_gives_the_command_the_code_and_the_machine_with_its_reference_speeds():
    t0 = time.perf_counter()
    res = provenance.stamp({"figure": 1.0}, t0, ["--out", "x.json"], "insertctl.bench.tilt")
    assert res["figure"] == 1.0
    assert res["command"] == "python -m insertctl.bench.tilt --out x.json"
    assert set(res["code"]) == {"commit", "dirty"}
    assert 0 <= res["bench_wall_s"] < 60
    assert res["versions"]["pybullet"].startswith("3.") and res["versions"]["python"]
    m = res["machine"]
    assert m["cpu_count"] >= 1 and m["cpu_model"]
    for key in ("reference_bullet_steps_per_s", "reference_python_loops_per_s"):
        assert math.isfinite(m[key]) and m[key] > 100, key


def test_a_bench_file_is_stamped(tmp_path):
    out = tmp_path / "tilt.json"
    assert tilt.main(["--out", str(out), "--offsets-mm", "16"]) == 0
    res = json.loads(out.read_text())
    assert res["command"] == f"python -m insertctl.bench.tilt --out {out} --offsets-mm 16"
    assert res["machine"]["reference_bullet_steps_per_s"] > 0
    assert res["bench_wall_s"] > 0
