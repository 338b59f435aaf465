"""The effect library: named physical effects a model may lack (its own layer).

Each effect is built from attachments of the generic assembler (or, for
track effects, a periodic component of the track spectrum) — never a special
case in the engine.  Effects select vehicle elements by their declared role
(:data:`rideq.model.ROLES`), carbody modes by their declared kind
(``Mode.role``, e.g. ``"vertical_bending_1"``) and positions through the
family's :class:`~rideq.vehicles.families.Geometry` — never by the names one
family happens to use.

The registry :data:`EFFECTS` is the single source of truth: every
:class:`Effect` carries its fitted parameters with bounds, its discrete
variants, its starting points from the residual features and its
applicability test on a vehicle and a set of measurements.

===========================  ==================================================
name                         parameters (JSON keys)
===========================  ==================================================
``suspended_mass``           position_m, mass_kg, frequency_hz, damping_ratio
``passengers``               total_mass_kg, frequency_hz, damping_ratio (model B)
``seat``                     frequency_hz, damping_ratio, mass_kg (sensor on a seat)
``carbody_mode``             frequency_hz, damping_ratio, shape (symmetric/antisym.)
``modal_damping``            mode (kind), damping_ratio
``modal_frequency``          mode (kind), frequency_hz
``damper_series_stiffness``  element (role), stiffness_n_m (bushing in series)
``track_stiffness``          stiffness_n_m (track in series with the contact)
``periodic_track``           wavelength_m, depth_m, dip_length_m, amplitude_m
``suspension_damping``       element (role), scale, damping_n_s_m
``suspension_stiffness``     element (role), scale, stiffness_n_m
``conicity``                 conicity (equivalent conicity of the wheelsets)
``wheel_out_of_round``       order, amplitude_m, wheelset (number or "all"), diameter_m
===========================  ==================================================

Layout: :mod:`.registry` (what an effect is, lookup, application), then one
module per kind — :mod:`.body` (carbody side), :mod:`.suspension` (elements and
contacts) and :mod:`.track` (input side).  A new effect is one ``register(...)``
call in the module of its kind; the model modifiers it is built from live in
:mod:`rideq.vehicles.modifiers`.
"""

from . import body, suspension, track  # noqa: F401  (each registers its effects)
from .registry import (
    EFFECTS,
    Effect,
    FitContext,
    FitParam,
    applicable,
    apply_effect,
    get_effect,
    register,
)
from .track import ASSUMED_WHEEL_DIAMETER, periodic_component, wheel_diameter, wheel_polygon

__all__ = [
    "ASSUMED_WHEEL_DIAMETER",
    "EFFECTS",
    "Effect",
    "FitContext",
    "FitParam",
    "applicable",
    "apply_effect",
    "get_effect",
    "periodic_component",
    "register",
    "wheel_diameter",
    "wheel_polygon",
]
