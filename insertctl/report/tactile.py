"""Tactile reports. Table I of the tactile paper: mean absolute error of dx, dz (mm) and dθ
(deg) per peg and estimator, with its 95 % interval, beside the paper's values; the claims
check; figures of the sensor images for several in-hand offsets, the training curves and the
estimates against the truth."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from insertctl.atomic import write_text
from insertctl.report.insertion import header
from insertctl.report.plotting import plt as pyplot
from insertctl.report.plotting import save
from insertctl.report.tables import to_markdown

COORDS = (("dx", "dx_mm", "mm"), ("dz", "dz_mm", "mm"), ("dθ", "dtheta_deg", "deg"))
Z95 = 1.959963984540054


def size_of(spec) -> str:
    """The peg's size letter from its role ("peg M" → "M"), else its name."""
    role = (spec.role or "").split()
    return role[-1] if len(role) == 2 and role[0] == "peg" else spec.name


def errors_table(estimates: pd.DataFrame, sizes: dict) -> pd.DataFrame:
    """One row per (estimator, peg, coordinate): MAE, its 95 % interval (normal, n pairs),
    and the pairs."""
    rows = []
    for (label, obj), g in estimates.groupby(["controller", "object_name"], sort=False):
        for coord, col, unit in COORDS:
            err = np.abs(g[f"est_{col}"].to_numpy() - g[col].to_numpy())
            half = Z95 * err.std(ddof=1) / math.sqrt(len(err)) if len(err) > 1 else math.nan
            rows.append({"estimator": label, "peg": sizes[obj], "coordinate": coord,
                         "unit": unit, "pairs": len(err), "mae": float(err.mean()),
                         "lo": float(err.mean() - half), "hi": float(err.mean() + half)})  # fmt: skip
    return pd.DataFrame(rows)


def table_i(errors: pd.DataFrame, reference: str) -> pd.DataFrame:
    """The paper's layout: rows peg × coordinate, a column per estimator (MAE [95 % interval])
    and the paper's value beside it."""
    from insertctl.report.references import REFERENCES

    paper = REFERENCES[reference][1] if reference != "none" else {}
    out = []
    for (peg, coord), g in errors.groupby(["peg", "coordinate"], sort=False):
        row = {"peg": peg, "coordinate": coord, "unit": g["unit"].iloc[0]}
        for _, e in g.iterrows():
            row[e["estimator"]] = round(e["mae"], 3)
            row[f"{e['estimator']}_95ci"] = f"[{e['lo']:.3f}, {e['hi']:.3f}]"
            if reference != "none":
                row[f"paper_{e['estimator']}"] = (
                    paper.get(peg, {}).get(coord, {}).get(e["estimator"], math.nan)
                )
        out.append(row)
    return pd.DataFrame(out)


def claims_frame(errors: pd.DataFrame) -> pd.DataFrame:
    """Indexed by estimator, a column per "<peg> <coordinate>" with its interval bounds, for
    the claims check."""
    wide = {}
    for _, e in errors.iterrows():
        key = f"{e['peg']} {e['coordinate']}"
        for suffix, value in (("", e["mae"]), ("_lo", e["lo"]), ("_hi", e["hi"])):
            wide.setdefault(e["estimator"], {})[key + suffix] = round(value, 4)
    return pd.DataFrame.from_dict(wide, orient="index")


