"""Tactile reports. Table I of the tactile paper: mean absolute error of dx, dz (mm) and dθ
(deg) per peg and estimator, with its 95 % interval, beside the paper's values; the claims
check; figures of the sensor images for several in-hand offsets, the training curves and the
estimates against the truth."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from insertctl.atomic import write_text
from insertctl.planner.pivot import plan_pivot
from insertctl.recipe.loader import typed
from insertctl.report.claims import check
from insertctl.report.insertion import header
from insertctl.report.paper import table_name
from insertctl.report.plotting import plt as pyplot
from insertctl.report.plotting import save
from insertctl.report.references import REFERENCES, claims
from insertctl.report.tables import to_markdown
from insertctl.rundir import read_table
from insertctl.scene.client import BulletClient
from insertctl.scene.gripper import PadView
from insertctl.scene.pivot_rig import PivotRig
from insertctl.scene.scene import configure_physics
from insertctl.scene.tactile import decode_images
from insertctl.stats import interval_text, mean_interval, wilson

COORDS = (("dx", "dx_mm", "mm"), ("dz", "dz_mm", "mm"), ("dθ", "dtheta_deg", "deg"))


def size_of(spec) -> str:
    """The peg's size letter from its role ("peg M" → "M"), else its name."""
    role = (spec.role or "").split()
    return role[-1] if len(role) == 2 and role[0] == "peg" else spec.name


LARGE_TURN_DEG = 40.0  # a dθ error past this is a confusion of the cross's arms, not a small miss


def errors_table(estimates: pd.DataFrame, sizes: dict) -> pd.DataFrame:
    """One row per (estimator, peg, coordinate): MAE, its 95 % interval (normal, n pairs),
    the median absolute error, the pairs, and for dθ the share of estimates off by more
    than LARGE_TURN_DEG (NaN for the other coordinates)."""
    rows = []
    for (label, obj), g in estimates.groupby(["controller", "object_name"], sort=False):
        for coord, col, unit in COORDS:
            err = np.abs(g[f"est_{col}"].to_numpy() - g[col].to_numpy())
            mae, lo, hi = mean_interval(err)
            large = 100.0 * float(np.mean(err > LARGE_TURN_DEG)) if unit == "deg" and len(err) else math.nan  # fmt: skip
            rows.append({"estimator": label, "peg": sizes[obj], "coordinate": coord,
                         "unit": unit, "pairs": len(err), "mae": mae, "lo": lo, "hi": hi,
                         "median": float(np.median(err)) if len(err) else math.nan,
                         "large_turn_%": large})  # fmt: skip
    return pd.DataFrame(rows)


def spread_table(errors: pd.DataFrame) -> pd.DataFrame:
    """Rows peg × coordinate, per estimator the mean and the median absolute error, and on
    dθ the share of estimates off by more than LARGE_TURN_DEG: whether a few confusions
    carry the mean."""
    out = []
    for (peg, coord), g in errors.groupby(["peg", "coordinate"], sort=False):
        row = {"peg": peg, "coordinate": coord, "unit": g["unit"].iloc[0]}
        for _, e in g.iterrows():
            row[f"{e['estimator']}_mean"] = round(e["mae"], 3)
            row[f"{e['estimator']}_median"] = round(e["median"], 3)
            if e["unit"] == "deg":
                row[f"{e['estimator']}_over_{LARGE_TURN_DEG:g}deg_%"] = round(e["large_turn_%"], 2)
        out.append(row)
    return pd.DataFrame(out)


def table_i(errors: pd.DataFrame, reference: str) -> pd.DataFrame:
    """The paper's layout: rows peg × coordinate, a column per estimator (MAE [95 % interval])
    and the paper's value beside it."""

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


def claims_frame(errors: pd.DataFrame, reference: str = "none") -> pd.DataFrame:
    """Indexed by estimator, a column per "<peg> <coordinate>" with its interval bounds and
    the paper's value, for the claims check."""
    paper = REFERENCES[reference][1] if reference != "none" else {}
    wide = {}
    for _, e in errors.iterrows():
        key = f"{e['peg']} {e['coordinate']}"
        row = wide.setdefault(e["estimator"], {})
        for suffix, value in (("", e["mae"]), ("_lo", e["lo"]), ("_hi", e["hi"])):
            row[key + suffix] = round(value, 4)
        row[f"paper_{key}"] = (
            paper.get(e["peg"], {}).get(e["coordinate"], {}).get(e["estimator"], math.nan)
        )
    return pd.DataFrame.from_dict(wide, orient="index")


