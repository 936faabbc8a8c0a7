"""Is the glance or the model the limit of the compliant hand's localisation? The TCN's
held-out error against the number of training glances, and two models of another family on
the same glances.

For each primitive of compliant-hand Table II (the recipe's variants) the bench reads the
collect stage's glances of `--run` (the committed recipe's run folder; a missing collection is
collected first, with the recipe's seed) and fits, by the train stage's own code
(`insertctl.model.tcn.fit_tcn`, the recipe's TCN settings):

- `tcn`: the TCN with `max_glances_per_object` at each of `--caps` (the recipe's 600 among
  them; `all` for every glance the collection holds), with each seed of `--seeds` (the recipe's
  seed first: that fit is the committed model, and its error the table's);
- `ridge` (ridge regression, its penalty chosen by cross-validation) and `gbm` (gradient-boosted
  trees, sklearn's HistGradientBoostingRegressor, one per target, early stopping on its own
  tenth) on the standardised K × 6 bins of the same glances, at the recipe's cap: the training
  glances of the TCN's fit with that seed less its validation episodes, the same held-out ones;
- `mean`: the training targets' mean for every glance, the error of knowing nothing.

The error is the tables': the mean planar norm (mm) and the mean absolute yaw error (deg) over
the held-out glances. Where the TCN's error still falls at the largest cap, more glances would
lower it; where the trees and the TCN end at about the same error, the glance holds no more
than both read from it; where the trees end well above the TCN, the glance holds more than a
model of that family finds, and the TCN's remaining error may be the model's too.
`results/bench/localisation.json` and a figure beside it.

    python -m insertctl.bench.localisation [--caps 150 300 600 all] [--seeds 0 1 2]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from insertctl.bench.harness import bench_main, run_jobs

RECIPE = "recipes/compliant_hand/table_ii.yaml"


@dataclass(frozen=True)
class Job:
    run: str
    variant: str
    cap: int | None  # None: every glance
    seed: int
    baselines: bool  # also the ridge, trees and mean on this fit's glances


def _setting(job: Job):
    import pandas as pd

    from insertctl.recipe.loader import load_variant, typed

    recipe = typed(load_variant(RECIPE, job.variant).recipe)
    params = next(m for m in recipe.train.models if m.key == "tcn").params
    path = Path(job.run) / job.variant / "data" / "collect" / "glances.parquet"
    return params, pd.read_parquet(path)


def _figures(figures: dict) -> dict:
    return {k: round(figures[k], 3) for k in ("pos_err_mm", "orn_err_deg")} | {"n": figures["n"]}


class _Flat:
    """Predictions from one sklearn model per target on the standardised, flattened bins."""

    def __init__(self, models, mean, std) -> None:
        self.models, self.mean, self.std = models, mean, std

    def features(self, x: np.ndarray) -> np.ndarray:
        return ((x - self.mean) / self.std).reshape(len(x), -1)

    def predict(self, x: np.ndarray) -> np.ndarray:
        f = self.features(x)
        out = [m.predict(f) for m in self.models]
        return out[0] if len(out) == 1 and out[0].ndim == 2 else np.column_stack(out)


def _baselines(params, glances, model: dict, seed: int, which=("ridge", "gbm")) -> dict:
    from sklearn.ensemble import HistGradientBoostingRegressor
    from sklearn.linear_model import RidgeCV

    from insertctl.model.tcn import (
        TARGETS,
        held_out_figures,
        localisation_test,
        observations,
        split_glances,
    )

    train, test = split_glances(glances, params)
    train = train[~train["episode_id"].isin(set(model["validation_episodes"]))]
    test = localisation_test(test, params, model["objects"])
    x, y = observations(train), train[list(TARGETS)].to_numpy(np.float64)
    flat = x.reshape(-1, x.shape[2])
    mean, std = flat.mean(axis=0), flat.std(axis=0) + 1e-6
    f = _Flat([], mean, std).features(x)
    out: dict[str, Any] = {}

    class Mean:
        def predict(self, xs):
            return np.tile(y.mean(axis=0), (len(xs), 1))

    out["mean"] = _figures(held_out_figures(Mean(), test, params, model["objects"]))
    if "ridge" not in which:
        return out
    t0 = time.perf_counter()
    ridge = RidgeCV(alphas=np.logspace(-2, 4, 13)).fit(f, y)
    out["ridge"] = _figures(held_out_figures(_Flat([ridge], mean, std), test, params, model["objects"]))  # fmt: skip
    out["ridge"] |= {"alpha": float(ridge.alpha_), "fit_s": round(time.perf_counter() - t0, 2)}
    if "gbm" not in which:
        return out
    t0 = time.perf_counter()
    trees = [
        HistGradientBoostingRegressor(max_iter=500, early_stopping=True, random_state=seed).fit(
            f, y[:, i]
        )
        for i in range(y.shape[1])
    ]
    gbm = _Flat(trees, mean, std)
    out["gbm"] = _figures(held_out_figures(gbm, test, params, model["objects"]))
    out["gbm"] |= {
        "iterations": [int(t.n_iter_) for t in trees],
        "fit_s": round(time.perf_counter() - t0, 2),
    }
    return out


def _run(job: Job) -> dict:
    from insertctl.model.tcn import fit_tcn

    params, glances = _setting(job)
    params = params.model_copy(update={"seed": job.seed, "max_glances_per_object": job.cap})
    t0 = time.perf_counter()
    model = fit_tcn(glances, params)
    out = {
        "variant": job.variant,
        "cap": job.cap,
        "seed": job.seed,
        "n_train": model["n_train"],
        "epochs": model["epochs"],
        "fit_s": round(time.perf_counter() - t0, 1),
        "tcn": _figures(model["test"]),
    }
    if job.baselines:
        out |= _baselines(params, glances, model, job.seed)
    return out


def _committed_error(folder: Path) -> float | None:
    import json

    try:
        return json.loads((folder / "models" / "tcn.json").read_text())["test"]["pos_err_mm"]
    except (OSError, ValueError, KeyError):
        return None


def _collected(run: Path, variants: list[str]) -> None:
    """The recipe's collection where the run folder lacks it (the collect stage, resumable)."""
    missing = [v for v in variants if not (run / v / "data" / "collect" / "glances.parquet").exists()]  # fmt: skip
    if missing:
        out = run.parent
        cmd = [sys.executable, "-m", "insertctl", "collect", RECIPE, "--out", str(out), "--quiet"]
        subprocess.run(cmd, check=True)