def pose_report(ctx, episodes: pd.DataFrame, models: dict) -> pd.DataFrame:
    from insertctl.report.claims import check
    from insertctl.report.references import REFERENCES, claims
    from insertctl.rundir import read_table

    r = ctx.recipe
    reference = r.report.reference
    estimates = read_table(ctx.rows_path("eval"), "run `eval --resume` to rebuild it")
    sizes = {name: size_of(spec) for name, spec in ctx.loaded.objects.items()}
    errors = errors_table(estimates, sizes)
    table = table_i(errors, reference)
    name = ctx.kind.table_name(r)
    tables = ctx.run.tables
    write_text(tables / f"{name}.csv", table.to_csv(index=False))
    verdicts = check(claims(reference), claims_frame(errors))
    write_text(tables / "claims.csv", verdicts.to_csv(index=False))
    text = header(ctx, REFERENCES[reference][0] if reference != "none" else "in-hand pose")
    text += to_markdown(table) + _legend(ctx, models)
    if len(verdicts):
        text += "\n## Claims\n\n" + to_markdown(verdicts)
    write_text(tables / f"{name}.md", text)
    figures = [ctx.run.figures / f for f in ("sensor_images.png", "training.png", "estimates.png")]
    if r.report.figures:
        _sensor_images_from_data(ctx, figures[0])
        training_figure(models, figures[1])
        estimates_figure(estimates, sizes, figures[2])
    else:
        for f in figures:
            f.unlink(missing_ok=True)  # a figure of an older table would mislead
    return table


def _legend(ctx, models: dict) -> str:
    from insertctl.report.references import REFERENCES

    r = ctx.recipe
    p = r.kind.params
    lines = [
        "",
        f"Mean absolute error of the estimate against the physics-reported in-hand displacement, over the eval pairs of each peg "
        f"(dx, dz ~ U[-{p.dx_range_mm:g}, {p.dx_range_mm:g}] mm, dθ ~ U[-{p.dtheta_range_deg:g}, {p.dtheta_range_deg:g}]°); "
        "95ci: normal interval of the mean.",
    ]
    for name, m in models.items():
        if m.get("kind") == "pose_vit":
            lines.append(
                f"{name}: {m['arch']['head']}, {m['parameters']:,} parameters, {m['train_pairs']} training and {m['validation_pairs']} validation pairs at {m['image_hw'][1]} × {m['image_hw'][0]} px, "
                f"{m['epochs_run']} epochs, {m['fit_s']:g} s."
            )
    if r.report.reference != "none":
        lines.append(
            f"paper_*: {REFERENCES[r.report.reference][0]} (real GelSight Mini images), for comparison only."
        )
    return "\n\n".join(lines) + "\n"


def _sensor_images_from_data(ctx, path) -> None:
    """Four collected pairs spread over the displacements, beside their poses."""
    import pyarrow.parquet as pq

    from insertctl.episodes.tactile_pose import decode_images
    from insertctl.scene.gripper import PadView

    table = pq.read_table(ctx.rows_path("collect"), filters=[("episode_id", "=", 0)])
    rows = table.to_pandas()
    if not len(rows):
        return
    pick = rows.iloc[np.linspace(0, len(rows) - 1, min(4, len(rows))).astype(int)]
    images = decode_images(pick)
    entries = [
        (PadView(row.dx_mm, row.dz_mm, math.radians(row.dtheta_deg), row.force_0_n), *pair)
        for row, pair in zip(pick.itertuples(), images, strict=True)
    ]
    sensor_images_figure(entries, path)


def sensor_images_figure(rows, path) -> None:
    """rows: (view of pad 0, image of pad 0, image of pad 1) per grasp; one row of the figure
    each, titled with the peg's pose as pad 0 sees it."""
    plt = pyplot()
    fig, axes = plt.subplots(len(rows), 2, figsize=(5.6, 2.1 * len(rows)), dpi=120, squeeze=False)
    for (view, left, right), (a, b) in zip(rows, axes, strict=True):
        a.imshow(left)
        b.imshow(right)
        pose = f"dx {view.u_mm:+.1f} mm, dz {view.v_mm:+.1f} mm, dθ {math.degrees(view.theta_rad):+.0f}°"
        a.set_title(f"pad 0 · {pose}", fontsize=7)
        b.set_title("pad 1", fontsize=7)
        for ax in (a, b):
            ax.set_xticks([])
            ax.set_yticks([])
    save(fig, path)


