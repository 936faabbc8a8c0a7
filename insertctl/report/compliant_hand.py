"""The compliant-hand paper's tables (Sec. IV-A/B): Table II (localisation error and SL
insertion per glance primitive), the insertion classifier's accuracy, Table III (Random, DFC,
SL) and the hand study, each cell with its 95 % interval beside the paper's value; figures of
example traces, training curves and success with intervals; and the claims check.

A recipe with variants (one per primitive or hand setting) reports each variant under its
folder; `join` lays the variants out as the paper does.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from insertctl.atomic import write_text
from insertctl.controller.oracle import sigma_of
from insertctl.report.claims import check, is_ceiling
from insertctl.report.insertion import report as insertion_report
from insertctl.report.paper import paper_table
from insertctl.report.plotting import plt, save
from insertctl.report.references import (
    COMPLIANT_HAND_CLASSIFIER,
    COMPLIANT_HAND_TABLE_IV_TIME_S,
    POLICY_TABLES,
    REFERENCES,
    claims,
)
from insertctl.report.tables import to_markdown
from insertctl.rundir import COLLECT_REMEDY, read_table
from insertctl.stats import mean_interval, wilson

OBJECT_ORDER = ("cylinder", "hex_prism", "elliptical_cylinder", "square_prism", "cuboid",
                "gum_box", "wire_roll", "hollow_box", "star_prism", "flower_prism")  # fmt: skip
PRIMITIVES = ("vertical_press", "arm_tilts", "finger_perturbations")


def _cell(k: int, n: int, paper=None) -> str:
    """`87 % [70, 95] (paper 87 %)`."""
    if n <= 0:
        return "–"
    lo, hi = wilson(k, n)
    text = f"{100 * k / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]"
    return text + (f" (paper {paper:g} %)" if paper is not None else "")


def success_rows(
    episodes: pd.DataFrame, paper: dict | None = None, paper_time: dict | None = None
) -> pd.DataFrame:
    """Per controller and object, and pooled over the objects (`all`): successes over valid
    episodes with the Wilson interval, glances, the mean insertion time (simulated seconds
    over the successful episodes, with its 95 % interval), invalid episodes and the
    classifier's false positives and negatives. `paper`: object -> controller -> (success %,
    glances); `paper_time`: controller -> insertion time (s) over the objects."""
    rows = []
    order = list(dict.fromkeys(episodes["controller"]))
    for controller in order:
        g = episodes[episodes["controller"] == controller]
        objs = [o for o in OBJECT_ORDER if o in set(g["object_name"])]
        objs += sorted(set(g["object_name"]) - set(objs))
        for obj in [*objs, "all"]:
            e = g if obj == "all" else g[g["object_name"] == obj]
            valid = e[~e["invalid"]]
            k, n = int(valid["success"].sum()), len(valid)
            lo, hi = wilson(k, n)
            t, t_lo, t_hi = mean_interval(valid.loc[valid["success"], "sim_time_s"])
            ref = (paper or {}).get(obj, {}).get(controller) if obj != "all" else None
            ref_time = (paper_time or {}).get(controller) if obj == "all" else None
            rows.append(
                {
                    "controller": controller,
                    "object": obj,
                    "successes": k,
                    "trials": n,
                    "invalid": int(e["invalid"].sum()),
                    "success_%": 100.0 * k / n if n else math.nan,
                    "success_lo_%": 100.0 * lo if n else math.nan,
                    "success_hi_%": 100.0 * hi if n else math.nan,
                    "success": _cell(k, n, ref[0] if ref else None),
                    "glances": round(float(valid["n_glances"].mean()), 2) if n else math.nan,
                    "paper_glances": ref[1] if ref else math.nan,
                    "insertion_time_s": round(t, 2),
                    "insertion_time_s_lo": round(t_lo, 2),
                    "insertion_time_s_hi": round(t_hi, 2),
                    "paper_insertion_time_s": ref_time if ref_time is not None else math.nan,
                    "false_positives": int(e.get("false_positives", pd.Series(0)).sum()),
                    "false_negatives": int(e.get("false_negatives", pd.Series(0)).sum()),
                }
            )
    return pd.DataFrame(rows)


def _localisation(models: dict) -> dict:
    tcn = next((m for m in models.values() if m.get("task") == "localisation"), None)
    return (tcn or {}).get("test", {})


def _classifier(models: dict) -> dict:
    clf = next((m for m in models.values() if m.get("task") == "classifier"), None)
    return (clf or {}).get("test", {})


def _header(ctx, title: str) -> str:
    r = ctx.recipe
    head = f"# {r.name}: {title}\n\n"
    return head + (f"{r.description.strip()}\n\n" if r.description else "")


CLASSIFIER_SHOWN = ["primitive", "objects", "glances", "inside", "accuracy", "always_surface"]
CLASSIFIER_NOTE = (
    "\nglances: the held-out test glances scored, spread evenly over the group's objects; "
    "inside: how many of them went into the hole (the rest pressed on the surface); "
    'always_surface: the accuracy of answering "on the surface" to every one of them, the '
    "baseline a classifier has to beat where few glances go in.\n"
)


def report(ctx, episodes: pd.DataFrame, models=None) -> pd.DataFrame:
    """One setting's tables: success per controller and object, and the models' test
    figures; the table named after the recipe's reference."""
    models = models or {}
    reference = ctx.recipe.report.reference
    paper = REFERENCES[reference if reference in POLICY_TABLES else POLICY_TABLES[0]][1]
    if reference in (
        "compliant_hand_table_ii",
        "compliant_hand_hand_study",
        "compliant_hand_settings",
    ):
        prim = COMPLIANT_PAPER_II().get(ctx.recipe.glance.name, {}).get("objects", {})
        paper = {o: {"sl": v} for o, v in prim.items()}
    times = COMPLIANT_HAND_TABLE_IV_TIME_S if reference == "compliant_hand_table_iv" else None
    table = success_rows(episodes, paper, times)
    loc, clf = _localisation(models), _classifier(models)
    tilt = in_grasp_tilt(ctx)
    summary = {
        "primitive": ctx.recipe.glance.name,
        "hand": ctx.recipe.scene.hand.name,
        **{f"loc_{k}": v for k, v in loc.items() if not isinstance(v, dict)},
        **{
            f"loc_obj_{obj}_{k}": v
            for obj, figures in loc.get("per_object", {}).items()
            for k, v in figures.items()
        },
        **{f"clf_{k}_accuracy_%": 100.0 * v["accuracy"] for k, v in clf.items()},
        **{f"clf_{k}_n": v["n"] for k, v in clf.items()},
        **{f"clf_{k}_inside": v["inside"] for k, v in clf.items() if "inside" in v},
        **tilt,
    }
    tables = ctx.run.tables
    name = reference if reference != "none" else "compliant_hand"
    write_text(tables / f"{name}.csv", table.to_csv(index=False))
    write_text(tables / "summary.csv", pd.DataFrame([summary]).to_csv(index=False))
    shown = ["controller", "object", "success", "glances", "paper_glances", "invalid",
             "false_positives", "false_negatives"]  # fmt: skip
    if times:
        shown[5:5] = ["insertion_time_s", "paper_insertion_time_s"]
    text = _header(ctx, REFERENCES.get(reference, ("insertion",))[0]) + to_markdown(table[shown])
    text += (
        "\nsuccess: over valid episodes, with the Wilson 95 % interval; glances: mean over valid "
        "episodes; invalid: the object left the hand or the state exploded; false_positives / "
        "false_negatives: glances the insertion classifier called wrongly (it ends the episode).\n"
    )
    text += _oracle_legend(ctx, models) + _policy_notes(models)
    if times:
        text += (
            "insertion_time_s: simulated seconds from the first glance to the end of a successful "
            "episode, mean over those episodes (the paper's is over its robot's real episodes, "
            "set by its arm's speed).\n"
        )
    if loc:
        text += (
            f"\nLocalisation (TCN, {loc['n']} held-out glances): position {loc['pos_err_mm']:.2f} ± "
            f"{loc['pos_err_std_mm']:.2f} mm, orientation {loc['orn_err_deg']:.2f} ± {loc['orn_err_std_deg']:.2f} deg"
        )
        if math.isfinite(loc.get("pos_err_lo_mm", math.nan)):
            text += (
                f"; the means' 95 % intervals, clustered by the {loc['episodes']} episodes: "
                f"[{loc['pos_err_lo_mm']:.2f}, {loc['pos_err_hi_mm']:.2f}] mm, "
                f"[{loc['orn_err_lo_deg']:.2f}, {loc['orn_err_hi_deg']:.2f}] deg"
            )
        text += ".\n"
    for k, v in clf.items():
        text += f"Classifier on {k.replace('_', ' ')}: {100 * v['accuracy']:.1f} % of {v['n']} glances.\n"
    if tilt:
        text += (
            f"In-grasp tilt under the push-down: median {tilt['tilt_median_deg']:.1f}°, "
            f"90th percentile {tilt['tilt_p90_deg']:.1f}° (collected glances)"
        )
        if "explore_tilt_median_deg" in tilt:
            text += (
                f"; turned further by the exploration: median {tilt['explore_tilt_median_deg']:.1f}°, "
                f"90th percentile {tilt['explore_tilt_p90_deg']:.1f}°"
            )
        text += ".\n"
    if reference in POLICY_TABLES:
        verdicts = policy_claims(reference, table)
        write_text(tables / "claims.csv", verdicts.to_csv(index=False))
        text += "\n## Claims\n\n" + to_markdown(verdicts)
    write_text(tables / f"{name}.md", text)
    if ctx.recipe.report.figures:
        success_interval_figure(table, ctx.run.figures / "success_95ci.png")
        curves_figure(models, ctx.run.figures / "training_curves.png")
        learning_curves_figure(models, ctx.run.figures / "learning_curves.png")
        success_heatmap_figure(episodes, ctx.run.figures / "success_heatmap.png")
        traces_figure({ctx.recipe.glance.name: _collected(ctx)}, ctx.run.figures / "traces.png")
    return table


