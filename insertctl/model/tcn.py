"""The TCN of the compliant-hand paper (Sec. III-D, III-F, IV-A), in torch.

f_sl: o_t (K encoded F/T samples × 6 axes) → ẽ_t = (x, y, theta), eq. (2)'s model; and the
insertion classifier: o_t → P(inside the hole). Three residual blocks of dilated causal 1-D
convolutions (128 channels, dilations 1, 2, 4), the last time step, then FC and tanh
(regression) or a sigmoid (classifier). Inputs are standardised per axis, regression targets
scaled into tanh's range; the statistics are saved with the weights.

Data: the collect stage's glances. Localisation trains on glances that met the surface and did
not go in; the classifier on balanced inside / outside glances. Episodes of the held-out split
(`collect.test_episodes_per_object`, and `collect.test_object_episodes` for the novel objects,
seeded apart) give the test figures; a share of the training episodes is the validation set of
early stopping.
"""

from __future__ import annotations

import numpy as np

from insertctl.model.params import TCNParams
from insertctl.model.training import EarlyStopping, set_threads
from insertctl.stats import mean_interval

TARGETS = ("err_x_mm", "err_y_mm", "err_yaw_deg")


def _torch():
    import torch
    from torch import nn

    return torch, nn


def build_tcn(arch: dict):
    """The network from its settings (saved in the model record)."""
    torch, nn = _torch()

    class CausalConv(nn.Module):
        def __init__(self, c_in, c_out, k, dilation):
            super().__init__()
            self.pad = (k - 1) * dilation
            self.conv = nn.Conv1d(c_in, c_out, k, dilation=dilation)

        def forward(self, x):
            return self.conv(nn.functional.pad(x, (self.pad, 0)))

    class Block(nn.Module):
        def __init__(self, c_in, c_out, k, dilation, dropout):
            super().__init__()
            self.net = nn.Sequential(
                CausalConv(c_in, c_out, k, dilation),
                nn.ReLU(),
                nn.Dropout(dropout),
                CausalConv(c_out, c_out, k, dilation),
                nn.ReLU(),
                nn.Dropout(dropout),
            )
            self.skip = nn.Conv1d(c_in, c_out, 1) if c_in != c_out else nn.Identity()

        def forward(self, x):
            return torch.relu(self.net(x) + self.skip(x))

    class TCN(nn.Module):
        def __init__(self):
            super().__init__()
            c = arch["channels"]
            blocks, c_in = [], arch["inputs"]
            for i in range(arch["blocks"]):
                blocks.append(Block(c_in, c, arch["kernel_size"], 2**i, arch["dropout"]))
                c_in = c
            self.blocks = nn.Sequential(*blocks)
            self.head = nn.Linear(c, arch["outputs"])
            self.classifier = arch["task"] == "classifier"

        def forward(self, x):  # x: (B, K, 6)
            h = self.blocks(x.transpose(1, 2))[:, :, -1]
            out = self.head(h)
            return out if self.classifier else torch.tanh(out)  # classifier: logits

    return TCN()


def observations(rows) -> np.ndarray:
    """The encoded glances of the rows: (glances, K bins, 6 wrench axes)."""
    k = int(rows["obs_bins"].iloc[0])
    return np.stack([np.asarray(o, dtype=np.float32).reshape(k, -1) for o in rows["obs"]])


def _select(glances, params: TCNParams):
    g = glances
    if params.task == "localisation":
        g = g[g["contact"] & ~g["inserted"]]
    return g


def _balanced(g, rng: np.random.Generator):
    """Equal inside and outside glances: the smaller class whole, the larger sampled down."""
    inside, outside = g[g["inserted"]], g[~g["inserted"]]
    n = min(len(inside), len(outside))
    pick = lambda d: d.iloc[np.sort(rng.choice(len(d), n, replace=False))] if len(d) > n else d  # noqa: E731
    return pick(inside), pick(outside)


def _first_episodes(g, n):
    """The rows of each object's first `n` episodes (by episode id, the collection's order)."""
    if n is None:
        return g
    return g[g.groupby("object_name", sort=False)["episode_id"].rank(method="dense") <= n]


def _cap_per_object(g, cap):
    if cap is None:
        return g
    return g.groupby("object_name", sort=False, group_keys=False).head(cap)


def _even_over_objects(g, cap):
    """At most `cap` rows spread as evenly over the objects as their counts allow (each
    object's first rows, taken in turn), kept in their order. The rows come object by
    object, so the first `cap` rows would test only the first objects."""
    if cap is None or len(g) <= cap:
        return g
    turn = g.groupby("object_name", sort=False).cumcount().to_numpy()
    return g.iloc[np.sort(np.argsort(turn, kind="stable")[:cap])]


