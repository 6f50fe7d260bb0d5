"""Dataclass configs: YAML, overrides, type checks, unknown keys."""

from dataclasses import dataclass, field

import pytest

from gridodom.config import (
    apply_overrides,
    from_dict,
    load_config,
    parse_override,
    save_config,
    to_dict,
)
from gridodom.errors import ConfigError


@dataclass
class Train:
    lr: float = 1e-3
    epochs: int = 2
    amp: bool = False
    name: str = "run"
    milestones: list[int] = field(default_factory=lambda: [1, 2])
    device: str | None = None


@dataclass
class Root:
    train: Train = field(default_factory=Train)
    seed: int = 0


def test_defaults_and_yaml(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("train:\n  lr: 3.0e-4\n  epochs: 5\nseed: 7\n")
    cfg = load_config(Root, p)
    assert cfg.train.lr == 3e-4 and cfg.train.epochs == 5 and cfg.seed == 7 and cfg.train.amp is False


def test_overrides_are_typed():
    cfg = load_config(Root, None, ["train.lr=0.01", "train.amp=true", "train.milestones=[3, 4]", "seed=2"])
    assert cfg.train.lr == 0.01 and cfg.train.amp is True and cfg.train.milestones == [3, 4]
    assert load_config(Root, None, ["train.lr=1"]).train.lr == 1.0  # int accepted for float
    assert load_config(Root, None, ["train.device=cuda"]).train.device == "cuda"


@pytest.mark.parametrize(
    "override, match",
    [
        ("train.lr=fast", r"config.train.lr: expected a number"),
        ("train.epochs=2.5", r"expected an integer"),
        ("train.amp=maybe", r"expected true/false"),
        ("train.lrr=1", r"train has no key 'lrr'; known: \['amp', 'device'"),
        ("model.width=2", r"config has no key 'model'"),
        ("seed.x=1", r"seed is not a section"),
        ("novalue", r"expected key=value"),
    ],
)
def test_bad_overrides(override, match):
    with pytest.raises(ConfigError, match=match):
        load_config(Root, None, [override])


def test_unknown_yaml_key_and_missing_file(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("train:\n  learning_rate: 1\n")
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['learning_rate'\]"):
        load_config(Root, p)
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(Root, tmp_path / "none.yaml")
    p.write_text("train: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(Root, p)


def test_round_trip_through_yaml(tmp_path):
    cfg = load_config(Root, None, ["train.name=x", "seed=3"])
    save_config(tmp_path / "r.yaml", cfg)
    assert load_config(Root, tmp_path / "r.yaml") == cfg
    assert from_dict(Root, to_dict(cfg)) == cfg


def test_parse_override_yaml_values():
    assert parse_override("a.b=0.5") == (["a", "b"], 0.5)
    assert load_config(Root, None, ["train.lr=1e-3"]).train.lr == 1e-3  # YAML 1.1 reads this as text
    assert parse_override("a=") == (["a"], "")
    assert apply_overrides({"a": {"b": 1}}, ["a.c=2"]) == {"a": {"b": 1, "c": 2}}


def test_fixed_length_tuple_fields():
    @dataclass
    class Span:
        scans: tuple[int, int] = (1, 2)

    assert from_dict(Span, {"scans": [400, 600]}).scans == (400, 600)
    with pytest.raises(ConfigError, match="expected 2 values"):
        from_dict(Span, {"scans": [1, 2, 3]})