def _policy_notes(models: dict) -> str:
    """What each trained policy started from and how far its curriculum went: the bootstrap's
    executed first action against SL's on held-out glances, per residual choice (the recipe's
    is the one kept), and the curriculum's level reached and episodes per level."""
    lines = []
    for label, m in models.items():
        if not isinstance(m, dict) or "log" not in m or "method" not in m:
            continue
        said = []
        gap = m.get("bootstrap_heldout_gap_to_sl_mm")
        if gap:
            said.append(
                "bootstrapped from SL, its first action off SL's by "
                + ", ".join(f"{v:.2f} mm ({k})" for k, v in gap.items())
                + " on held-out glances"
            )
        cl = m.get("curriculum_levels")
        if cl:
            per = ", ".join(f"{k}: {v}" for k, v in cl["episodes_per_level"].items())
            said.append(
                f"curriculum level {cl['reached']} of {cl['of']} reached (episodes per level {per})"
            )
        if said:
            lines.append(f"{label}: " + "; ".join(said))
    return ("policies: " + "; ".join(lines) + ".\n") if lines else ""


def _oracle_legend(ctx, models: dict) -> str:
    """What each oracle row is (not in the paper): its aim's noise and its judge."""
    said = []
    for c in ctx.recipe.controllers():
        if not is_ceiling(c.key) or c.name != "oracle":
            continue
        p = c.params
        if p.noise_from and p.noise_from in models:
            mm, deg = sigma_of(models[p.noise_from])
            test = models[p.noise_from]["test"]
            noise = (
                f"aim off by N(0, {mm:.2f} mm) per axis and N(0, {deg:.2f}°), the held-out mean "
                f"errors of {p.noise_from} ({test['pos_err_mm']:.2f} mm, {test['orn_err_deg']:.2f}°)"
            )
        elif p.noise_mm or p.noise_deg:
            noise = f"aim off by N(0, {p.noise_mm:g} mm) per axis and N(0, {p.noise_deg:g}°)"
        else:
            noise = "no noise"
        judge = f"the classifier {p.classifier}" if p.classifier else "ground truth"
        said.append(f"{c.key}: {noise}, ended by {judge}")
    if not said:
        return ""
    return (
        "oracle rows (not in the paper, ceilings, left out of the claims): each move by the "
        f"object's true error read from the simulation; {'; '.join(said)}.\n"
    )