def classifier_glances(train_all, params: TCNParams, rng: np.random.Generator):
    """The classifier's training (and validation) glances: balanced inside / outside, at most
    `params.train_glances` in all, each class spread evenly over the objects."""
    import pandas as pd

    inside, outside = _balanced(train_all, rng)
    if min(len(inside), len(outside)) < 2:
        raise ValueError(
            "tcn classifier: fewer than 2 glances inside the hole collected; raise collect.policy.params.inside_fraction"
        )
    if params.train_glances is not None:
        inside, outside = (
            _even_over_objects(p, params.train_glances // 2) for p in (inside, outside)
        )
    return pd.concat([inside, outside]).sort_index()


def split_glances(glances, params: TCNParams):
    """(training, held-out) glances of a fit, before the classifier's balancing: the training
    split's first episodes per object, capped per object for localisation; the held-out
    split's glances the task reads, all of them (the test figures choose among them)."""
    import pandas as pd

    split = glances["split"] if "split" in glances else pd.Series("train", index=glances.index)
    train_all = _select(
        _first_episodes(glances[split == "train"], params.max_episodes_per_object), params
    )
    if params.task == "localisation":
        train_all = _cap_per_object(train_all, params.max_glances_per_object)
    return train_all, _select(glances[split == "test"], params)


def localisation_test(test_all, params: TCNParams, objects: list[str]):
    """The held-out glances a localisation fit is scored on: those of the objects it learnt
    (novel objects test the classifier), at most `test_glances`, evenly over the objects."""
    return _even_over_objects(test_all[test_all["object_name"].isin(objects)], params.test_glances)


def fit_tcn(glances, params: TCNParams) -> dict:
    torch, nn = _torch()
    set_threads(torch, params.threads)
    torch.manual_seed(params.seed)
    rng = np.random.default_rng(params.seed)
    train_all, test_all = split_glances(glances, params)
    if params.task == "classifier":
        train_all = classifier_glances(train_all, params, rng)
    if len(train_all) < 4:
        raise ValueError(f"tcn {params.task}: fewer than 4 training glances collected")
    # validation: whole episodes, so that glances of one episode are not on both sides
    episodes = np.unique(train_all["episode_id"].to_numpy())
    n_val = max(1, int(round(params.validation_fraction * len(episodes))))
    val_eps = (
        set(rng.choice(episodes, n_val, replace=False).tolist()) if len(episodes) > 1 else set()
    )
    is_val = train_all["episode_id"].isin(val_eps).to_numpy()
    if is_val.all() or not is_val.any():
        is_val = np.zeros(len(train_all), bool)
        is_val[rng.choice(len(train_all), max(1, len(train_all) // 7), replace=False)] = True
    x_all = observations(train_all)
    mean = x_all[~is_val].reshape(-1, x_all.shape[2]).mean(axis=0)
    std = x_all[~is_val].reshape(-1, x_all.shape[2]).std(axis=0) + 1e-6
    if params.task == "localisation":
        y_all = train_all[list(TARGETS)].to_numpy(np.float32)
        y_mid = (y_all.max(axis=0) + y_all.min(axis=0)) / 2
        y_half = (y_all.max(axis=0) - y_all.min(axis=0)) / 2 * 1.1 + 1e-6
        y_norm = (y_all - y_mid) / y_half
    else:
        y_mid, y_half = np.zeros(1, np.float32), np.ones(1, np.float32)
        y_norm = train_all["inserted"].to_numpy(np.float32)[:, None]
    arch = {
        "task": params.task,
        "inputs": int(x_all.shape[2]),
        "outputs": int(y_norm.shape[1]),
        "bins": int(x_all.shape[1]),
        "channels": params.channels,
        "blocks": params.blocks,
        "kernel_size": params.kernel_size,
        "dropout": params.dropout,
    }
    net = build_tcn(arch)
    x = torch.from_numpy(np.array((x_all - mean) / std, dtype=np.float32))
    y = torch.from_numpy(np.array(y_norm, dtype=np.float32))
    val = torch.from_numpy(np.array(is_val, dtype=bool))
    xt, yt, xv, yv = x[~val], y[~val], x[val], y[val]
    loss_fn = nn.BCEWithLogitsLoss() if params.task == "classifier" else nn.MSELoss()
    opt = torch.optim.Adam(net.parameters(), lr=params.lr)
    gen = torch.Generator().manual_seed(params.seed)
    stopper, curve = EarlyStopping(params.patience, params.min_delta), []
    for epoch in range(params.epochs):
        net.train()
        order = torch.randperm(len(xt), generator=gen)
        losses = []
        for i in range(0, len(xt), params.batch_size):
            idx = order[i : i + params.batch_size]
            opt.zero_grad()
            loss = loss_fn(net(xt[idx]), yt[idx])
            loss.backward()
            opt.step()
            losses.append(float(loss.detach()))
        net.eval()
        with torch.no_grad():
            val = float(loss_fn(net(xv), yv))
        curve.append({"epoch": epoch + 1, "train_loss": float(np.mean(losses)), "val_loss": val})
        if stopper.update(val, net):
            break
    stopper.restore(net)
    model = {
        "task": params.task,
        "arch": arch,
        "epochs": len(curve),
        "best_val_loss": stopper.best,
        "curve": curve,
        "n_train": int((~is_val).sum()),
        "n_val": int(is_val.sum()),
        "validation_episodes": sorted(int(e) for e in val_eps),
        "objects": sorted(train_all["object_name"].unique().tolist()),
    }
    est = TCNEstimator(net, mean, std, y_mid, y_half, arch)
    test = test_all
    if params.task == "localisation":
        test = localisation_test(test, params, model["objects"])
    if len(test):
        model["test"] = held_out_figures(est, test, params, model["objects"])
    arrays = {k: v.numpy() for k, v in net.state_dict().items()}
    arrays |= {"x_mean": mean, "x_std": std, "y_mid": y_mid, "y_half": y_half}
    model["arrays"] = arrays
    return model


def held_out_figures(est, test, params: TCNParams, train_objects: list[str]) -> dict:
    """The test figures of a fit on its held-out glances; `est` is any estimator with the
    TCN's `predict` (localisation) or `probability` (classifier) on encoded glances."""
    x = observations(test)
    if params.task == "localisation":
        e = est.predict(x) - test[list(TARGETS)].to_numpy()
        pos, orn = np.hypot(e[:, 0], e[:, 1]), np.abs(e[:, 2])
        per = {}
        for name, idx in test.groupby("object_name").indices.items():
            per[name] = {"pos_mm": float(pos[idx].mean()), "orn_deg": float(orn[idx].mean())}
        # the glances of an episode share its grasp: the intervals are clustered by episode
        episodes = test["episode_id"].to_numpy()
        _, pos_lo, pos_hi = mean_interval(pos, episodes)
        _, orn_lo, orn_hi = mean_interval(orn, episodes)
        return {
            "n": int(len(test)),
            "episodes": int(len(np.unique(episodes))),
            "pos_err_mm": float(pos.mean()),  # the planar norm's mean
            "pos_err_std_mm": float(pos.std()),
            # the mean absolute error per axis: the paper does not say which of the two it gives
            "pos_mae_x_mm": float(np.abs(e[:, 0]).mean()),
            "pos_mae_y_mm": float(np.abs(e[:, 1]).mean()),
            "pos_err_lo_mm": pos_lo,
            "pos_err_hi_mm": pos_hi,
            "orn_err_deg": float(orn.mean()),
            "orn_err_std_deg": float(orn.std()),
            "orn_err_lo_deg": orn_lo,
            "orn_err_hi_deg": orn_hi,
            "per_object": per,
        }
    correct = est.probability(x) >= 0.5
    truth = test["inserted"].to_numpy()
    ok = correct == truth
    known = test["object_name"].isin(train_objects).to_numpy()
    out = {}
    for name, mask in (("train_objects", known), ("test_objects", ~known)):
        if mask.any():
            sub = _even_over_objects(test[mask].assign(ok=ok[mask]), params.test_glances)
            per = {
                obj: {
                    "n": len(g),
                    "correct": int(g["ok"].sum()),
                    "inside": int(g["inserted"].sum()),
                }
                for obj, g in sub.groupby("object_name")
            }
            out[name] = {
                "n": int(len(sub)),
                "accuracy": float(sub["ok"].mean()),
                "correct": int(sub["ok"].sum()),
                "inside": int(sub["inserted"].sum()),
                "per_object": per,
            }
    return out


def tcn_state(arrays: dict) -> dict:
    """The network's state dict from a model record's arrays (without the saved statistics)."""
    torch, _ = _torch()
    stats = ("x_mean", "x_std", "y_mid", "y_half")
    return {k: torch.from_numpy(np.asarray(v)) for k, v in arrays.items() if k not in stats}


class TCNEstimator:
    """A trained TCN ready for inference on encoded glances."""

    def __init__(self, net, mean, std, y_mid, y_half, arch) -> None:
        self.net, self.arch = net, arch
        self.mean, self.std = np.asarray(mean, np.float32), np.asarray(std, np.float32)
        self.y_mid, self.y_half = np.asarray(y_mid), np.asarray(y_half)
        self.net.eval()

    @classmethod
    def from_model(cls, model: dict) -> TCNEstimator:
        torch, _ = _torch()
        arrays = model["arrays"]
        net = build_tcn(model["arch"])
        net.load_state_dict(tcn_state(arrays))
        return cls(
            net, arrays["x_mean"], arrays["x_std"], arrays["y_mid"], arrays["y_half"], model["arch"]
        )

    def _forward(self, x: np.ndarray) -> np.ndarray:
        torch, _ = _torch()
        x = np.asarray(x, np.float32)
        if x.ndim == 2:
            x = x[None]
        with torch.no_grad():
            return self.net(torch.from_numpy((x - self.mean) / self.std)).numpy()

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Error estimates (mm, mm, deg) for a batch of encoded glances (B, K, 6)."""
        return self._forward(x) * self.y_half + self.y_mid

    def probability(self, x: np.ndarray) -> np.ndarray:
        """P(inside the hole) for a batch of encoded glances."""
        # logits clipped where float32's exp overflows (beyond 88): the same 0 or 1, no warning
        return 1.0 / (1.0 + np.exp(-np.clip(self._forward(x)[:, 0], -80.0, 80.0)))
