"""Export a trained network: ``python -m gridodom.export --checkpoint C --onnx F [--pt2 F2] [--release F3]``.

The exported graph is the inference model (BatchNorm folded, fp32), traced
once with ``torch.export`` (dynamic batch): input ``input`` (B,
*encoder.input_shape) float32 (the encoded pair, e.g. two 0 / 1 occupancy
grids), output ``output`` (B, 3 + U) in the units of ``gridodom.models``
(standardised pose, then uncertainty parameters). The ONNX file is made from
that program (the dynamo exporter, ``onnxscript``); ``--pt2`` writes the
program itself (``torch.export.save``). What is needed to use either, the
encoder, target scaling, calibration and output layout, travels inside the
file (ONNX ``metadata_props["gridodom"]``, the .pt2 extra file
``gridodom.json``: the same JSON document) and next to it as ``<file>.json``.
``torch.export.load`` unpickles parts of a .pt2: load only files you made.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import warnings
from pathlib import Path

import numpy as np
import torch

import baselines.scan1d  # noqa: F401  (registers the scan1d models and the bins1d encoder)
from gridodom.checkpoint import load_checkpoint, release_checkpoint, resolve_checkpoint
from gridodom.cli import run_main
from gridodom.errors import CheckpointError, ConfigError
from gridodom.io import atomic_write_bytes, atomic_write_json
from gridodom.models import UNCERTAINTY_DIMS, prepare_for_inference
from gridodom.odometer import model_from_checkpoint
from gridodom.search import SearchOptions

__all__ = ["export_metadata", "export_onnx", "export_program", "main"]


def export_metadata(ckpt: dict, model) -> dict:
    """The JSON document that makes an exported graph usable without gridodom's checkpoint."""
    return {
        "format": "gridodom-export", "version": 1,
        "model": ckpt["model"], "encoder": ckpt["encoder"],
        "input": {"name": "input", "shape": ["batch", *ckpt["model"]["args"]["input_shape"]], "dtype": "float32"},
        "output": {"name": "output", "columns": 3 + UNCERTAINTY_DIMS[model.uncertainty],
                   "layout": "standardised (dx, dy, dtheta), then uncertainty parameters",
                   "uncertainty": model.uncertainty},
        "scaling": ckpt["scaling"], "calibration": ckpt["calibration"],
        "pose": "pose = output[:, :3] * scaling.std + scaling.mean (m, m, rad)",
    }


def _example(ckpt: dict, batch: int = 2) -> torch.Tensor:
    shape = ckpt["model"]["args"]["input_shape"]
    g = torch.Generator().manual_seed(0)
    return (torch.rand((batch, *shape), generator=g) > 0.9).float()


def _program(ckpt: dict):
    """(ExportedProgram with a dynamic batch, example input, the model) of a checkpoint."""
    model, _ = model_from_checkpoint(ckpt)
    net = prepare_for_inference(model).to(memory_format=torch.contiguous_format).eval()
    x = _example(ckpt)
    batch = torch.export.Dim("batch", min=1, max=65536)
    with torch.no_grad():
        return torch.export.export(net, (x,), dynamic_shapes=({0: batch},)), x, model


def export_onnx(ckpt_path, out, opset: int = 18) -> Path:
    """Write the ONNX file (dynamic batch) with the metadata embedded; returns its path."""
    import onnx

    ckpt = load_checkpoint(ckpt_path)
    program, x, model = _program(ckpt)
    meta = export_metadata(ckpt, model)
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        onnx_program = torch.onnx.export(program, (x,), dynamo=True, opset_version=opset,
                                         input_names=["input"], output_names=["output"])
    proto = onnx_program.model_proto
    entry = proto.metadata_props.add()
    entry.key, entry.value = "gridodom", json.dumps(meta)
    onnx.checker.check_model(proto)
    path = atomic_write_bytes(out, proto.SerializeToString())
    atomic_write_json(Path(f"{out}.json"), meta)
    return path