def policy_report(ctx, episodes: pd.DataFrame, models=None) -> pd.DataFrame:
    """Tables III-V: the insertion table, the main one, and the paper's layout beside it."""
    table = insertion_report(ctx, episodes, models)
    report(ctx, episodes, models)
    return table


def COMPLIANT_PAPER_II() -> dict:  # noqa: N802 - the paper's table
    return REFERENCES["compliant_hand_table_ii"][1]


def _paper_mean(values: list) -> float:
    """The paper's figure pooled over objects (each 30 episodes: the mean), NaN unless it has
    every one."""
    return sum(values) / len(values) if values and None not in values else math.nan


def _with_pooled_paper(pooled: pd.DataFrame, table: pd.DataFrame, paper: dict) -> pd.DataFrame:
    """The pooled rows with the paper's success and glances over the same objects, for the
    claims' sizes."""
    objects = [o for o in dict.fromkeys(table["object"]) if o != "all"]
    out = pooled.copy()
    for column, i in (("success_%", 0), ("glances", 1)):
        out[f"paper_{column}"] = [
            _paper_mean([(paper.get(o, {}).get(c) or (None, None))[i] for o in objects])
            for c in out.index
        ]
    return out


def policy_claims(reference: str, table: pd.DataFrame) -> pd.DataFrame:
    """Tables III-V's claims on a table of success per controller and object (its pooled
    "all" rows against the paper's figures over the same objects)."""
    paper = REFERENCES[reference][1]
    pooled = table[table["object"] == "all"].set_index("controller")
    return _check(reference, _with_pooled_paper(pooled, table, paper))


def _check(reference: str, frame: pd.DataFrame) -> pd.DataFrame:
    return check(claims(reference), frame)


def _collected(ctx) -> pd.DataFrame | None:
    path = ctx.rows_path("collect")
    return read_table(path, COLLECT_REMEDY) if path.exists() else None


def in_grasp_tilt(ctx) -> dict:
    """The object's tilt in the grasp under the push-down, over the collected glances that
    met the surface: median and 90th percentile of sqrt(roll^2 + pitch^2) of the loaded
    in-grasp pose relative to the tilt the episode's grasp was given (`init_roll_deg`,
    `init_pitch_deg`: uncertainty.roll_pitch_deg). Not relative to the episode's first
    contact glance: that glance would count as 0 by construction, and in a grasp that seldom
    meets the surface (one contact glance in most episodes) the median would be 0. Beside it,
    where the glances have it, the same of `explore_tilt_deg`: how far the exploration (the
    press, the tilts, the finger perturbations) then turned the object in the grasp."""

    g = _collected(ctx)
    episodes = ctx.episodes_path("collect")
    if g is None or "grasp_roll_deg" not in g or not len(g) or not episodes.exists():
        return {}
    init = read_table(episodes, COLLECT_REMEDY)
    init = init[["episode_id", "init_roll_deg", "init_pitch_deg"]]
    g = g[g["contact"]].merge(init, on="episode_id", how="left", validate="many_to_one")
    tilt = np.hypot(g["grasp_roll_deg"] - g["init_roll_deg"], g["grasp_pitch_deg"] - g["init_pitch_deg"])  # fmt: skip
    if not len(tilt):
        return {}
    out = _median_p90("tilt", tilt)
    if "explore_tilt_deg" in g:
        out |= _median_p90("explore_tilt", g["explore_tilt_deg"])
    return out


