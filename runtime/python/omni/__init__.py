"""The OminiAdapt runtime from Python.

    import numpy as np
    import omni

    session = omni.Session("policy.omni", threads=2)
    print(session.inputs)          # [TensorInfo(name='images', dtype=dtype('uint8'), shape=(1, 3, 3, 120, 160)), ...]
    session.set_task("pick")       # DABN: a name from session.metadata["task_names"]
    out = session.run({"images": images, "qpos": qpos})
    actions = out["actions"]       # a new array: stays valid after the next run

omni.OmniPolicy wraps a policy model for a LeRobot-style evaluation loop (select_action,
reset, ACT's temporal ensembling). Build: the CMake build puts this package in
build/python/ (PYTHONPATH=build/python); `cmake --install` installs it.
"""

from ._omni import Error, Session
from .policy import OmniPolicy, TemporalEnsembler

__all__ = ["Error", "Session", "OmniPolicy", "TemporalEnsembler"]
