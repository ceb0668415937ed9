"""GrRN (paper §3.2): Deformable DETR + the adjacency head, its training and its detector.

Public surface: `build(cfg)` the network, `get_config(name)` the configs ("paper", "twin-small"),
`GrrnDetector` (image → StackGraph), `weights.load` / `weights.save` (safetensors + JSON card).
The detector is imported lazily so that `import perception.grrn` stays light.
"""

from perception.grrn.config import CONFIGS, GrrnConfig, get_config
from perception.grrn.grrn import GrRN, build

__all__ = ["CONFIGS", "GrRN", "GrrnConfig", "GrrnDetector", "build", "get_config"]


def __getattr__(name: str):
    if name == "GrrnDetector":
        from perception.grrn.detector import GrrnDetector

        return GrrnDetector
    raise AttributeError(name)