def _median_p90(name: str, deg) -> dict:
    return {
        f"{name}_median_deg": float(np.median(deg)),
        f"{name}_p90_deg": float(np.percentile(deg, 90)),
    }


# ---- recipes with variants ---------------------------------------------------------------
def _object_mean(summary, obj: str, key: str, unit: str) -> str:
    """One training object's mean localisation error from a setting's summary ('' where the
    model has none for it)."""
    v = summary.get(f"loc_obj_{obj}_{key}", math.nan)
    return "" if v != v else f"{v:.1f}{unit}"


def table_ii_join(parent, variants: list) -> pd.DataFrame:
    """Table II from one variant per primitive: rows primitive × {position error, orientation
    error, success, glances}, columns the training objects (and all); the classifier table;
    the claims check; the traces of every primitive in one figure."""
    paper_ii = COMPLIANT_PAPER_II()
    rows, wide, clf_rows, collected, success = [], {}, [], {}, []
    for ctx in variants:
        prim = ctx.recipe.glance.name
        every = pd.read_csv(ctx.run.tables / "compliant_hand_table_ii.csv")
        first = every["controller"].iloc[0]
        t = every[every["controller"] == first]  # the recipe's controller (SL)
        others = [c for c in dict.fromkeys(every["controller"]) if c != first]
        success.append(t.assign(controller=prim))
        s = pd.read_csv(ctx.run.tables / "summary.csv").iloc[0]
        ref = paper_ii.get(prim, {})
        by_obj = t.set_index("object")
        objs = [o for o in [*OBJECT_ORDER, "all"] if o in by_obj.index]
        pos = f"{s.get('loc_pos_err_mm', math.nan):.1f} ± {s.get('loc_pos_err_std_mm', math.nan):.1f} mm"
        orn = f"{s.get('loc_orn_err_deg', math.nan):.1f} ± {s.get('loc_orn_err_std_deg', math.nan):.1f}°"
        if ref:
            pos += f" (paper {ref['pos_mm'][0]} ± {ref['pos_mm'][1]})"
            orn += f" (paper {ref['orn_deg'][0]} ± {ref['orn_deg'][1]})"
        rows.append(
            {
                "primitive": prim,
                "metric": "mean error, position",
                **{o: pos if o == "all" else _object_mean(s, o, "pos_mm", " mm") for o in objs},
            }
        )
        if "loc_pos_mae_x_mm" in s and s["loc_pos_mae_x_mm"] == s["loc_pos_mae_x_mm"]:
            rows.append(
                {
                    "primitive": prim,
                    "metric": "mean absolute error, x / y",
                    "all": f"{s['loc_pos_mae_x_mm']:.1f} / {s['loc_pos_mae_y_mm']:.1f} mm",
                }
            )
        rows.append(
            {
                "primitive": prim,
                "metric": "mean error, orientation",
                **{o: orn if o == "all" else _object_mean(s, o, "orn_deg", "°") for o in objs},
            }
        )
        rows.append(
            {"primitive": prim, "metric": "success", **{o: by_obj["success"][o] for o in objs}}
        )
        for c in others:  # the ceilings the recipe adds (not in the paper)
            of = every[every["controller"] == c].set_index("object")
            rows.append({
                "primitive": prim, "metric": f"success, {c}",
                **{o: str(of["success"][o]).split(" (paper")[0] for o in objs if o in of.index},
            })  # fmt: skip
        glances = {}
        for o in objs:
            g = by_obj["glances"][o]
            pg = ref.get("objects", {}).get(o, (None, None))[1] if ref else None
            glances[o] = ("–" if g != g else f"{g:.1f}") + (
                f" (paper {pg})" if pg is not None else ""
            )
        rows.append({"primitive": prim, "metric": "glances", **glances})
        if {"false_positives", "false_negatives"} <= set(by_obj.columns):
            rows.append({
                "primitive": prim, "metric": "classifier false positives / negatives",
                **{o: f"{int(by_obj['false_positives'][o])} / {int(by_obj['false_negatives'][o])}" for o in objs},
            })  # fmt: skip
        k, n = int(by_obj["successes"]["all"]), int(by_obj["trials"]["all"])
        wide[prim] = {
            "pos_err_mm": float(s.get("loc_pos_err_mm", math.nan)),
            # clustered by episode (a model trained before the clustered figures has none)
            "pos_err_mm_lo": float(s.get("loc_pos_err_lo_mm", math.nan)),
            "pos_err_mm_hi": float(s.get("loc_pos_err_hi_mm", math.nan)),
            "success_%": 100.0 * k / n if n else math.nan,
            "successes": k,
            "trials": n,
            "paper_pos_err_mm": ref["pos_mm"][0] if ref else math.nan,
            "paper_success_%": _paper_mean(
                [
                    ref.get("objects", {}).get(o, (None,))[0] if ref else None
                    for o in objs
                    if o != "all"
                ]
            ),
        }
        for where in ("train_objects", "test_objects"):
            acc = s.get(f"clf_{where}_accuracy_%", math.nan)
            n_clf = s.get(f"clf_{where}_n", math.nan)
            ok = int(round(acc * n_clf / 100)) if acc == acc else 0
            inside = s.get(f"clf_{where}_inside", math.nan)
            surface = 100.0 * (n_clf - inside) / n_clf if n_clf and inside == inside else math.nan
            clf_rows.append({
                "primitive": prim, "objects": where.replace("_", " "),
                "glances": n_clf, "inside": inside,
                "accuracy_%": acc,
                "accuracy": _cell(ok, int(n_clf), REFERENCES_CLF()[where]) if acc == acc else "–",
                "always_surface_%": surface,
                "always_surface": "–" if surface != surface else f"{surface:.0f} %",
            })  # fmt: skip
        collected[prim] = _collected(ctx)
    # how far off a glance may land and still go in: the capture bench on this hand (Table
    # III's recipe, whose scene and collection are these), beside the localisation errors
    radii, bench_commit = capture_radii(parent.run.root.parent, "recipes/compliant_hand/table_iii.yaml")  # fmt: skip
    if radii.get(None):
        rows.append({
            "primitive": "any", "metric": "capture radius (capture bench)",
            **{o: "0 mm" if r is None else f"{r:g} mm" for o, r in radii[None].items()},
        })  # fmt: skip
    table = pd.DataFrame(rows).fillna("")
    clf = pd.DataFrame(clf_rows)
    frame = pd.DataFrame.from_dict(wide, orient="index")
    # the classifier claims: pooled over the primitives' classifiers (each variant has one)
    for where in ("train_objects", "test_objects"):
        sub = clf[clf["objects"] == where.replace("_", " ")]
        sub = sub[sub["accuracy_%"].notna()]
        if len(sub):
            k = int(round((sub["accuracy_%"] * sub["glances"] / 100).sum()))
            n = int(sub["glances"].sum())
            lo, hi = wilson(k, n)
            frame.loc[where, ["accuracy_%", "accuracy_%_lo", "accuracy_%_hi"]] = (
                100 * k / n,
                100 * lo,
                100 * hi,
            )
            frame.loc[where, "paper_accuracy_%"] = REFERENCES_CLF().get(where, math.nan)
    verdicts = _check("compliant_hand_table_ii", frame)
    tables = parent.run.tables
    write_text(tables / "compliant_hand_table_ii.csv", table.to_csv(index=False))
    write_text(tables / "compliant_hand_classifier.csv", clf.to_csv(index=False))
    write_text(tables / "claims.csv", verdicts.to_csv(index=False))
    text = _header(parent, "compliant-hand paper, Table II") + to_markdown(table)
    text += (
        "\nMean error: the TCN's localisation error on the held-out glances (mean ± std of the "
        "planar position error's norm, and of the yaw error, over all of them; per object the "
        "mean over that object's glances; the paper gives one value per primitive, and does not "
        "say whether as a norm or per axis: the mean absolute error per axis is beside it). "
        "Classifier false positives / negatives: SL's episodes' glances the insertion "
        "classifier called in while not in (ending the episode) or not in while in. "
        "Success: SL (eq. 2) over valid episodes, with the Wilson 95 % interval; glances: mean over valid episodes. The "
        "claims compare the mean position errors by their 95 % intervals clustered by episode "
        "(the glances of an episode share its grasp), and the classifiers' accuracies by "
        "Wilson intervals.\n"
        f"paper: {REFERENCES['compliant_hand_table_ii'][0]} (real robot), for comparison only.\n"
        + (
            "success, oracle …: not in the paper, ceilings (each primitive's own table says what "
            "each is): each move by the object's true error, off by the aim's noise where the "
            "row names a model's error, over the same starts as SL.\n"
            if any(table["metric"].str.startswith("success, "))
            else ""
        )
        + (
            "capture radius: the capture bench's (`python -m insertctl.bench.capture`, at "
            f"{(bench_commit or 'an unrecorded commit')[:7]}) on this hand, scene and physics "
            "(table_iii.yaml's, whose collection this is): the largest offset from the hole's "
            "centre (yaw exact) from which at least half the attempts still went in, every "
            "smaller one too; what a localisation error may be and SL still insert.\n"
            if radii.get(None)
            else ""
        )
        + "\n## Insertion classifier\n\n"
        + to_markdown(clf[CLASSIFIER_SHOWN])
        + CLASSIFIER_NOTE
    )
    text += "\n## Claims\n\n" + to_markdown(verdicts)
    write_text(tables / "compliant_hand_table_ii.md", text)
    write_text(
        tables / "compliant_hand_classifier.md",
        _header(parent, "insertion classifier")
        + to_markdown(clf[CLASSIFIER_SHOWN])
        + CLASSIFIER_NOTE,
    )
    if parent.recipe.report.figures:
        traces_figure(collected, parent.run.figures / "traces.png")
        # the primitives side by side, bars labelled by primitive instead of controller
        success_interval_figure(pd.concat(success), parent.run.figures / "success_95ci.png")
        localisation_figure(frame, parent.run.figures / "localisation_95ci.png")
    return table