def training_figure(models: dict, path) -> None:
    """Training loss and validation error per epoch, per pose model."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(8.4, 3.2), dpi=120)
    for name, m in models.items():
        if "curve" not in m:
            continue
        epochs = [c["epoch"] for c in m["curve"]]
        a.plot(epochs, [c["train_loss"] for c in m["curve"]], label=name)
        b.plot(epochs, [c["val_mae"] for c in m["curve"]], label=name)
    a.set_ylabel("training loss")
    b.set_ylabel("validation MAE (normalised pose units)")
    for ax in (a, b):
        ax.set_xlabel("epoch")
        ax.legend(fontsize=8)
    save(fig, path)


def estimates_figure(estimates: pd.DataFrame, sizes: dict, path) -> None:
    """Estimate against truth, one panel per estimator and coordinate, the pegs in colours."""
    plt = pyplot()
    labels = list(dict.fromkeys(estimates["controller"]))
    fig, axes = plt.subplots(len(labels), 3, figsize=(9.6, 3.0 * len(labels)), dpi=110, squeeze=False)  # fmt: skip
    for row, label in zip(axes, labels, strict=True):
        mine = estimates[estimates["controller"] == label]
        for ax, (coord, col, unit) in zip(row, COORDS, strict=True):
            for obj, g in mine.groupby("object_name", sort=False):
                ax.scatter(g[col], g[f"est_{col}"], s=3, alpha=0.5, label=sizes[obj])
            lo, hi = mine[col].min(), mine[col].max()
            ax.plot([lo, hi], [lo, hi], color="0.3", lw=0.8)
            ax.set_title(f"{label}: {coord}", fontsize=9)
            ax.set_xlabel(f"true ({unit})")
            ax.set_ylabel(f"estimate ({unit})")
        row[0].legend(fontsize=7, markerscale=3)
    save(fig, path)


def pivot_figure(plan, run, path) -> None:
    """The paper's Fig. 4: the planned pivot (the peg's outline and the finger's contact at
    every few knots), its force trajectory, and the executed turn beside the planned one."""
    plt = pyplot()
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(12.0, 3.6), dpi=120)
    L, W = plan.length_m * 1e3, plan.width_m * 1e3
    corners = np.array([[0, 0], [L, 0], [L, W], [0, W], [0, 0]])
    finger = plan.finger_world() * 1e3
    colours = plt.cm.viridis(np.linspace(0, 1, len(plan.theta)))
    for i in range(0, len(plan.theta), max(1, len(plan.theta) // 8)):
        cs, sn = math.cos(plan.theta[i]), math.sin(plan.theta[i])
        outline = corners @ np.array([[cs, sn], [-sn, cs]])
        a.plot(outline[:, 0], outline[:, 1], color=colours[i], lw=0.8)
        a.add_patch(plt.Circle(finger[i], 2.0, color=colours[i]))
    a.axhline(0, color="0.3", lw=1)
    a.set_aspect("equal")
    a.set_xlabel("x (mm)")
    a.set_ylabel("z (mm)")
    a.set_title("planned pivot: peg and finger contact", fontsize=9)
    b.plot(plan.t_s, plan.f_n, label="finger normal f_n")
    b.plot(plan.t_s, plan.f_t, label="finger friction f_t")
    b.plot(plan.t_s, plan.lam_z, label="table normal λz", ls="--")
    b.set_xlabel("time (s)")
    b.set_ylabel("force (N)")
    b.legend(fontsize=7)
    b.set_title("planned forces", fontsize=9)
    c.plot(run.t_s, np.degrees(run.theta_planned), label="planned θ")
    c.plot(run.t_s, np.degrees(run.theta), label="executed θ (pybullet)")
    c.set_xlabel("time (s)")
    c.set_ylabel("peg turn θ (deg)")
    c.legend(fontsize=7)
    c.set_title(f"executed: ends {run.final_tilt_deg:.1f}° from upright", fontsize=9)
    save(fig, path)
