"""Generic linear multibody model assembler (bodies, points, elements, contacts).

``model`` knows nothing of track spectra, comfort, files or the command line.
"""

from .assembler import Model
from .beam import free_free_curvature, free_free_frequency, free_free_root, free_free_shape
from .bodies import RIGID_DOFS, Body, Mode, beam_mode, tabulated_mode
from .creep import LATERAL_GAINS, KalkerCreep, RailNode, add_rail_node, without_creep
from .elements import Contact, Element, Point, PointMass, SpringDamper
from .system import LinearSystem, ModelError

__all__ = [
    "Model",
    "Body",
    "Mode",
    "beam_mode",
    "tabulated_mode",
    "RIGID_DOFS",
    "Point",
    "Element",
    "SpringDamper",
    "PointMass",
    "Contact",
    "KalkerCreep",
    "RailNode",
    "add_rail_node",
    "without_creep",
    "LATERAL_GAINS",
    "LinearSystem",
    "ModelError",
    "free_free_root",
    "free_free_shape",
    "free_free_frequency",
    "free_free_curvature",
]