def pose_report(ctx, episodes: pd.DataFrame, models: dict) -> pd.DataFrame:
    r = ctx.recipe
    reference = r.report.reference
    estimates = read_table(ctx.rows_path("eval"), "run `eval --resume` to rebuild it")
    sizes = {name: size_of(spec) for name, spec in ctx.loaded.objects.items()}
    errors = errors_table(estimates, sizes)
    table = table_i(errors, reference)
    name = table_name(r)
    tables = ctx.run.tables
    write_text(tables / f"{name}.csv", table.to_csv(index=False))
    verdicts = check(claims(reference), claims_frame(errors, reference))
    write_text(tables / "claims.csv", verdicts.to_csv(index=False))
    text = header(ctx, REFERENCES[reference][0] if reference != "none" else "in-hand pose")
    text += to_markdown(table) + _legend(ctx, models)
    spread = spread_table(errors)
    write_text(tables / "errors.csv", spread.to_csv(index=False))
    text += (
        "\n## Mean and median\n\n"
        + to_markdown(spread.fillna(""))
        + f"\nmean, median: of the absolute error over each peg's eval pairs; over_{LARGE_TURN_DEG:g}deg: "
        f"the share of dθ estimates off by more than {LARGE_TURN_DEG:g}° (the peg's cross is "
        "4-fold symmetric: a turn of 90° looks alike to the pads, so such estimates are "
        "confusions of its arms, and a few of them carry the mean).\n"
    )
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


# ---- Table II ---------------------------------------------------------------------------
TILTED_OUT_DEG = 0.5  # a peg tilted out of the pads' plane past this: above a tight hole's play


def _trials_table(episodes: pd.DataFrame, sizes: dict) -> pd.DataFrame:
    """One row per (peg, method): completions k/n with the Wilson interval, and what went on
    in the trials (pivot, the in-hand error after the grasp and the push, the estimate's)."""

    rows = []
    for (obj, label), g in episodes.groupby(["object_name", "controller"], sort=False):
        ok, n = int(g["success"].sum()), len(g)
        row = {"peg": sizes[obj], "clearance_mm": float(g["clearance_mm"].iloc[0]),
               "setting": g["setting"].iloc[0], "method": label, "successes": ok, "trials": n,
               "completion": f"{ok}/{n}", "completion_95ci_%": interval_text(ok, n),
               "pivot_upright_%": round(100.0 * g["pivot_upright"].mean(), 1),
               "invalid": int(g["invalid"].sum())}  # fmt: skip
        for col in ("in_hand_dx_mm", "in_hand_dz_mm", "in_hand_dtheta_deg"):
            if col in g:
                row[f"mean_abs_{col}"] = round(float(g[col].abs().mean()), 3)
        if "est_dx_mm" in g and label != "vis":
            for c in ("dx_mm", "dz_mm", "dtheta_deg"):
                row[f"est_err_{c}"] = round(
                    float((g[f"est_{c}"] - g[f"in_hand_{c}"]).abs().mean()), 3
                )
        if "hover_dtheta_deg" in g and g["hover_dtheta_deg"].notna().any():
            # how far the turn and the carry moved the peg in the hand (after the read)
            row["carry_shift_mm"] = round(float((g["hover_dx_mm"] - g["in_hand_dx_mm"]).abs().mean()), 3)  # fmt: skip
            row["carry_turn_deg"] = round(float((g["hover_dtheta_deg"] - g["in_hand_dtheta_deg"]).abs().mean()), 3)  # fmt: skip
        if "hover_tilt_out_deg" in g and g["hover_tilt_out_deg"].notna().any():
            row["tilt_out_deg"] = round(float(g["hover_tilt_out_deg"].abs().mean()), 3)
            out = g["hover_tilt_out_deg"].abs() > TILTED_OUT_DEG
            row["failed_tilted_out"] = (
                f"{int((out & ~g['success']).sum())} of {int((~g['success']).sum())}"
            )
        if "contact_force_peak_n" in g and g["contact_force_peak_n"].notna().any():
            row["contact_force_peak_n"] = round(float(g["contact_force_peak_n"].mean()), 2)
        if "failure" in g:
            row["failures"] = ", ".join(f"{k} {v}" for k, v in g["failure"].replace("", np.nan).dropna().value_counts().items()) or "–"  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows)


