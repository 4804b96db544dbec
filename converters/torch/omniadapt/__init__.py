"""OmniAdapt policy: PyTorch reference model, training, ONNX export, golden vectors."""

from .config import PolicyConfig, full_config, tiny_config  # noqa: F401
from .model import OmniAdaptPolicy  # noqa: F401

__all__ = ["PolicyConfig", "full_config", "tiny_config", "OmniAdaptPolicy"]
