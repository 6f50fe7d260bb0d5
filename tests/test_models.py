"""Models: layer table and parameter counts, output conventions, registry, inference preparation."""

import sys

import numpy as np
import pytest
import torch

from gridodom.errors import ConfigError
from gridodom.models import (
    cholesky_factor,
    count_parameters,
    fuse_conv_bn,
    gaussian_nll,
    get_model,
    import_plugin,
    model_entry,
    model_names,
    prepare_for_inference,
    register,
    split_output,
)
from gridodom.models.gridnet import trunk_output_size

# the paper's trunk: 5 x 5 convolutions without bias (BatchNorm follows) plus BatchNorm weight/bias
TRUNK = 25 * (2 * 16 + 16 * 32 + 32 * 64 + 64 * 128 + 128 * 256) + 2 * (16 + 32 + 64 + 128 + 256)


def test_trunk_sizes_follow_the_paper():
    sizes = [trunk_output_size(224, k) for k in range(6)]
    assert sizes == [224, 110, 53, 25, 11, 4]  # 256 * 4 * 4 = 4096 features


def test_gridnet_parameter_count_by_hand():
    m = get_model("gridnet")
    # trunk + FC 4096 -> 256 + pose 256 -> 3 + covariance head 256 -> 64 -> 6
    head = (4096 * 256 + 256) + (256 * 3 + 3) + (256 * 64 + 64) + (64 * 6 + 6)
    assert count_parameters(m) == TRUNK + head == 2_156_233
    assert count_parameters(get_model("gridnet", uncertainty="none")) == TRUNK + (4096 * 256 + 256) + 771
    out = m.eval()(torch.zeros(2, 2, 224, 224, dtype=torch.uint8))
    assert out.shape == (2, 9) and out.dtype == torch.float32


def test_seed001_is_three_paper_networks():
    m = get_model("seed001")
    tower = TRUNK + (4096 * 256 + 256) + (256 * 16 + 16) + (16 + 1)
    assert count_parameters(m) == 3 * tower == 6_428_259
    assert m.uncertainty == "none"
    assert m.eval()(torch.zeros(1, 2, 224, 224)).shape == (1, 3)
    assert model_entry("seed001").encoder == "grid"


def test_small_grid_needs_fewer_layers():
    assert get_model("gridnet", input_shape=(2, 64, 64), channels=[4, 8, 8], head_hidden=[16])
    with pytest.raises(ValueError, match="too small"):
        get_model("gridnet", input_shape=(2, 64, 64))


def test_cholesky_factor_and_nll_match_torch_distributions():
    g = torch.Generator().manual_seed(0)
    params = torch.randn(5, 6, generator=g) * 0.5
    mean, y = torch.randn(5, 3, generator=g), torch.randn(5, 3, generator=g)
    L = cholesky_factor(params)
    assert torch.all(torch.triu(L, 1) == 0)
    ref = torch.distributions.MultivariateNormal(mean, scale_tril=L).log_prob(y)
    const = 1.5 * np.log(2 * np.pi)
    torch.testing.assert_close(gaussian_nll(mean, params, y), -ref - const, atol=1e-5, rtol=1e-5)


def test_nll_by_hand_for_the_identity():
    # L = I: 0.5 |y - mean|^2 + 0; y - mean = (1, 2, 2): 0.5 * 9 = 4.5
    nll = gaussian_nll(torch.zeros(1, 3), torch.zeros(1, 6), torch.tensor([[1.0, 2.0, 2.0]]))
    assert nll.item() == pytest.approx(4.5)
    mean, params = split_output(torch.arange(9.0)[None], "cholesky")
    assert mean.tolist() == [[0.0, 1.0, 2.0]] and params.shape == (1, 6)
    assert split_output(torch.zeros(1, 3), "none")[1] is None
    with pytest.raises(ValueError, match="columns"):
        split_output(torch.zeros(1, 4), "cholesky")


def test_registry_rejects_unknown_and_duplicates():
    assert {"gridnet", "seed001"} <= set(model_names())
    with pytest.raises(ConfigError, match="unknown model"):
        get_model("nope")
    with pytest.raises(ConfigError, match="bad arguments"):
        get_model("gridnet", widht=3)
    with pytest.raises(ConfigError, match="already registered"):
        register("gridnet")(lambda **kw: None)
    with pytest.raises(ConfigError, match="cannot be imported"):
        import_plugin("no_such_module_xyz")


PLUGIN = """
import torch
from gridodom.models import register


class Const(torch.nn.Module):
    uncertainty = "none"

    def __init__(self, input_shape):
        super().__init__()
        self.w = torch.nn.Parameter(torch.arange(3.0))

    def forward(self, x):
        return self.w.expand(len(x), 3)


@register("const-plugin-test", encoder="grid")
def const(*, input_shape):
    return Const(input_shape)
"""


def test_plugin_module_registers_a_model(tmp_path, monkeypatch):
    (tmp_path / "fake_plugin_models.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ConfigError, match="unknown model"):
        get_model("const-plugin-test", input_shape=(2, 8, 8))
    import_plugin("fake_plugin_models")
    out = get_model("const-plugin-test", input_shape=(2, 8, 8))(torch.zeros(4, 2, 8, 8))
    assert out.shape == (4, 3) and out[0].tolist() == [0.0, 1.0, 2.0]
    sys.modules.pop("fake_plugin_models", None)


def test_folded_batchnorm_computes_the_same():
    torch.manual_seed(0)
    m = get_model("gridnet", input_shape=(2, 64, 64), channels=[4, 8, 8], head_hidden=[16])
    m.train()
    x = (torch.rand(16, 2, 64, 64) > 0.8).to(torch.uint8)
    for _ in range(3):
        m(x)  # move the running statistics away from their initial values
    m.eval()
    with torch.no_grad():
        ref = m(x)
        fused = fuse_conv_bn(prepare_for_inference(m))
        assert not any(isinstance(k, torch.nn.BatchNorm2d) for k in fused.modules())
        torch.testing.assert_close(fused(x.contiguous(memory_format=torch.channels_last)), ref,
                                   atol=1e-5, rtol=1e-4)
        bf = prepare_for_inference(m, torch.bfloat16)
        got = bf(x.to(torch.bfloat16).contiguous(memory_format=torch.channels_last)).float()
        assert (got - ref).abs().max() < 0.05 * ref.abs().max() + 1e-2


def test_nll_does_not_shape_the_pose_features():
    # with uncertainty_detach the covariance head's loss leaves the trunk and pose head untouched
    torch.manual_seed(0)
    x = (torch.rand(4, 2, 64, 64) > 0.8).float()
    for detach, reaches in ((True, False), (False, True)):
        m = get_model("gridnet", input_shape=(2, 64, 64), channels=[4, 8, 8], head_hidden=[16],
                      uncertainty_detach=detach)
        mean, params = split_output(m(x), m.uncertainty)
        gaussian_nll(mean.detach(), params, torch.zeros(4, 3)).sum().backward()
        trunk_grad = m.trunk[0][0].weight.grad
        assert (trunk_grad is not None and trunk_grad.abs().sum() > 0) == reaches
        assert m.unc[0].weight.grad.abs().sum() > 0
