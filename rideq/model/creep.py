"""Linear wheel–rail creep (Kalker) of a coned wheelset, and lateral rail nodes.

A :class:`KalkerCreep` element is one wheelset's pair of contacts: the left
contact (y = +a) and the right contact (y = −a), each a point on the wheelset
body at rail level.  It stamps the linear creep forces and moments (and
optionally the gravitational stiffness of coned wheels) into C, K and the
input matrices through the :class:`~rideq.model.elements.Stamp` protocol.
C and K are not symmetric, so the element declares ``symmetric = False``.

Kinematics (small motions, constant forward speed V, x forward, y left, z up)
-----------------------------------------------------------------------------
For each contact i ∈ {L, R} with side sign s_i = +1 (left), −1 (right):

* u_i  lateral displacement of the wheel's material point at the contact,
  u_i = y_w + r₀ φ_w for a wheelset with lateral y_w and roll φ_w (the point
  is r₀ below the axle, so roll swings it sideways);
* x_i  longitudinal displacement of that point, x_i = −s_i a ψ_w for yaw ψ_w;
* ψ_w  the wheelset yaw, recovered from the two points as (x_R − x_L)/(2a);
* e_i  the lateral rail displacement under that wheel: either the track input
  e_i = Σ_k g_ik r_k(wheel) (rail rigid in the creep path; with rideq's
  conventions g = 1 for alignment, g = ±½ for gauge widening) or the lateral
  DOF n_i of a rail node that the track flexibility supports (see
  :func:`add_rail_node`), n_i = e_i + w_i with w_i the elastic deflection;
* d_i = u_i − e_i  (or u_i − n_i)  the lateral position of the contact on the
  tread relative to its rail: it sets the rolling radius r_i = r₀ + s_i λ d_i
  of a cone of conicity λ (the larger radius lies towards the flange).

All displacements are absolute (track-fixed axes of the straight design
track).  The irregularity e(x) is the *geometry* of a stationary rail, not a
motion: the wheel passing over it sees the rail's material at rest (rigid
rail) or moving with the elastic deflection rate ẇ_i = ṅ_i − ė_i (rail node),
and the rail's local direction e_i′ = ∂e_i/∂x = ė_i/V.

Creepages (dimensionless), linearised about centred rolling at V/r₀ rad/s:

    ξx_i = ẋ_i / V − s_i λ d_i / r₀          (longitudinal)
    ξy_i = (u̇_i − ẇ_i) / V − ψ_w              (lateral: wheel velocity relative
                                                to the rail material; ẇ_i = 0
                                                on a rigid rail)
    ξsp_i = ψ̇_w / V                           (spin; the static spin of the
                                                two coned treads cancels)

In coordinates relative to the rail, y_r = u − e and ψ_r = ψ − e′, the lateral
creepage is the familiar ẏ_r/V − ψ_r: the ė/V and e′ terms cancel.  Writing
ḋ/V − ψ instead (rail velocity with the absolute yaw) would leave a force
−f11·θ per contact on a vehicle that follows a rigidly rotated track
(e = θx, y = θx, ψ = θ); tests/model/test_creep.py checks that the
generalised force of such a rotation, and of a rigid shift, is zero.

Creep forces on wheel i (linear Kalker theory, per contact, with the
coefficient numbering of Garg & Dukkipati: f11 lateral, f12 lateral/spin,
f22 spin, f33 longitudinal):

    Fx_i = −f33 ξx_i
    Fy_i = −f11 ξy_i − f12 ξsp_i
    Mz_i =  f12 ξy_i − f22 ξsp_i

Fx_i acts along x at the contact point, Fy_i along y at the contact point
(so it also rolls the wheelset, moment r₀·Fy_i), Mz_i as a moment about z on
the wheelset.  When e_i is a rail node, −Fy_i acts on the node.

Gravitational stiffness (option ``axle_load`` W > 0): on coned wheels over
knife-edge rails a lateral shift rolls the wheelset kinematically by
λ(d_L + d_R)/(2a); the contact normals rotate with it and the lateral
components of the two wheel loads W/2 no longer cancel, giving

    Fg_i = −(W/2)(λ/a) d_i     (lateral, at contact i; total −Wλ/a · d̄)

With the same option the yaw moment of the wheel loads is included: a coned
wheelset yawed by ψ − e_i′ relative to the rail touches each knife-edge rail at
a point shifted longitudinally by ±(a − r₀λ)(ψ − e_i′), where the lateral
normal-force components ∓(W/2)λ act, so

    Mg = Σ_i ½ W λ (a − r₀ λ)(ψ − e_i′) ≈ ½ W a λ Σ_i (ψ − e_i′)
                                           (gravitational yaw stiffness −Wλa,
                                            destabilising; half per contact)

with e_i′ = Σ_k g_ik ṙ_k / V the direction of rail i's geometry (a rail node
carries no rotation: its direction is the geometry's).  Garg & Dukkipati
(1984 ch. 7) write it −W a δ₀ ψ with the contact angle δ₀ = λ of a cone;
rideq keeps the leading term −Wλa.

Roll-induced spin (option ``roll_spin``): when the contact normal is set by
the rail (the contact plane taken track-fixed, the usual linear-model
simplification), a wheelset rolled by φ relative to the track tilts its spin
axis, adding Ω·φ = (V/r₀)·φ to the spin rate about the normal of both wheels:

    ξsp_i = ψ̇/V + (φ_w − Δh/(2a))/r₀          (Δh: cross level, left minus right)

Its forces are −f12 ξsp (lateral) and −f22 ξsp (yaw moment).  For a pure cone
on a knife-edge rail the normal turns with the wheel and the term cancels, so
it is off unless asked for.

Summed over both wheels for a rigid rail with alignment e these reproduce the
classical linear wheelset equations (absolute y, ψ; e′ = ė/V)

    m ÿ + 2 f11 (ẏ/V − ψ) + 2 f12 ψ̇/V + (Wλ/a)(y − e) = Q_y
    I_z ψ̈ + 2 f33 (a² ψ̇/V + aλ (y − e) / r₀) − 2 f12 (ẏ/V − ψ) + 2 f22 ψ̇/V
        − Wλa (ψ − e′) = Q_ψ

(the relative-coordinate form, y_r = y − e, ψ_r = ψ − e′, is the same with
the rail's curvature e″ entering through ÿ and ψ̇)

(Garg & Dukkipati, *Dynamics of Railway Vehicle Systems*, 1984, ch. 7;
Wickens, *Fundamentals of Rail Vehicle Dynamics*, 2003, ch. 2 for the
coned-wheel gravitational stiffness; Iwnicki (ed.), *Handbook of Railway
Vehicle Dynamics*, 2006, chapter on wheel–rail contact for the creepages).
Without inertia and with f11, f33 → ∞ the first two give Klingel's kinematic
oscillation of wavelength 2π·√(r₀ a / λ).

Speed dependence: the damping terms (those with a time derivative) scale as
1/V, the stiffness terms do not depend on V.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .assembler import Model
from .bodies import Body
from .elements import Contact, Element, Point, Stamp

__all__ = ["KalkerCreep", "RailNode", "add_rail_node", "without_creep", "LATERAL_GAINS"]

#: Lateral rail displacement per unit irregularity, left and right rail:
#: alignment moves both rails, gauge widening moves the left rail +½, the right −½.
LATERAL_GAINS: dict[str, dict[str, float]] = {
    "left": {"alignment": 1.0, "gauge": 0.5},
    "right": {"alignment": 1.0, "gauge": -0.5},
}


@dataclass(frozen=True)
class RailNode(Point):
    """The point of a lateral rail node (:func:`add_rail_node`).

    ``gains`` are the lateral rail geometry per unit irregularity that the
    node's track spring is tied to, as (type, gain) pairs [m/m]: the node's
    DOF n is the rail's position e + w, so the creep element needs e to
    separate the rail material's elastic rate ẇ from the geometry's ė.
    """

    gains: tuple[tuple[str, float], ...] = ()


@dataclass
class KalkerCreep(Element):
    """Linear Kalker creep forces of one coned wheelset on two rails.

    Parameters
    ----------
    left, right : contact points on the wheelset body at rail level, left rail
        (y = +a) and right rail (y = −a) [m]
    wheel : wheelset number (1 = leading) whose track inputs the rails carry
    r0 : nominal rolling radius [m]
    conicity : effective conicity λ [-]
    f11 : lateral creep coefficient, per contact [N]
    f12 : lateral/spin creep coefficient, per contact [N m]
    f22 : spin creep coefficient, per contact [N m²]
    f33 : longitudinal creep coefficient, per contact [N]
    axle_load : W, the vertical load of the wheelset on the rails, for the
        gravitational stiffnesses Wλ/a (lateral) and −Wλa (yaw); 0 omits them [N]
    roll_spin : include the roll-induced spin creepage (φ_w − Δh/2a)/r₀ of a
        track-fixed contact plane (module docstring)
    rail_left, rail_right : lateral rail nodes (:class:`RailNode`, made by
        :func:`add_rail_node`), or None for a rail that follows the track
        input directly
    gains_left, gains_right : lateral rail displacement per unit irregularity
        of each type, used when the rail follows the input [m/m]
        (default :data:`LATERAL_GAINS`)
    name : element name

    Notes
    -----
    Equations, sign conventions and sources are in the module docstring.  The
    half gauge a is half the lateral distance between ``left`` and ``right``.
    """

    speed_dependent = True  # creep terms scale with 1/V
    rows_only = True  # its vectors are sums and multiples of contact and rail rows

    left: Point
    right: Point
    wheel: int
    r0: float
    conicity: float
    f11: float
    f12: float
    f22: float
    f33: float
    axle_load: float = 0.0
    roll_spin: bool = False
    rail_left: RailNode | None = None
    rail_right: RailNode | None = None
    gains_left: Mapping[str, float] = field(default_factory=lambda: dict(LATERAL_GAINS["left"]))
    gains_right: Mapping[str, float] = field(default_factory=lambda: dict(LATERAL_GAINS["right"]))
    name: str = ""
    role: str = "creep"
    symmetric: bool = field(default=False, init=False)

    def __post_init__(self) -> None:
        if self.left.body != self.right.body:
            raise ValueError(f"creep {self.name!r}: both contacts must be on the same wheelset")
        if not self.left.y > self.right.y:
            raise ValueError(f"creep {self.name!r}: the left contact must have the larger y")
        if not (np.isfinite(self.r0) and self.r0 > 0):
            raise ValueError(f"creep {self.name!r}: r0 must be > 0, got {self.r0!r}")
        for rail in (self.rail_left, self.rail_right):
            if rail is not None and not isinstance(rail, RailNode):
                raise ValueError(
                    f"creep {self.name!r}: a rail must be a RailNode from add_rail_node "
                    "(its geometry gains give the rail material's velocity), "
                    f"got {type(rail).__name__}"
                )
        for key in ("conicity", "f11", "f12", "f22", "f33", "axle_load"):
            v = float(getattr(self, key))
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"creep {self.name!r}: {key} must be finite and >= 0, got {v!r}")

    @property
    def half_gauge(self) -> float:
        """Half the lateral distance between the contacts, a [m]."""
        return 0.5 * (self.left.y - self.right.y)

    # -- stamping -----------------------------------------------------------------
    def stamp(self, st: Stamp) -> None:
        V = float(st.speed)
        a = self.half_gauge
        lam, r0 = float(self.conicity), float(self.r0)
        f11, f12, f22, f33 = (float(v) for v in (self.f11, self.f12, self.f22, self.f33))
        xL, xR = st.row(self.left, "x"), st.row(self.right, "x")
        psi = (xR - xL) / (2.0 * a)  # yaw row: x_L = −aψ, x_R = +aψ
        W = float(self.axle_load)
        if self.roll_spin:
            # roll row from the contacts' vertical motion; track roll = Δh/(2a)
            roll = (st.row(self.left, "z") - st.row(self.right, "z")) / (2.0 * a)
            g_roll = {"cross_level": 1.0 / (2.0 * a)}
        else:
            roll, g_roll = None, {}
        sides = (
            (+1.0, self.left, self.rail_left, self.gains_left, xL),
            (-1.0, self.right, self.rail_right, self.gains_right, xR),
        )
        for s, contact, rail, gains, xrow in sides:
            u = st.row(contact, "y")
            if rail is None:
                geom = dict(gains)  # the rail is the track geometry itself
                rail_row = np.zeros_like(u)
                d, g_d = u, geom  # d = u − Σ g r
                slip, g_slip = u, {}  # rail material at rest: slip velocity u̇
            else:
                geom = dict(rail.gains)  # the geometry the node is tied to
                rail_row = st.row(rail, "y")
                d, g_d = u - rail_row, {}  # d = u − n
                # slip velocity u̇ − ẇ = u̇ − ṅ + Σ g ṙ (elastic deflection rate only)
                slip, g_slip = d, {k: -v for k, v in geom.items()}

            # longitudinal: Fx = −f33 ẋ/V + f33 s λ/r0 · d   (at the contact, along x)
            self._term(st, xrow, xrow, -f33 / V, {}, damping=True)
            self._term(st, xrow, d, f33 * s * lam / r0, g_d)
            # lateral: Fy = −f11 ξy − f12 ψ̇/V, ξy = slip/V − ψ
            # (on the wheel; −Fy on the rail node)
            for P, sign in ((u, 1.0), (rail_row, -1.0)):
                if not P.any():
                    continue
                self._term(st, P, slip, -sign * f11 / V, g_slip, damping=True)
                self._term(st, P, psi, sign * f11, {})
                self._term(st, P, psi, -sign * f12 / V, {}, damping=True)
                if W > 0 and lam > 0:
                    self._term(st, P, d, -sign * 0.5 * W * lam / a, g_d)
                if roll is not None:  # Fy ⊃ −f12 ξsp, roll part (φ − Δh/2a)/r0
                    self._term(st, P, roll, -sign * f12 / r0, g_roll)
            # spin moment: Mz = f12 ξy − f22 ψ̇/V  (about z, on the wheelset)
            self._term(st, psi, slip, f12 / V, g_slip, damping=True)
            self._term(st, psi, psi, -f12, {})
            self._term(st, psi, psi, -f22 / V, {}, damping=True)
            if roll is not None:
                self._term(st, psi, roll, -f22 / r0, g_roll)
            if W > 0 and lam > 0:  # gravitational yaw moment ½Wλa(ψ − e′), per contact
                self._term(st, psi, psi, 0.5 * W * lam * a, {})
                self._term(st, psi, None, 0.5 * W * lam * a / V, geom, damping=True)

    def _term(
        self,
        st: Stamp,
        P: np.ndarray,
        D: np.ndarray | None,
        coef: float,
        gains: Mapping[str, float],
        damping: bool = False,
    ) -> None:
        """Stamp the generalised force Q = Pᵀ·coef·(D q − Σ_k g_k r_k).

        With ``damping`` the force is Pᵀ·coef·(D q̇ − Σ_k g_k ṙ_k).  Moved to
        the left-hand side, K (or C) gets −coef·P Dᵀ; the input part is a
        right-hand side −coef·g_k·Pᵀ per unit r_k (B_k) or ṙ_k (B_c).
        ``D = None`` stamps the input part only.
        """
        if coef == 0.0:
            return
        if D is not None:
            if damping:
                st.add_damping(P, D, -coef)
            else:
                st.add_stiffness(P, D, -coef)
        for kind, gain in gains.items():
            if gain:
                b = -coef * float(gain)
                st.add_input(self.wheel, kind, P, 0.0 if damping else b, b if damping else 0.0)


def add_rail_node(
    model: Model,
    name: str,
    x: float,
    y: float,
    z: float,
    mass: float,
    k: float,
    c: float,
    wheel: int,
    gains: Mapping[str, float],
) -> Point:
    """Add a lateral rail node supported by the track's lateral flexibility.

    The node is a body with one lateral DOF ``<name>.y`` at (x, y, z), tied
    by a spring k and damper c (the series track stiffness and damping under
    one wheel) to the lateral rail input Σ g_k r_k(wheel).  A creep element
    given this node's point as ``rail_left``/``rail_right`` then acts on the
    node, so the track flexibility is *in series* with the contact.

    Parameters
    ----------
    model : the model to extend
    name : body name of the node
    x, y, z : position of the node (under the wheel, at rail level) [m]
    mass : effective lateral track mass of the node [kg]; a series
        spring–creep connection without mass is a first-order (descriptor)
        system, and the assembler needs M positive definite, so the node
        carries the rail/sleeper mass that moves with it.  Keep its frequency
        √(k/m)/2π well above the band studied; the results then do not depend
        on it (tests/model/test_creep.py checks the massless limit).
    k : lateral track stiffness under the wheel [N/m]
    c : lateral track damping under the wheel [N s/m]
    wheel : wheelset number whose inputs drive the node
    gains : lateral rail displacement per unit irregularity [m/m]

    Returns
    -------
    RailNode
        The node's point, to pass to :class:`KalkerCreep`.
    """
    model.add_body(Body(name, float(mass), ("y",), {}, (float(x), float(y), float(z))))
    model.point(name, x, y, z)  # validates the body
    pt = RailNode(name, float(x), float(y), float(z), gains=tuple(dict(gains).items()))
    model.add(
        Contact(pt, "y", float(k), float(c), wheel, dict(gains), name=f"{name}.track", role="track")
    )
    return pt


def without_creep(model: Model) -> Model:
    """A copy of ``model`` without its :class:`KalkerCreep` elements.

    Its K and C are then symmetric, so the undamped natural frequencies of the
    suspension (:func:`rideq.analysis.undamped_modes`) are defined.
    """
    m = model.copy()
    m.elements = [e for e in m.elements if not isinstance(e, KalkerCreep)]
    return m