def insertion_report(ctx, episodes: pd.DataFrame, models: dict) -> pd.DataFrame:
    """One setting and clearance (a variant of Table II): completions per peg and method."""
    sizes = {name: size_of(spec) for name, spec in ctx.loaded.objects.items()}
    table = _trials_table(episodes, sizes)
    name = table_name(ctx.recipe)
    write_text(ctx.run.tables / f"{name}.csv", table.to_csv(index=False))
    p = ctx.recipe.kind.params
    text = header(
        ctx, f"{p.setting}, {table['clearance_mm'].iloc[0]:g} mm clearance"
    ) + to_markdown(table)
    text += (
        f"\ncompletion: the peg {p.full_depth_mm:g} mm deep within {p.trial_s:g} s of descent; 95ci: Wilson interval; "
        "mean_abs_in_hand_*: the true in-hand error before insertion (after the grasp, the push and the regrasp); "
        f"est_err_*: the tactile estimate's error on it; carry_shift_mm, carry_turn_deg: how far the peg moved in the hand (dx, dθ) between that read and the hover over the hole, mean |change|; tilt_out_deg: the peg's axis out of the pads' plane at the hover, mean |angle| (no method's (dx, dz, dθ) holds it); failed_tilted_out: the failed trials whose peg was tilted more than {TILTED_OUT_DEG:g}° out of that plane, of all failed; contact_force_peak_n: the peak contact force along the wrist axis that the wrist's F/T sensor read during the descent, mean over the trials; "
        "failures: where the failed trials ended.\n"
    )
    write_text(ctx.run.tables / f"{name}.md", text)
    return table