def REFERENCES_CLF() -> dict:  # noqa: N802

    return COMPLIANT_HAND_CLASSIFIER


def capture_radii(out: Path, recipe: str) -> tuple[dict, str | None]:
    """The capture bench's radii (mm) per variant of `recipe` (its path as the bench records
    it, recipes/....yaml; None: a recipe without variants), by object (None: under half went
    in from the hole's centre), from
    `<out>/bench/capture.json` where that is there; and the commit the bench ran at."""
    path = out / "bench" / "capture.json"
    if not path.is_file():
        return {}, None
    bench = json.loads(path.read_text())
    radii: dict[str | None, dict] = {}
    for entry in bench.get("kinds", {}).get("glance_loop", {}).values():
        if entry.get("recipe") == recipe:
            by_object = radii.setdefault(entry.get("variant"), {})
            by_object[entry.get("object")] = entry.get("capture_radius_mm")
    return radii, (bench.get("code") or {}).get("commit")


def hand_study_join(parent, variants: list) -> pd.DataFrame:
    """One row per setting (hand × primitive): localisation error, SL success pooled over the
    objects with its interval, and the in-grasp tilt under the push-down and during the
    exploration."""
    name = parent.recipe.report.reference  # each setting's table, and the joined one
    title = paper_table(parent.recipe).meta.get("title", "one row per setting")
    rows = []
    recipe = Path(parent.loaded.path)  # as the capture bench names it: recipes/<folder>/<file>
    radii, bench_commit = capture_radii(
        parent.run.root.parent, f"recipes/{recipe.parent.name}/{recipe.name}"
    )
    for ctx in variants:
        t = pd.read_csv(ctx.run.tables / f"{name}.csv")
        s = pd.read_csv(ctx.run.tables / "summary.csv").iloc[0]
        pooled_all = t[t["object"] == "all"].set_index("controller")
        pooled = pooled_all.loc["sl"] if "sl" in pooled_all.index else pooled_all.iloc[0]
        ceilings = {
            f"{c}_success": pooled_all.loc[c, "success"] for c in pooled_all.index if is_ceiling(c)
        }
        rows.append({
            "setting": ctx.variant,
            "hand": s["hand"],
            "primitive": s["primitive"],
            "pos_err_mm": s.get("loc_pos_err_mm", math.nan),
            "pos_err_std_mm": s.get("loc_pos_err_std_mm", math.nan),
            "pos_err_lo_mm": s.get("loc_pos_err_lo_mm", math.nan),
            "pos_err_hi_mm": s.get("loc_pos_err_hi_mm", math.nan),
            "orn_err_deg": s.get("loc_orn_err_deg", math.nan),
            "orn_err_lo_deg": s.get("loc_orn_err_lo_deg", math.nan),
            "orn_err_hi_deg": s.get("loc_orn_err_hi_deg", math.nan),
            **_capture_columns(list(radii.get(ctx.variant, {}).values())),
            "sl_success": pooled["success"],
            "sl_success_%": pooled["success_%"],
            "invalid": int(pooled["invalid"]),
            **ceilings,
            "tilt_median_deg": s.get("tilt_median_deg", math.nan),
            "tilt_p90_deg": s.get("tilt_p90_deg", math.nan),
            "explore_tilt_median_deg": s.get("explore_tilt_median_deg", math.nan),
            "explore_tilt_p90_deg": s.get("explore_tilt_p90_deg", math.nan),
        })  # fmt: skip
    table = pd.DataFrame(rows)
    tables = parent.run.tables
    write_text(tables / f"{name}.csv", table.to_csv(index=False))
    text = _header(parent, title) + to_markdown(table.round(2))
    text += (
        "\npos_err / orn_err: the TCN's localisation error on held-out glances (lo, hi: the "
        "mean's 95 % interval, clustered by episode); sl_success: SL "
        "over valid episodes on the training objects, Wilson 95 % interval; invalid: episodes "
        "whose object left the hand; tilt: the object's tilt in the grasp under the push-down "
        "(median and 90th percentile over the collected glances); explore_tilt: the largest "
        "further turn in the grasp during each glance's exploration (the same statistics).\n"
    )
    if "capture_min_mm" in table.columns:
        text += (
            "capture_min / capture_max: the capture bench's radius (`python -m "
            "insertctl.bench.capture`, at "
            f"{(bench_commit or 'an unrecorded commit')[:7]}), the least and greatest over the "
            "objects: the largest offset from the hole's centre (yaw exact) from which at least "
            "half the attempts still went in, every smaller one too (0: not even from the "
            "centre); what a localisation error may be and SL still insert.\n"
        )
    if any(c.endswith("_success") and c != "sl_success" for c in table.columns):
        text += (
            "oracle_success, oracle_tcn_success: not in the paper, ceilings over the same starts "
            "as SL: each move by the object's true error, and off by the setting's own TCN's "
            "held-out mean error (each setting's table says the noise); ground truth ends both.\n"
        )
    write_text(tables / f"{name}.md", text)
    return table


