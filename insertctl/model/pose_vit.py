"""In-hand pose from the two pads' images (tactile paper, Sec. V-B): one Vision-Transformer
backbone [23], two ways to train it.

- **regression**: the backbone's class token → (dx, dz, dθ), mean squared error on targets
  normalised by the training set's mean and standard deviation.
- **contrastive** [21, 22]: the class token → a unit embedding, trained with InfoNCE over
  pose-neighbour pairs: for each anchor a positive is drawn among its k nearest training
  poses (in normalised pose units), and every other pair of the batch is a negative,

      L = −log  exp(z_a·z_p / τ) / Σ_{j ≠ a} exp(z_a·z_j / τ).

  The estimate of a new pair is the label of the nearest training embedding, as in the paper.

Input: both pads' RGB images stacked as 6 channels (stored resolution), each channel
normalised by the training set's mean and standard deviation. Patch embedding is a strided
convolution; pre-norm transformer layers; learned position embedding and class token.

Training is seeded (initialisation, batch order, positives), with a validation set (the last
collected episodes) and early stopping on the validation mean absolute error in normalised
pose units, restoring the best epoch. Everything the estimator needs is in the model record:
architecture, normalisation, weights (and, for contrastive, the training embeddings and their
labels).
"""

from __future__ import annotations

import math
import time

import numpy as np

from insertctl.model.training import EarlyStopping, set_threads
from insertctl.scene.tactile import decode_images

TARGETS = ("dx_mm", "dz_mm", "dtheta_deg")
ARCH = ("head", "patch_px", "dim", "depth", "heads", "mlp_ratio", "embedding_dim")


def _torch():
    import torch
    from torch import nn

    return torch, nn