def table_ii_join(parent, variants: list) -> pd.DataFrame:
    """The paper's Table II from the variants (each one setting and clearance): rows peg ×
    clearance, a column per setting and method with k/n, the paper's value beside it; the
    CSV also has the 95 % intervals. Then the claims check."""

    reference = parent.recipe.report.reference
    paper = REFERENCES[reference][1] if reference != "none" else {}
    parts = [pd.read_csv(v.run.tables / f"{table_name(v.recipe)}.csv") for v in variants]
    long = pd.concat(parts, ignore_index=True)
    long["column"] = long["setting"] + " " + long["method"]
    cells, wide = [], {}
    for (peg, cl), g in long.groupby(["peg", "clearance_mm"], sort=False):
        row = {"peg": peg, "clearance_mm": cl}
        for _, e in g.iterrows():
            row[e["column"]] = e["completion"]
            row[f"{e['column']}_95ci_%"] = e["completion_95ci_%"]
            if reference != "none":
                ref = paper.get(peg, {}).get(cl, {}).get(e["column"])
                row[f"paper {e['column']}"] = f"{ref}/10" if ref is not None else "–"
            lo, hi = wilson(int(e["successes"]), int(e["trials"]))
            key = f"{e['setting']} {peg} {cl:g}"
            rate = 100.0 * e["successes"] / e["trials"]
            ref = paper.get(peg, {}).get(cl, {}).get(e["column"]) if reference != "none" else None
            wide.setdefault(e["method"], {}).update(
                {key: rate, f"{key}_lo": 100 * lo, f"{key}_hi": 100 * hi,
                 f"paper_{key}": 10.0 * ref if ref is not None else math.nan}
            )  # fmt: skip
        cells.append(row)
    table = pd.DataFrame(cells)
    known = ("vertical vis", "vertical vis_tac", "vertical oracle", "tilted vis", "tilted vis_tac", "tilted regrasp", "tilted oracle")  # fmt: skip
    # the paper's columns in its order, each setting's others (not in the paper) after them
    order = [c for c in known if c in table] + [
        c for c in dict.fromkeys(long["column"]) if c not in known
    ]
    order.sort(key=lambda c: c.startswith("tilted"))
    shown = ["peg", "clearance_mm"] + [x for c in order for x in (c, f"paper {c}") if x in table]
    # each peg's Tilted Vis + Tac over its clearances (the "hardest peg" claim)
    pooled = long[long["column"] == "tilted vis_tac"].groupby("peg", sort=False)
    for peg, (k, n) in pooled[["successes", "trials"]].sum().iterrows():
        lo, hi = wilson(int(k), int(n))
        refs = [
            paper.get(peg, {}).get(c, {}).get("tilted vis_tac")
            for c in sorted(set(long["clearance_mm"]))
        ]
        wide[peg] = {"tilted vis_tac": 100.0 * k / n, "tilted vis_tac_lo": 100 * lo, "tilted vis_tac_hi": 100 * hi,
                     "paper_tilted vis_tac": 10.0 * sum(refs) / len(refs) if refs and None not in refs else math.nan}  # fmt: skip
    frame = pd.DataFrame.from_dict(wide, orient="index")
    verdicts = check(claims(reference), frame, rates=True)
    tables = parent.run.tables
    name = table_name(parent.recipe)
    write_text(tables / f"{name}.csv", table.to_csv(index=False))
    write_text(tables / "claims.csv", verdicts.to_csv(index=False))
    text = header(
        parent, REFERENCES[reference][0] if reference != "none" else "insertion"
    ) + to_markdown(table[shown])
    text += (
        "\nTask completion (k/10 trials) per peg and total clearance; columns: setting and method "
        "(vis: insert at the vision estimate's grasp; vis_tac: corrected by the tactile pose estimate; "
        "regrasp: placed, grasped again, then corrected). The CSV has the Wilson 95 % interval of each cell; "
        "each variant's own table (under its folder) says where the failed trials ended.\n"
    )
    oracles = [c for c in order if c.split(" ", 1)[1].startswith("oracle")]
    if oracles:
        rates = ", ".join(f"{c} {_pooled(long, c)}" for c in oracles)
        text += (
            "oracle (not in the paper, a ceiling): Vis + Tac with the true in-hand pose as its "
            "estimate, what grasp, motion and contact allow from a perfect tactile estimate; "
            f"over the pegs and clearances: {rates}.\n"
        )
    if any(c.endswith("_hover") for c in order):
        text += (
            "*_hover (not in the paper): the same method reading the in-hand pose again over the "
            "hole, just before the descent (`read_at: hover`), after the turn and the carry.\n"
        )
    if reference != "none":
        text += f"paper *: {REFERENCES[reference][0]} (real robot), for comparison only.\n"
    if len(verdicts):
        text += "\n## Claims\n\n" + to_markdown(verdicts)
    write_text(tables / f"{name}.md", text)
    figure = parent.run.figures / "pivot.png"
    if parent.recipe.report.figures:
        _pivot_of(parent, figure)
    else:
        figure.unlink(missing_ok=True)
    return table[shown]


def _pooled(long: pd.DataFrame, column: str) -> str:
    """A column's completions over every peg and clearance, `k/n (rate %)`."""
    g = long[long["column"] == column]
    k, n = int(g["successes"].sum()), int(g["trials"].sum())
    return f"{k}/{n} ({100 * k / n:.0f} %)" if n else "–"


def _pivot_of(parent, path) -> None:
    """The paper's Fig. 4 for the middle peg of the recipe: its plan, played in a fresh
    pivot rig with the recipe's physics."""

    recipe = typed(parent.recipe)
    specs = list(parent.loaded.objects.values())
    spec = specs[len(specs) // 2]
    p = recipe.kind.params
    plan = plan_pivot(spec, p.pivot)
    with BulletClient() as c:
        configure_physics(c, recipe.physics, recipe.physics.timestep_s)
        rig = PivotRig(c, spec, p.pivot_rig, p.pivot)
        run = rig.run(plan, recipe.physics.timestep_s)
    pivot_figure(plan, run, path)
