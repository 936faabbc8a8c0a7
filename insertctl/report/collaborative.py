"""The collaborative kind's report: the table of Table I / II (success with its 95 % interval,
completion time with failures counted as the trial's time, contact force and torque norms
during insertion, mean (std) over the samples), the paper's values beside ours, the claims
check, and the figures: x-y force over time of a successful D and E insertion (Fig. 7), the
wrench states visited in training against those of the first controller's trials (Fig. 8),
and the BIC curve of every GMM."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from insertctl.atomic import write_text
from insertctl.report.claims import check, is_ceiling
from insertctl.report.insertion import header
from insertctl.report.paper import table_name
from insertctl.report.plotting import plt as pyplot
from insertctl.report.plotting import save
from insertctl.report.references import REFERENCES, claims
from insertctl.report.tables import to_markdown
from insertctl.rundir import COLLECT_REMEDY, read_table
from insertctl.stats import interval_text


def summary(episodes: pd.DataFrame, samples: pd.DataFrame, trial_s: float) -> pd.DataFrame:
    """One row per controller label (eval order), with `successes` and `trials`. An invalid
    trial (the peg flung off at an exploding speed, as a wild reference rotation does) counts
    as a failure; its samples are left out of the force and torque norms."""
    rows = []
    for label, g in episodes.groupby("controller", sort=False):
        valid = g[~g["invalid"]]
        ok = int(valid["success"].sum())
        n = len(g)
        time = np.where(g["success"] & ~g["invalid"], g["time_s"], trial_s)
        w = samples[samples["episode_id"].isin(valid["episode_id"])]
        force = np.linalg.norm(w[["f_x_n", "f_y_n", "f_z_n"]].to_numpy(float), axis=1)
        torque = np.linalg.norm(w[["t_x_nm", "t_y_nm", "t_z_nm"]].to_numpy(float), axis=1)
        aim = aim_cos(w)
        rows.append({
            "scheme": label,
            "trials": n,
            "invalid": n - len(valid),
            "found_%": round(100.0 * g["found"].mean(), 1) if n else np.nan,
            # older runs did not record the ground truth at the find
            "false_find_%": (
                round(100.0 * g["false_find"].mean(), 1) if n and "false_find" in g else np.nan
            ),
            "collapsed_%": round(100.0 * g["collapsed"].mean(), 1) if n else np.nan,
            "successes": ok,
            "success_%": round(100.0 * ok / n, 1) if n else np.nan,
            "success_95ci_%": interval_text(ok, n),
            "time_s": round(float(time.mean()), 2) if n else np.nan,
            "time_std_s": round(float(time.std()), 2) if n else np.nan,
            "aim_cos": round(aim, 2) + 0.0 if np.isfinite(aim) else "–",  # + 0.0: no "-0"
            "force_n": _mean_std(force),
            "torque_nm": _mean_std(torque, 3),
        })  # fmt: skip
    return pd.DataFrame(rows)


AXIS_ERROR = ["e_x_rad", "e_y_rad", "e_z_rad"]


def aim_cos(samples: pd.DataFrame, omega=("w_x_rad_s", "w_y_rad_s", "w_z_rad_s")) -> float:
    """How well the angular velocities aim: the mean of cos(ω, e) over the samples where the
    peg is more than 1° off the hole's axis (e, the rotation that would put it on it) and ω is
    not zero; 1 for an ω that always turns the peg straight towards the axis, 0 for one
    unrelated to it. NaN where no sample qualifies (or older runs, which did not log e)."""
    if not set(AXIS_ERROR) <= set(samples.columns):
        return math.nan
    w = samples[list(omega)].to_numpy(float)
    e = samples[AXIS_ERROR].to_numpy(float)
    nw, ne = np.linalg.norm(w, axis=1), np.linalg.norm(e, axis=1)
    use = (ne > math.radians(1.0)) & (nw > 1e-9)
    if not use.any():
        return math.nan
    return float(np.mean(np.sum(w[use] * e[use], axis=1) / (nw[use] * ne[use])))


def _mean_std(values: np.ndarray, digits: int = 2) -> str:
    if not len(values):
        return "–"
    return f"{values.mean():.{digits}f} ({values.std():.{digits}f})"


def _pair(v) -> str:
    return f"{v[0]:g} ({v[1]:g})" if isinstance(v, tuple) else f"{v:g}"


def with_paper(table: pd.DataFrame, reference: str) -> pd.DataFrame:
    if reference == "none":
        return table
    paper = REFERENCES[reference][1]
    out = table.copy()
    for col in ("model_k", "success_%", "time_s", "force_n", "torque_nm"):
        out[f"paper_{col}"] = [
            _pair(paper[s][col]) if col in paper.get(s, {}) else "–" for s in table["scheme"]
        ]
    return out


def report(ctx, episodes: pd.DataFrame, models: dict) -> pd.DataFrame:
    r = ctx.recipe
    reference = r.report.reference
    remedy = "run `eval --resume` to rebuild it"
    samples = read_table(ctx.rows_path("eval"), remedy)
    table = summary(episodes, samples, r.kind.params.trial_s)
    uses = {c.key: getattr(c.params, "model", None) for c in r.controllers()}
    # K chosen by BIC for the GMM each scheme draws on (A draws on none)
    table.insert(
        1, "model_k", [models[uses[s]]["k"] if uses.get(s) else "–" for s in table["scheme"]]
    )
    table = with_paper(table, reference)
    name = table_name(r)
    tables = ctx.run.tables
    write_text(tables / f"{name}.csv", table.to_csv(index=False))
    verdicts = check(claims(reference), table.set_index("scheme"))
    write_text(tables / "claims.csv", verdicts.to_csv(index=False))
    text = header(ctx, REFERENCES[reference][0] if reference != "none" else "insertion")
    text += to_markdown(table) + _legend(
        reference, r.kind.params.trial_s, r.kind.params.collapse_deg, list(table["scheme"])
    )
    collect_rows = ctx.rows_path("collect")
    collected = read_table(collect_rows, COLLECT_REMEDY) if collect_rows.exists() else None
    attempts = ctx.episodes_path("collect")
    text += _demonstrations(
        models, r.kind.params, pd.read_parquet(attempts) if attempts.exists() else None
    )
    text += _aims(models, collected) if collected is not None else ""
    text += _preparation(r.kind.params)
    if len(verdicts):
        text += "\n## Claims\n\n" + to_markdown(verdicts)
    write_text(tables / f"{name}.md", text)
    figures = [ctx.run.figures / f for f in ("forces.png", "wrench_states.png", "bic.png")]
    if r.report.figures:
        _forces_figure(episodes, samples, figures[0])
        _wrench_states_figure(episodes, samples, collected, models, r, figures[1])
        _bic_figure(models, figures[2])
    else:
        for f in figures:
            f.unlink(missing_ok=True)  # a figure of an older table would mislead
    return table


def _attempts(m: dict, collected: pd.DataFrame | None):
    """The collect stage's attempts up to each object's last demonstration the GMM took, from
    its episode records: those whose search failed left no samples for the fit to count."""
    if collected is None or "episodes" not in m:
        return m.get("n_attempts")
    chosen = collected[collected["episode_id"].isin(m["episodes"])]
    last = chosen.groupby("object_name")["episode_id"].max()
    mine = collected[collected["object_name"].isin(last.index)]
    return int((mine["episode_id"] <= mine["object_name"].map(last)).sum())


def _demonstrations(models: dict, p, collected: pd.DataFrame | None = None) -> str:
    """What each GMM was fitted on: its completed demonstrations of the attempts collected
    (`collected`: the collect stage's episode records), where the teacher held the robot,
    and what the wrench holds."""
    said = []
    for label, m in models.items():
        if not (isinstance(m, dict) and "n_demonstrations" in m):
            continue
        attempts = _attempts(m, collected)
        said.append(
            f"{label}: K = {m['k']}"
            + (
                f" (on every {m['bic_decimated']['every']}th sample, {m['k_decimated']})"
                if "k_decimated" in m
                else ""
            )
            + f" from {m['n_demonstrations']} demonstrations"
            + (f" of {attempts} attempts" if attempts is not None else "")
        )
    if not said:
        return ""
    grip = (
        "the flange, above the wrist sensor"
        if p.teacher_grip == "flange"
        else "the holder, below the wrist sensor"
    )
    wrench = (
        "zeroed with the peg hanging in free space at the start (the weight's force out of it; "
        "its moment changes as the peg turns, as a real zeroed sensor feels)"
        if p.tare_sensor
        else "with the peg's weight in it"
    )
    return f"models: {'; '.join(said)}; the teacher grasps {grip}; the wrench φ is {wrench}.\n"


def _aims(models: dict, collected: pd.DataFrame) -> str:
    """Where the teacher's ω and each GMM's regression aim on the demonstrations it was fitted
    on (`aim_cos`; a model that does not list them: the completed ones of its objects):
    whether the map learned to turn the peg towards the axis on the very states it learned."""
    from insertctl.model.gmm import PHI, ConditionalGMM

    said = []
    for label, m in models.items():
        if not isinstance(m, dict) or "means" not in m:
            continue
        if "episodes" in m:
            demos = collected[collected["episode_id"].isin(m["episodes"])]
        else:
            done = collected[collected["episode_success"].astype(bool)]
            demos = done[done["object_name"].isin(m.get("objects", []))]
        teacher = aim_cos(demos)
        if not np.isfinite(teacher):
            continue
        cond = ConditionalGMM(m["weights"], m["means"], m["covariances"], in_dims=6)
        phi = demos[PHI].to_numpy(float)
        gmr = pd.DataFrame(cond.gmr_many(phi), columns=["g_x", "g_y", "g_z"])
        gmr[AXIS_ERROR] = demos[AXIS_ERROR].to_numpy(float)
        said.append(
            f"{label}: the teacher's ω {teacher:.2f}, the GMR of its wrench {aim_cos(gmr, ('g_x', 'g_y', 'g_z')):.2f}"
        )
    if not said:
        return ""
    return f"aim_cos on the demonstrations each GMM was fitted on: {'; '.join(said)}.\n"


def _preparation(p) -> str:
    """What the arm holds after the search."""
    held = (
        "the flange"
        if p.held_mm is None
        else f"the point {p.held_mm:g} mm up the peg's axis from its tip"
    )
    return (
        f"after the search: the controller keeps the x-y of {held} while the reference "
        f"orientation turns (the paper does not say which point; chosen by the oracle's success).\n"
    )


def _legend(reference: str, trial_s: float, collapse: float, labels: list[str]) -> str:
    lines = [
        "",
        f"success_%: fully inserted within {trial_s:g} s after the search, over all trials (an invalid one, the peg flung off at an exploding speed or full depth through the wall, is a failure); 95ci: Wilson interval; "
        f"model_k: components of the scheme's GMM, chosen by BIC; found_%: the spiral search found the hole; false_find_%: it said found with no part of the peg's end face in the hole (ground truth); collapsed_%: the trial ended with the peg turned over {collapse:g}° off the hole axis (fallen sideways out of the hole); aim_cos: how well the scheme's ω̂ aims at the hole's axis, the mean cos(ω̂, e) over the samples with the peg over 1° off it (e: the rotation onto the axis, ground truth; 1 straight at it, 0 unrelated, – for ω̂ = 0); time_s: completion time, failures counted as "
        f"{trial_s:g} s; force_n, torque_nm: norms of the wrist wrench during insertion, mean (std) "
        "over the 100 Hz samples of the valid trials.",
    ]
    if reference != "none":
        lines.append(
            f"paper_*: {REFERENCES[reference][0]} (real Barrett WAM, human demonstrations), for comparison only."
        )
    if any(is_ceiling(x) for x in labels):
        lines.append(
            "oracle: not in the paper, a ceiling: the reference turned towards the hole axis from the peg's true pose (ω̂ = k·e), what the arm and the contact allow once the orientation is corrected perfectly; the claims compare the paper's schemes only."
        )
    return "\n".join(lines) + "\n"


def _forces_figure(episodes, samples, path) -> None:
    """Fig. 7: x and y force over time of one successful insertion per scheme D and E (the
    first two labels with a success where there is no D or E)."""
    plt = pyplot()
    ok = episodes[episodes["success"]]
    labels = [x for x in ("D", "E") if x in set(ok["controller"])]
    labels = labels or list(dict.fromkeys(ok["controller"]))[:2]
    fig, axes = plt.subplots(1, max(1, len(labels)), figsize=(4.2 * max(1, len(labels)), 3), dpi=120, squeeze=False)  # fmt: skip
    for ax, label in zip(axes[0], labels, strict=False):  # one empty axis when none
        eid = int(ok[ok["controller"] == label]["episode_id"].iloc[0])
        w = samples[samples["episode_id"] == eid]
        t = w["t_s"] - w["t_s"].iloc[0]
        ax.plot(t, w["f_x_n"], label="force x")
        ax.plot(t, w["f_y_n"], label="force y")
        ax.set_title(f"{label}: successful insertion (episode {eid})", fontsize=9)
        ax.set_xlabel("time after the search (s)")
        ax.set_ylabel("force (N)")
        ax.legend(fontsize=8)
    if not labels:
        axes[0][0].text(0.5, 0.5, "no successful insertion", ha="center", va="center")
    save(fig, path)


def _wrench_states_figure(episodes, samples, collected, models, recipe, path) -> None:
    """Fig. 8: force x-y and torque x-y visited in training (the first controller's model's
    demonstrations) against those of the first controller's successful trials (all trials
    where none succeeded)."""
    plt = pyplot()
    first = recipe.controller
    model = models.get(getattr(first.params, "model", ""), {})
    train = collected[
        collected["object_name"].isin(model.get("objects", collected["object_name"].unique()))
    ]
    mine = episodes[episodes["controller"] == first.key]
    chosen = mine[mine["success"]] if mine["success"].any() else mine
    trials = samples[samples["episode_id"].isin(chosen["episode_id"].head(2))]
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.6), dpi=120)
    for ax, (x, y, what) in zip(axes, [("f_x_n", "f_y_n", "force (N)"), ("t_x_nm", "t_y_nm", "torque (N·m)")], strict=True):  # fmt: skip
        ax.scatter(train[x], train[y], s=2, color="0.7", label="training (demonstrations)")
        for eid, g in trials.groupby("episode_id"):
            ax.plot(g[x], g[y], lw=1, label=f"{first.key} trial (episode {eid})")
        ax.set_xlabel(f"{what}, x")
        ax.set_ylabel(f"{what}, y")
    axes[0].legend(fontsize=7)
    save(fig, path)


def _bic_figure(models: dict, path) -> None:
    """BIC against K for every GMM: on all the 100 Hz samples (the fit's, left) and on every
    n-th sample (right, where the model has that sweep), each with its chosen K."""
    plt = pyplot()
    thin = any("bic_decimated" in m for m in models.values() if isinstance(m, dict))
    fig, axes = plt.subplots(
        1, 2 if thin else 1, figsize=(8.6 if thin else 4.6, 3.2), dpi=120, squeeze=False
    )
    for name, m in models.items():
        if not isinstance(m, dict) or "bic" not in m:
            continue
        sweeps = [(axes[0, 0], m["bic"], m["k"], "all samples")]
        if thin and "bic_decimated" in m:
            d = m["bic_decimated"]
            sweeps.append((axes[0, 1], d, m["k_decimated"], f"every {d['every']}th sample"))
        for ax, sweep, k, what in sweeps:
            ax.plot(sweep["k"], sweep["bic"], marker="o", ms=3, label=f"{name} (K = {k})")
            ax.axvline(k, color="0.6", lw=0.8, ls="--")
            ax.set_title(what, fontsize=9)
    for ax in axes[0]:
        ax.set_xlabel("components K")
        ax.set_ylabel("BIC")
        ax.legend(fontsize=8)
    save(fig, path)
