"""assc_verify: check the ASSC Scorbot-ER paper model by model, equation by equation, claim by claim."""

from assc_verify.errors import (
    AsscError,
    OptionError,
    ParameterError,
    ShapeError,
    StructureError,
    UrdfError,
)

__version__ = "0.1.0"

__all__ = [
    "AsscError",
    "OptionError",
    "ParameterError",
    "ShapeError",
    "StructureError",
    "UrdfError",
    "__version__",
]