def _capture_columns(radii: list | None) -> dict:
    """capture_min_mm / capture_max_mm over a setting's objects (a radius of None, under half
    captured from the centre, counts 0); none where the bench has not measured the setting."""
    if not radii:
        return {}
    values = [0.0 if r is None else float(r) for r in radii]
    return {"capture_min_mm": min(values), "capture_max_mm": max(values)}


# ---- figures -------------------------------------------------------------------------------
def success_interval_figure(table: pd.DataFrame, path) -> None:
    t = table[table["object"] != "all"]
    objects = list(dict.fromkeys(t["object"]))
    controllers = list(dict.fromkeys(t["controller"]))
    width = 0.8 / max(len(controllers), 1)
    fig, ax = plt().subplots(figsize=(1.8 + 1.4 * len(objects), 3.2), dpi=120)
    for i, c in enumerate(controllers):
        rows = t[t["controller"] == c].set_index("object")
        x = [k + i * width for k in range(len(objects))]
        v = [rows["success_%"].get(o, math.nan) for o in objects]
        lo = [v[j] - rows["success_lo_%"].get(o, math.nan) for j, o in enumerate(objects)]
        hi = [rows["success_hi_%"].get(o, math.nan) - v[j] for j, o in enumerate(objects)]
        # rounding can put a bound a hair past the rate, and an object with no valid episode
        # has none: matplotlib wants non-negative, finite error bars
        err = np.nan_to_num(np.maximum([lo, hi], 0.0), nan=0.0)
        ax.bar(x, np.nan_to_num(v, nan=0.0), width, yerr=err, capsize=3, label=c)
    ax.set_xticks(
        [k + width * (len(controllers) - 1) / 2 for k in range(len(objects))], objects, fontsize=8
    )
    ax.set_ylabel("success (%), 95 % interval")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, path)


