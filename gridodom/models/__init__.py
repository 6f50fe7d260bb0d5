"""Model registry and the output conventions every pose network follows.

Models are registered by name with the input encoder they expect
(``gridodom.encoders``); a config names both by string. A builder is called
as ``builder(input_shape=encoder.input_shape, **model_args)`` and returns an
``nn.Module`` with:

- ``forward(x)``: ``x`` (B, *input_shape) of the encoder's dtype (the model
  casts it) -> (B, 3 + U) float: the first three outputs are the
  *standardised* relative pose ``(dx, dy, dtheta)`` (targets minus the
  training mean, over the training std; the trainer owns those statistics),
  the remaining U describe its uncertainty;
- ``uncertainty``: ``"none"`` (U = 0) or ``"cholesky"`` (U = 6: the log of
  the diagonal and the three below-diagonal entries of the lower-triangular
  factor ``L`` of the covariance of the standardised pose, ``Sigma = L L^T``).

A module outside gridodom (``baselines.scan1d``) registers its own models and
encoders on import; a config names it in ``model.plugin`` and the trainer
imports it first (``import_plugin``).
"""

from __future__ import annotations

import copy
import importlib
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import nn

from gridodom.errors import ConfigError

__all__ = [
    "ModelEntry",
    "register",
    "get_model",
    "model_entry",
    "model_names",
    "import_plugin",
    "count_parameters",
    "uncertainty_dim",
    "split_output",
    "cholesky_factor",
    "gaussian_nll",
    "fuse_conv_bn",
    "prepare_for_inference",
]

UNCERTAINTY_DIMS = {"none": 0, "cholesky": 6}
LOG_DIAG_RANGE = (-9.0, 4.0)  # clamp of log std (standardised units): a bounded, finite NLL


@dataclass(frozen=True)
class ModelEntry:
    name: str
    builder: Callable[..., nn.Module]
    encoder: str  # the input encoder the model expects by default
    description: str = ""


_MODELS: dict[str, ModelEntry] = {}


def register(name: str, *, encoder: str = "grid", description: str = ""):
    """Decorator for a keyword-only model builder ``f(*, input_shape, **args) -> nn.Module``."""

    def deco(fn):
        if name in _MODELS and _MODELS[name].builder is not fn:
            raise ConfigError(f"model {name!r} is already registered by {_MODELS[name].builder.__module__}")
        _MODELS[name] = ModelEntry(name, fn, encoder, description or (fn.__doc__ or "").strip().split("\n")[0])
        return fn

    return deco


def model_names() -> list[str]:
    return sorted(_MODELS)


def model_entry(name: str) -> ModelEntry:
    if name not in _MODELS:
        raise ConfigError(f"unknown model {name!r}; registered: {model_names()} "
                          f"(a model from another package needs model.plugin)")
    return _MODELS[name]


def get_model(name: str, **kwargs) -> nn.Module:
    """Build the registered model ``name``; bad arguments raise ConfigError."""
    entry = model_entry(name)
    try:
        model = entry.builder(**kwargs)
    except TypeError as e:
        raise ConfigError(f"model {name!r}: bad arguments {sorted(kwargs)}: {e}") from e
    unc = getattr(model, "uncertainty", None)
    if unc not in UNCERTAINTY_DIMS:
        raise ConfigError(f"model {name!r} must declare uncertainty in {list(UNCERTAINTY_DIMS)}, got {unc!r}")
    return model


def import_plugin(module: str) -> None:
    """Import ``module`` (dotted name) so that it can register models and encoders."""
    if not module:
        return
    try:
        importlib.import_module(module)
    except ImportError as e:
        raise ConfigError(f"model.plugin {module!r} cannot be imported: {e}") from e


def count_parameters(model: nn.Module) -> int:
    return int(sum(p.numel() for p in model.parameters()))


def uncertainty_dim(model: nn.Module) -> int:
    return UNCERTAINTY_DIMS[model.uncertainty]


def split_output(out: torch.Tensor, uncertainty: str) -> tuple[torch.Tensor, torch.Tensor | None]:
    """(B, 3 + U) -> mean (B, 3) and uncertainty parameters (B, U) or None."""
    u = UNCERTAINTY_DIMS[uncertainty]
    if out.shape[-1] != 3 + u:
        raise ValueError(f"model output has {out.shape[-1]} columns, expected {3 + u} ({uncertainty})")
    return out[..., :3], (out[..., 3:] if u else None)


def cholesky_factor(params: torch.Tensor) -> torch.Tensor:
    """(B, 6) ``[log L00, log L11, log L22, L10, L20, L21]`` -> lower-triangular L (B, 3, 3)."""
    d = torch.exp(params[..., :3].clamp(*LOG_DIAG_RANGE))
    z = torch.zeros_like(d[..., 0])
    rows = [
        torch.stack([d[..., 0], z, z], -1),
        torch.stack([params[..., 3], d[..., 1], z], -1),
        torch.stack([params[..., 4], params[..., 5], d[..., 2]], -1),
    ]
    return torch.stack(rows, -2)


def gaussian_nll(mean: torch.Tensor, params: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Negative log-likelihood (B,) of ``target`` under N(mean, L L^T), constant dropped.

    ``0.5 |L^-1 (y - mean)|^2 + sum log L_ii``, the triangular solve written
    out (3 x 3) so that it runs in any dtype.
    """
    mean, params, target = mean.float(), params.float(), target.float()
    logd = params[..., :3].clamp(*LOG_DIAG_RANGE)
    d = torch.exp(logd)
    e = target - mean
    z0 = e[..., 0] / d[..., 0]
    z1 = (e[..., 1] - params[..., 3] * z0) / d[..., 1]
    z2 = (e[..., 2] - params[..., 4] * z0 - params[..., 5] * z1) / d[..., 2]
    return 0.5 * (z0**2 + z1**2 + z2**2) + logd.sum(-1)


def fuse_conv_bn(model: nn.Module) -> nn.Module:
    """Fold every BatchNorm that directly follows a convolution in an ``nn.Sequential`` (in place).

    Only valid in eval mode (running statistics); the result computes the same function.
    """
    from torch.nn.utils.fusion import fuse_conv_bn_eval

    for module in model.modules():
        if not isinstance(module, nn.Sequential):
            continue
        names = list(module._modules)
        for a, b in zip(names, names[1:]):
            conv, bn = module._modules[a], module._modules[b]
            if isinstance(conv, (nn.Conv1d, nn.Conv2d)) and isinstance(bn, (nn.BatchNorm1d, nn.BatchNorm2d)):
                module._modules[a] = fuse_conv_bn_eval(conv, bn)
                module._modules[b] = nn.Identity()
    return model


def prepare_for_inference(model: nn.Module, dtype: torch.dtype = torch.float32,
                          device: str | torch.device = "cpu") -> nn.Module:
    """An eval-mode copy with BatchNorm folded, channels-last (4D convs) and weights in ``dtype``."""
    m = copy.deepcopy(model).eval()
    fuse_conv_bn(m)
    m = m.to(device=device, dtype=dtype)
    if any(isinstance(x, nn.Conv2d) for x in m.modules()):
        m = m.to(memory_format=torch.channels_last)
    for p in m.parameters():
        p.requires_grad_(False)
    return m


# the built-in models register themselves
from gridodom.models import gridnet as _gridnet  # noqa: E402,F401
from gridodom.models import gridwarp as _gridwarp  # noqa: E402,F401
from gridodom.models import seed001 as _seed001  # noqa: E402,F401