def export_program(ckpt_path, out) -> Path:
    """Write the ``torch.export`` program (.pt2) with ``gridodom.json`` as an extra file."""
    ckpt = load_checkpoint(ckpt_path)
    program, _, model = _program(ckpt)
    meta = export_metadata(ckpt, model)
    buf = io.BytesIO()
    torch.export.save(program, buf, extra_files={"gridodom.json": json.dumps(meta)})
    path = atomic_write_bytes(out, buf.getvalue())
    atomic_write_json(Path(f"{out}.json"), meta)
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="gridodom export", description=__doc__.split("\n")[0])
    p.add_argument("--checkpoint", required=True, help="checkpoint file or run folder")
    p.add_argument("--onnx", type=Path, default=None, help="write an ONNX file here")
    p.add_argument("--pt2", type=Path, default=None, help="write the torch.export program (.pt2) here")
    p.add_argument("--opset", type=int, default=18, help="ONNX opset")
    p.add_argument("--check", action="store_true", help="run the ONNX file in onnxruntime against PyTorch")
    p.add_argument("--release", type=Path, default=None,
                   help="write the checkpoint without its training state here (weights to ship or share)")
    p.add_argument("--passes", type=int, default=None, help="--release: network passes it is best run with")
    p.add_argument("--symmetric", action="store_true", help="--release: best run forward and backward")
    p.add_argument("--keyframe-m", type=float, default=0.0,
                   help="--release (with --passes): along a stream, match scans against a keyframe until this far")
    p.add_argument("--keyframe-deg", type=float, default=30.0, help="--release: ... or this far in heading")
    p.add_argument("--keyframe-passes", type=int, default=2, help="--release: passes of a keyframe match")
    p.add_argument("--keyframe-fuse", type=float, default=0.0,
                   help="--release: fuse the direct steps into the keyframe matches, their covariances x this (0: off)")
    p.add_argument("--keyframe-smooth", action="store_true",
                   help="--release (with --keyframe-fuse): smooth the fused matches offline too (the Odometer filters)")
    p.add_argument("--proposer", default=None,
                   help="--release (with --passes): a cheaper network (checkpoint or shipped name) that runs the first "
                        "passes")
    p.add_argument("--proposer-passes", type=int, default=0,
                   help="--release (with --proposer): its passes from zero motion before --passes of this network")
    p.add_argument("--proposer-keyframe-passes", type=int, default=0,
                   help="--release (with --proposer): its passes of a keyframe match before --keyframe-passes")
    args = p.parse_args(argv)
    if args.onnx is None and args.pt2 is None and args.release is None:
        raise ConfigError("nothing to do: give --onnx FILE, --pt2 FILE and/or --release FILE")
    if args.release is not None:
        out = release_checkpoint(args.checkpoint, args.release, _release_search(args))
        print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    if args.onnx is not None:
        try:
            import onnx  # noqa: F401
            import onnxscript  # noqa: F401
        except ImportError as e:
            raise ConfigError("ONNX export needs the 'export' extra: pip install onnx onnxscript onnxruntime") from e
        print(f"wrote {export_onnx(args.checkpoint, args.onnx, args.opset)}")
        if args.check:
            err = check_onnx(args.checkpoint, args.onnx)
            print(f"onnxruntime vs PyTorch: max abs difference {err:.2e}")
    if args.pt2 is not None:
        print(f"wrote {export_program(args.checkpoint, args.pt2)}")
    return 0


def _release_search(args) -> dict | None:
    """The ``inference`` record of ``--release`` (None without ``--passes``: the file says nothing): every field of
    ``SearchOptions``, checked before anything is written, so the file runs the same search whatever a later
    version's defaults."""
    if args.passes is None:
        return None
    search = SearchOptions(passes=args.passes, symmetric=args.symmetric)
    if args.keyframe_m:
        search = search.replace(keyframe_m=args.keyframe_m, keyframe_deg=args.keyframe_deg,
                                keyframe_passes=args.keyframe_passes, keyframe_fuse=args.keyframe_fuse,
                                keyframe_smooth=args.keyframe_smooth)
    if args.proposer is not None or args.proposer_passes or args.proposer_keyframe_passes:
        search = search.replace(proposer=args.proposer, proposer_passes=args.proposer_passes,
                                proposer_keyframe_passes=args.proposer_keyframe_passes)
        try:  # a file that names a proposer nobody can find is refused now, not where it is next loaded
            resolve_checkpoint(search.proposer)
        except CheckpointError as e:
            raise CheckpointError(f"--proposer: {e}") from e
    return search.to_dict()


def check_onnx(ckpt_path, onnx_path, batch: int = 4) -> float:
    """Max absolute difference between onnxruntime and the PyTorch model on random grids."""
    import onnxruntime as ort

    ckpt = load_checkpoint(ckpt_path)
    model, _ = model_from_checkpoint(ckpt)
    x = _example(ckpt, batch)
    with torch.no_grad():
        ref = model.eval()(x).numpy()
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    got = sess.run(["output"], {"input": x.numpy()})[0]
    return float(np.max(np.abs(got - ref)))


if __name__ == "__main__":
    sys.exit(run_main(main))