def localisation_figure(frame: pd.DataFrame, path) -> None:
    """The TCN's mean position error per primitive (rows of `frame` with `pos_err_mm`), with
    its 95 % interval clustered by episode."""

    rows = frame[frame["pos_err_mm"].notna()]
    v = rows["pos_err_mm"].to_numpy(float)
    err = np.nan_to_num(
        np.maximum([v - rows["pos_err_mm_lo"].to_numpy(float), rows["pos_err_mm_hi"] - v], 0.0)
    )
    fig, ax = plt().subplots(figsize=(1.6 + 1.2 * len(rows), 3.2), dpi=120)
    ax.bar(range(len(rows)), v, 0.6, yerr=err, capsize=4)
    ax.set_xticks(range(len(rows)), list(rows.index), fontsize=8)
    ax.set_ylabel("position error (mm), 95 % interval")
    ax.set_ylim(0, None)
    fig.tight_layout()
    save(fig, path)


def curves_figure(models: dict, path) -> None:
    curves = {k: m["curve"] for k, m in models.items() if m.get("curve")}
    if not curves:
        path.unlink(missing_ok=True)
        return
    fig, axes = plt().subplots(
        1, len(curves), figsize=(3.6 * len(curves), 3.0), dpi=120, squeeze=False
    )
    for ax, (name, curve) in zip(axes[0], curves.items(), strict=True):
        ep = [c["epoch"] for c in curve]
        ax.plot(ep, [c["train_loss"] for c in curve], label="train")
        ax.plot(ep, [c["val_loss"] for c in curve], label="validation")
        ax.set_yscale("log")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("epoch")
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel("loss")
    fig.tight_layout()
    save(fig, path)


def learning_curves_figure(models: dict, path, window: int = 10) -> None:
    """Per trained RL policy: success over the last `window` training episodes and the
    episode return against the episode, the curriculum's level changes marked."""

    logs = {k: m["log"] for k, m in models.items() if m.get("log")}
    if not logs:
        path.unlink(missing_ok=True)
        return
    fig, axes = plt().subplots(
        2, len(logs), figsize=(3.8 * len(logs), 4.6), dpi=120, squeeze=False, sharex="col"
    )
    for col, (name, log) in enumerate(logs.items()):
        ep = np.array([r["episode"] + 1 for r in log])
        ok = np.array([float(r["success"]) for r in log])
        rate = np.array([ok[max(0, i - window + 1) : i + 1].mean() for i in range(len(ok))])
        top, bottom = axes[0][col], axes[1][col]
        top.plot(ep, 100 * rate)
        top.set_ylim(-5, 105)
        top.set_title(name, fontsize=9)
        bottom.plot(ep, [r["return"] for r in log], lw=0.8)
        bottom.set_xlabel("training episode")
        levels = [r["level"] for r in log]
        for i in range(1, len(levels)):
            if levels[i] != levels[i - 1]:
                for ax in (top, bottom):
                    ax.axvline(ep[i], color="0.6", lw=0.8, ls="--")
                top.text(ep[i], 100, f" L{levels[i]}", fontsize=7, va="top")
        frozen = [r["episode"] + 1 for r in log if r["frozen"]]
        if frozen:
            top.axvspan(0, max(frozen), color="0.9", lw=0)
    axes[0][0].set_ylabel(f"success, last {window} (%)")
    axes[1][0].set_ylabel("return (eq. 3)")
    fig.tight_layout()
    save(fig, path)