def measure(args) -> dict[str, Any]:
    from insertctl.recipe.loader import load_recipe, load_variant, typed

    variants = list(load_recipe(RECIPE).recipe.variants)
    unknown = sorted(set(args.variants or []) - set(variants))
    if unknown:
        raise SystemExit(
            f"--variants: {', '.join(unknown)} not in {RECIPE} ({', '.join(variants)})"
        )
    variants = [v for v in variants if not args.variants or v in args.variants]
    run = Path(args.run)
    _collected(run, variants)
    recipe_cap, recipe_seed = {}, {}
    for v in variants:
        params = next(m for m in typed(load_variant(RECIPE, v).recipe).train.models if m.key == "tcn").params  # fmt: skip
        recipe_cap[v], recipe_seed[v] = params.max_glances_per_object, params.seed
    caps = [None if c == "all" else int(c) for c in args.caps]
    jobs = [
        Job(str(run), v, cap, seed, baselines=cap == recipe_cap[v])
        for v in variants
        for cap in caps
        for seed in args.seeds
    ]
    fits = run_jobs(_run, jobs, args.workers)
    res: dict[str, Any] = {
        "recipe": RECIPE,
        "run": str(run),
        "caps": args.caps,
        "seeds": args.seeds,
        "workers": args.workers,
        "fits": fits,
        "primitives": {},
    }
    for v in variants:
        mine = [f for f in fits if f["variant"] == v]
        curve = []
        for cap in caps:
            at = [f for f in mine if f["cap"] == cap]
            pos = np.array([f["tcn"]["pos_err_mm"] for f in at])
            curve.append({
                "cap": "all" if cap is None else cap,
                "n_train_mean": round(float(np.mean([f["n_train"] for f in at])), 1),
                "pos_err_mm_mean": round(float(pos.mean()), 3),
                "pos_err_mm_spread": round(float(pos.max() - pos.min()), 3),
                "orn_err_deg_mean": round(float(np.mean([f["tcn"]["orn_err_deg"] for f in at])), 3),
            })  # fmt: skip
        base = [f for f in mine if "gbm" in f]
        committed = _committed_error(run / v)
        mine_recipe = [f for f in base if f["seed"] == recipe_seed[v]]
        res["primitives"][v] = {
            "recipe_cap": recipe_cap[v],
            # the recipe's own fit again: the committed model's error, where the run has it
            "committed_pos_err_mm": committed,
            "reproduces_committed": None
            if committed is None or not mine_recipe
            else mine_recipe[0]["tcn"]["pos_err_mm"] == round(committed, 3),
            "tcn": curve,
            **{
                name: {
                    "pos_err_mm_mean": round(float(np.mean([f[name]["pos_err_mm"] for f in base])), 3),
                    "orn_err_deg_mean": round(float(np.mean([f[name]["orn_err_deg"] for f in base])), 3),
                }
                for name in ("ridge", "gbm", "mean")
                if base  # only where the caps hold the recipe's
            },
        }  # fmt: skip
    _figure(res, Path(args.out).with_suffix(".png"))
    return res


