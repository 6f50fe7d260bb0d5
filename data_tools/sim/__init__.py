"""The lidar simulator: procedural indoor worlds, trajectories, sensor models, data sets.

Stages (one module each, one config dataclass each in ``config``):
``worlds`` (geometry as segments and circles), ``trajectory`` (planning and
unicycle driving), ``people`` (moving obstacles), ``raycast`` (exact numba ray
casting), ``sensors`` (beam angles, noise, dropouts), ``dataset`` (seeds,
splits, writing). Commands: ``python -m data_tools.simulate``,
``python -m data_tools.sim.bench``, ``python -m data_tools.sim.preview``.

    from data_tools.sim import SimConfig, resolve, build_dataset
    from gridodom.config import load_config
    res = resolve(load_config(SimConfig, "configs/sim.yaml", ["seed=3"]))
    build_dataset(res, "data/sim")
"""

from data_tools.sim.config import SimConfig, resolve
from data_tools.sim.dataset import build_dataset, plan_dataset, plan_split, simulate_sequence
from data_tools.sim.raycast import build_scene, cast
from data_tools.sim.worlds import World, make_world

__all__ = ["SimConfig", "resolve", "build_dataset", "plan_dataset", "plan_split", "simulate_sequence",
           "build_scene", "cast", "World", "make_world"]