HEATMAP_CONTROLLERS = ("resrl_cl", "sl")


def success_heatmap_figure(episodes: pd.DataFrame, path, bins: int = 4) -> None:
    """The paper's Fig. 7: success rate over the initial position-error norm (mm) and
    orientation-error norm (deg), one panel per controller among ResRL + CL and SL; valid
    episodes, equal-width bins over the range the recipe drew, the count in each cell."""

    shown = [c for c in HEATMAP_CONTROLLERS if c in set(episodes["controller"])]
    if not shown:
        path.unlink(missing_ok=True)
        return
    valid = episodes[~episodes["invalid"]]
    pos = np.hypot(valid["init_x_mm"], valid["init_y_mm"])
    orn = valid["init_yaw_deg"].abs()
    pos_edges = np.linspace(0, max(float(pos.max()), 1e-9), bins + 1)
    orn_edges = np.linspace(0, max(float(orn.max()), 1e-9), bins + 1)
    fig, axes = plt().subplots(
        1, len(shown) + 1, figsize=(3.6 * len(shown) + 0.6, 3.2), dpi=120, squeeze=False,
        gridspec_kw={"width_ratios": [1] * len(shown) + [0.06]},
    )  # fmt: skip
    for ax, name in zip(axes[0], shown, strict=False):
        mask = (valid["controller"] == name).to_numpy()
        pi = np.clip(np.digitize(pos[mask], pos_edges) - 1, 0, bins - 1)
        oi = np.clip(np.digitize(orn[mask], orn_edges) - 1, 0, bins - 1)
        ok = valid["success"].to_numpy()[mask]
        n = np.zeros((bins, bins))
        k = np.zeros((bins, bins))
        np.add.at(n, (oi, pi), 1)
        np.add.at(k, (oi, pi), ok)
        rate = np.where(n > 0, 100 * k / np.maximum(n, 1), np.nan)
        im = ax.imshow(rate, origin="lower", vmin=0, vmax=100, cmap="viridis", aspect="auto",
                       extent=(pos_edges[0], pos_edges[-1], orn_edges[0], orn_edges[-1]))  # fmt: skip
        for i in range(bins):
            for j in range(bins):
                if n[i, j]:
                    x = (pos_edges[j] + pos_edges[j + 1]) / 2
                    y = (orn_edges[i] + orn_edges[i + 1]) / 2
                    ax.text(x, y, f"{int(k[i, j])}/{int(n[i, j])}", ha="center", va="center",
                            fontsize=7, color="w")  # fmt: skip
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("initial position error |(x, y)| (mm)")
    axes[0][0].set_ylabel("initial orientation error |θ| (deg)")
    fig.colorbar(im, cax=axes[0][-1], label="success (%)")
    save(fig, path)


def traces_figure(collected: dict, path) -> None:
    """Example traces per primitive: the torque about the wrist's x axis through the glance
    (push-down and exploration) for glances at several errors along x, one panel each."""

    panels = {k: v for k, v in collected.items() if v is not None and len(v)}
    if not panels:
        path.unlink(missing_ok=True)
        return
    fig, axes = plt().subplots(
        1, len(panels), figsize=(3.8 * len(panels), 3.0), dpi=120, squeeze=False
    )
    for ax, (prim, g) in zip(axes[0], panels.items(), strict=True):
        g = g[
            g["contact"] & ~g["inserted"] & (g["err_y_mm"].abs() < 4) & (g["err_yaw_deg"].abs() < 4)
        ]
        picks = []
        for target in (-12, -5, 5, 12):
            if len(g):
                picks.append(g.iloc[int((g["err_x_mm"] - target).abs().argmin())])
        for row in picks:
            samples = np.asarray(row["samples"], dtype=float).reshape(-1, 6)
            phases = np.asarray(row["phases"])
            part = samples[phases >= 2]
            t = np.arange(len(part)) / 100.0
            ax.plot(t, part[:, 3], label=f"x {row['err_x_mm']:+.0f} mm")
        ax.set_title(prim.replace("_", " "), fontsize=9)
        ax.set_xlabel("time from the push-down (s)")
        if picks:
            ax.legend(fontsize=7)
    axes[0][0].set_ylabel("torque about x (N·m)")
    fig.tight_layout()
    save(fig, path)