def _figure(res: dict, path: Path) -> None:
    from insertctl.report.plotting import plt, save

    prims = res["primitives"]
    fig, axes = plt().subplots(1, len(prims), figsize=(4.2 * len(prims), 3.4), dpi=120, sharey=True)
    for ax, (v, e) in zip(np.atleast_1d(axes), prims.items(), strict=True):
        n = [c["n_train_mean"] for c in e["tcn"]]
        fits = [f for f in res["fits"] if f["variant"] == v]
        for f in fits:
            ax.plot(f["n_train"], f["tcn"]["pos_err_mm"], "o", color="C0", alpha=0.4, ms=4)
        ax.plot(
            n, [c["pos_err_mm_mean"] for c in e["tcn"]], "-", color="C0", label="TCN (seeds' mean)"
        )
        for name, colour in (("gbm", "C1"), ("ridge", "C2"), ("mean", "C7")):
            if name in e:
                ax.axhline(e[name]["pos_err_mm_mean"], color=colour, ls="--", lw=1, label=name)
        ax.set_title(v.replace("_", " "))
        ax.set_xlabel("training glances (less validation)")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("held-out position error (mm)")
    np.atleast_1d(axes)[0].legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)


def summary(res: dict[str, Any]):
    for v, e in res["primitives"].items():
        curve = ", ".join(f"{c['cap']}: {c['pos_err_mm_mean']:.2f}" for c in e["tcn"])
        line = f"{v}: TCN mm per cap {curve}"
        if "gbm" in e:
            line += "; at the recipe's cap " + ", ".join(
                f"{n} {e[n]['pos_err_mm_mean']:.2f}" for n in ("gbm", "ridge", "mean")
            )
        if e["reproduces_committed"] is not None:
            line += f"; the committed fit again: {e['reproduces_committed']}"
        yield line


def _cap(text: str) -> str:
    if text != "all" and not (text.isdigit() and int(text) >= 1):
        raise argparse.ArgumentTypeError(f"{text!r}: a count of glances per object, or all")
    return text


def options(ap) -> None:
    ap.add_argument("--run", default="results/compliant_hand_table_ii")
    ap.add_argument("--caps", nargs="+", type=_cap, default=["150", "300", "600", "all"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument(
        "--variants", nargs="+", help="primitives (the recipe's variants); all by default"
    )


main = bench_main("insertctl.bench.localisation", __doc__, options, measure, summary, at_least_one=("workers",))  # fmt: skip

if __name__ == "__main__":
    raise SystemExit(main())