def build_network(arch: dict, height: int, width: int):
    torch, nn = _torch()

    class PoseViT(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            p, d = arch["patch_px"], arch["dim"]
            self.embed = nn.Conv2d(6, d, kernel_size=p, stride=p)
            tokens = (height // p) * (width // p)
            self.cls = nn.Parameter(torch.zeros(1, 1, d))
            self.pos = nn.Parameter(torch.randn(1, tokens + 1, d) * 0.02)
            layer = nn.TransformerEncoderLayer(
                d, arch["heads"], d * arch["mlp_ratio"], dropout=0.0, activation="gelu",
                batch_first=True, norm_first=True,
            )  # fmt: skip
            self.encoder = nn.TransformerEncoder(layer, arch["depth"], enable_nested_tensor=False)
            self.norm = nn.LayerNorm(d)
            out = 3 if arch["head"] == "regression" else arch["embedding_dim"]
            self.head = nn.Linear(d, out)

        def forward(self, x):
            t = self.embed(x).flatten(2).transpose(1, 2)
            t = torch.cat([self.cls.expand(len(t), -1, -1), t], dim=1) + self.pos
            y = self.head(self.norm(self.encoder(t)[:, 0]))
            if arch["head"] == "contrastive":
                y = nn.functional.normalize(y, dim=1)
            return y

    return PoseViT()


class Inputs:
    """uint8 pairs (N, 2, h, w, 3) → normalised float tensors (N, 6, h, w), batch by batch."""

    def __init__(self, mean: np.ndarray, std: np.ndarray) -> None:
        torch, _ = _torch()
        self.mean = torch.as_tensor(mean, dtype=torch.float32).view(1, 6, 1, 1)
        self.std = torch.as_tensor(std, dtype=torch.float32).view(1, 6, 1, 1)

    @staticmethod
    def stats(images: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        chans = images.transpose(0, 1, 4, 2, 3).reshape(len(images), 6, -1)
        mean = chans.mean(axis=(0, 2), dtype=np.float64)
        std = chans.std(axis=(0, 2), dtype=np.float64) + 1e-3
        return mean.astype(np.float32), std.astype(np.float32)

    def __call__(self, images: np.ndarray):
        torch, _ = _torch()
        n, _, h, w, _ = images.shape
        x = torch.from_numpy(np.ascontiguousarray(images.transpose(0, 1, 4, 2, 3)))
        return (x.reshape(n, 6, h, w).float() - self.mean) / self.std


def _split(rows, params):
    """(train, validation) rows: the last `validation_episodes` episodes validate."""
    if params.objects:
        rows = rows[rows["object_name"].isin(params.objects)]
    episodes = sorted(rows["episode_id"].unique())
    if len(episodes) <= params.validation_episodes:
        raise ValueError(
            f"train.models: pose_vit needs more than validation_episodes ({params.validation_episodes}) collected episodes; {len(episodes)} found"
        )
    val_ids = set(episodes[-params.validation_episodes :])
    is_val = rows["episode_id"].isin(val_ids).to_numpy()
    return rows[~is_val], rows[is_val]


def fit_pose_vit(rows, params) -> dict:
    """Train on the collected pairs; the model record with its weights under "arrays"."""

    torch, nn = _torch()
    set_threads(torch, params.threads)
    torch.manual_seed(params.seed)
    rng = np.random.default_rng(params.seed)
    started = time.perf_counter()
    train_rows, val_rows = _split(rows, params)
    x_train, x_val = decode_images(train_rows), decode_images(val_rows)
    y_train = train_rows[list(TARGETS)].to_numpy(np.float32)
    y_val = val_rows[list(TARGETS)].to_numpy(np.float32)
    _, _, h, w, _ = x_train.shape
    if h % params.patch_px or w % params.patch_px:
        raise ValueError(f"train.models: pose_vit patch_px {params.patch_px} does not divide the stored images ({w} × {h})")  # fmt: skip
    y_mean, y_std = y_train.mean(axis=0), y_train.std(axis=0) + 1e-6
    x_mean, x_std = Inputs.stats(x_train)
    inputs = Inputs(x_mean, x_std)
    arch = {k: getattr(params, k) for k in ARCH}
    net = build_network(arch, h, w)
    opt = torch.optim.AdamW(net.parameters(), lr=params.lr, weight_decay=params.weight_decay)
    steps_per_epoch = max(1, len(x_train) // params.batch_size)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, params.epochs * steps_per_epoch)
    z_train = (y_train - y_mean) / y_std
    z_val = (y_val - y_mean) / y_std
    contrastive = params.head == "contrastive"
    if contrastive:
        from sklearn.neighbors import NearestNeighbors

        k = min(params.neighbours + 1, len(z_train))
        near = NearestNeighbors(n_neighbors=k).fit(z_train).kneighbors(z_train)[1][:, 1:]
    targets = torch.from_numpy(z_train)
    stopper, curve = EarlyStopping(params.patience, 1e-6), []
    for epoch in range(params.epochs):
        net.train()
        order = rng.permutation(len(x_train))
        losses = []
        for s in range(steps_per_epoch):
            idx = order[s * params.batch_size : (s + 1) * params.batch_size]
            if contrastive:
                pos = near[idx, rng.integers(0, near.shape[1], len(idx))]
                z = net(inputs(x_train[np.concatenate([idx, pos])]))
                loss = info_nce(z[: len(idx)], z[len(idx) :], params.temperature)
            else:
                loss = nn.functional.mse_loss(net(inputs(x_train[idx])), targets[idx])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            losses.append(float(loss.detach()))
        net.eval()
        if contrastive:
            bank = embed(net, inputs, x_train)
            z_hat = nearest_labels(embed(net, inputs, x_val), bank, z_train)
        else:
            z_hat = predict(net, inputs, x_val)
        val = float(np.abs(z_hat - z_val).mean())
        curve.append({"epoch": epoch + 1, "train_loss": float(np.mean(losses)), "val_mae": val})
        if stopper.update(val, net):
            break
    stopper.restore(net)
    arrays = {f"w.{k}": v.numpy() for k, v in net.state_dict().items()}
    arrays |= {"x_mean": x_mean, "x_std": x_std, "y_mean": y_mean, "y_std": y_std}
    if contrastive:
        arrays |= {"bank": embed(net, inputs, x_train), "bank_labels": z_train}
    return {
        "kind": "pose_vit",
        "arch": arch,
        "image_hw": [h, w],
        "train_pairs": len(x_train),
        "validation_pairs": len(x_val),
        "epochs_run": len(curve),
        "best_val_mae": stopper.best,
        "curve": curve,
        "fit_s": round(time.perf_counter() - started, 1),
        "parameters": int(sum(p.numel() for p in net.parameters())),
        "arrays": arrays,
    }


def info_nce(anchors, positives, temperature: float):
    """InfoNCE over the 2B embeddings: each anchor's positive is its pose neighbour, every
    other embedding of the batch a negative (and symmetrically for the positives)."""
    torch, nn = _torch()
    z = torch.cat([anchors, positives])
    n = len(anchors)
    logits = z @ z.T / temperature
    logits.fill_diagonal_(-math.inf)
    target = torch.cat([torch.arange(n, 2 * n), torch.arange(0, n)])
    return nn.functional.cross_entropy(logits, target)


def _batches(net, inputs, images: np.ndarray, batch: int = 256) -> np.ndarray:
    torch, _ = _torch()
    with torch.inference_mode():
        out = [net(inputs(images[i : i + batch])).numpy() for i in range(0, len(images), batch)]
    return np.concatenate(out).astype(np.float32)


predict = embed = _batches


def nearest_labels(queries: np.ndarray, bank: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """The label of each query's nearest bank embedding (unit vectors: the largest dot)."""
    out = np.empty((len(queries), labels.shape[1]), dtype=labels.dtype)
    for i in range(0, len(queries), 512):
        out[i : i + 512] = labels[np.argmax(queries[i : i + 512] @ bank.T, axis=1)]
    return out


class PoseEstimator:
    """A trained model record → estimates (dx mm, dz mm, dθ deg) for uint8 image pairs."""

    def __init__(self, model: dict, threads: int = 1) -> None:
        torch, _ = _torch()
        if threads:
            torch.set_num_threads(threads)
        a = model["arrays"]
        self.arch = model["arch"]
        self.net = build_network(self.arch, *model["image_hw"])
        state = {k[2:]: torch.from_numpy(np.array(v)) for k, v in a.items() if k.startswith("w.")}
        self.net.load_state_dict(state)
        self.net.eval()
        self.inputs = Inputs(a["x_mean"], a["x_std"])
        self.y_mean, self.y_std = a["y_mean"], a["y_std"]
        self.bank = a.get("bank")
        self.bank_labels = a.get("bank_labels")

    def estimate(self, images: np.ndarray) -> np.ndarray:
        out = _batches(self.net, self.inputs, images)
        if self.arch["head"] == "contrastive":
            out = nearest_labels(out, self.bank, self.bank_labels)
        return out * self.y_std + self.y_mean
