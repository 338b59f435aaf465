"""The generic linear multibody assembler.

A :class:`Model` is a set of bodies, force elements, wheels and output points.
:meth:`Model.assemble` turns it into a :class:`~rideq.model.system.LinearSystem`
at a given speed.  Every vehicle in rideq — beam carbodies, the 37-DOF coach,
passengers, seats, equipment and calibration effects — is built this way.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Callable, Hashable, Iterable, Iterator

import numpy as np

from .bodies import Body
from .elements import AXES, Element, Point
from .system import LinearSystem, ModelError

__all__ = ["Model", "reuse_stamps", "shared_build"]

#: The memo of :func:`reuse_stamps` (None outside it): ``builds`` maps a build key to
#: (owner, model), ``stamps`` maps ``id(element)`` to its :class:`_Stamped` record,
#: ``rows`` (id(body), point, direction) to (body, its row block), ``prefixes`` the
#: partial sums of the first large model assembled (:class:`_Prefix`), ``hits`` counts
#: the elements whose recorded stamps were re-used.
_REUSE: contextvars.ContextVar[dict | None] = contextvars.ContextVar("rideq_reuse", default=None)


@contextlib.contextmanager
def reuse_stamps() -> Iterator[dict]:
    """Within this block, assemblies of many variants of one model share their work.

    * :func:`shared_build` returns copies of one model per build key that hold the
      *same* body and element objects (vehicles built from the same parameters);
    * every element's stamps are recorded once (its calls, rows and speed law) and
      re-used by any model that holds the same element object on the same body
      objects at the same DOF offsets — a variant that adds an attachment, replaces
      a few elements or one body re-stamps only what changed.

    The matrices are bitwise those of a fresh assembly: the recorded contributions
    are summed in the model's element order exactly as :class:`_Template` sums them
    (tested).  For loops that assemble many trial vehicles (calibration); nothing may
    modify a body or an element in place inside the block (rideq never does: effects
    and attachments replace them).  Nested blocks share the outer memo.  Yields the
    memo (its ``hits`` count is for tests)."""
    memo = _REUSE.get()
    if memo is not None:
        yield memo
        return
    memo = {"builds": {}, "stamps": {}, "rows": {}, "hits": 0}
    token = _REUSE.set(memo)
    try:
        yield memo
    finally:
        _REUSE.reset(token)


def shared_build(owner: object, key: Hashable | None, build: Callable[[], Model]) -> Model:
    """``build()``, or inside :func:`reuse_stamps` a copy (:meth:`Model.copy`) of the
    model first built for ``(owner, key)`` — same bodies and elements, own containers.
    ``key`` None (parameters that cannot be keyed) always builds."""
    memo = _REUSE.get()
    if memo is None or key is None:
        return build()
    k = (id(owner), key)
    hit = memo["builds"].get(k)
    if hit is None or hit[0] is not owner:
        hit = memo["builds"][k] = (owner, build())
    return hit[1].copy()


class Model:
    """A vehicle (or any mechanical system) as bodies + elements.

    Examples
    --------
    >>> m = Model("quarter car")
    >>> m.add_body(Body("mass", 1000.0, dofs=("z",)))
    >>> m.add(SpringDamper(m.point("mass", 0.0), None, "z", k=1e5, c=2e3))
    """

    def __init__(self, name: str = "") -> None:
        self.name = name
        self.bodies: dict[str, Body] = {}
        self.elements: list[Element] = []
        self.wheels: dict[int, float] = {}
        self.output_points: dict[str, tuple[Point, str | tuple[float, float, float]]] = {}

    # -- building --------------------------------------------------------------
    def add_body(self, body: Body) -> Body:
        """Add a body; names must be unique."""
        if body.name in self.bodies:
            raise ModelError(
                f"duplicate body name {body.name!r}: an attachment (equipment, seat, "
                "passenger) may not take the name of a body of the vehicle or of another "
                "attachment; rename it"
            )
        self.bodies[body.name] = body
        return body

    def add(self, *elements: Element) -> None:
        """Add force elements."""
        self.elements.extend(elements)

    def add_wheel(self, number: int, x: float) -> None:
        """Declare wheel (wheelset) ``number`` (1 = leading) at position x [m]."""
        self.wheels[number] = float(x)

    def point(self, body: str, x: float, y: float = 0.0, z: float = 0.0, name: str = "") -> Point:
        """A point on ``body`` at vehicle coordinates (x, y, z) [m]."""
        if body not in self.bodies:
            raise ValueError(f"unknown body {body!r}; bodies are {list(self.bodies)}")
        return Point(body, float(x), float(y), float(z), name)

    def add_output(
        self, name: str, point: Point, direction: str | tuple[float, float, float]
    ) -> None:
        """Declare a displacement output of ``point`` along ``direction``."""
        self.output_points[name] = (point, direction)

    def copy(self) -> Model:
        """Shallow copy that can be extended without touching the original."""
        m = Model(self.name)
        m.bodies = dict(self.bodies)
        m.elements = list(self.elements)
        m.wheels = dict(self.wheels)
        m.output_points = dict(self.output_points)
        return m

    # -- assembly ---------------------------------------------------------------
    @property
    def dofs(self) -> tuple[str, ...]:
        """All DOF names in assembly order."""
        return tuple(d for b in self.bodies.values() for d in b.dof_names)

    def assemble(
        self, speed: float, extra_outputs: Iterable[tuple[str, Point, str]] = ()
    ) -> LinearSystem:
        """Assemble M, C, K, inputs and outputs at ``speed`` [m/s] and validate.

        The stamps are computed once per model (:meth:`_template`): every
        element's contribution is split into a speed-independent part and a
        part ∝ 1/V (creep), so that per speed

            K(V) = K₀ + K₁/V,  C(V) = C₀ + C₁/V,  B(V) = B₀ + B₁/V

        costs a few array additions.  An element whose stamps follow another
        law of V is detected and stamped at each speed instead.
        """
        if not (np.isfinite(speed) and speed > 0):
            raise ValueError(f"speed must be positive and finite, got {speed!r} m/s")
        outs = list(self.output_points.items()) + [(n, (p, d)) for n, p, d in extra_outputs]
        tpl = self._template(outs)
        inv = 1.0 / float(speed)
        K = tpl.K0 + inv * tpl.K1
        C = tpl.C0 + inv * tpl.C1
        Bk = tpl.Bk0 + inv * tpl.Bk1
        Bc = tpl.Bc0 + inv * tpl.Bc1
        channels = tpl.channels
        if tpl.other:  # elements not linear in 1/V: stamped at this speed
            st = tpl.blank(float(speed))
            for el in tpl.other:
                el.stamp(st)
            K = K + st.K
            C = C + st.C
            new = [ch for ch in sorted(st.inputs) if ch not in channels]
            if new:
                channels = tuple(sorted(channels + tuple(new)))
                pos = [channels.index(ch) for ch in tpl.channels]
                grow = np.zeros((st.n, len(channels)))
                Bk, Bc = grow.copy(), grow.copy()
                Bk[:, pos] = tpl.Bk0 + inv * tpl.Bk1
                Bc[:, pos] = tpl.Bc0 + inv * tpl.Bc1
            for ch, (bk, bc) in st.inputs.items():
                j = channels.index(ch)
                Bk[:, j] += bk
                Bc[:, j] += bc
        lin = LinearSystem(
            M=tpl.M.copy(),
            C=C,
            K=K,
            dofs=tpl.dofs,
            Bk=Bk,
            Bc=Bc,
            inputs=channels,
            wheel_positions=tpl.wheel_positions.copy(),
            outputs=tpl.D.copy(),
            output_names=tuple(n for n, _ in outs),
            speed=float(speed),
            symmetric=tpl.symmetric,
            meta={"model": self.name},
        )
        lin.validate()
        return lin

    def _template(self, outs) -> _Template:
        """The stamps of the model split by speed law (cached).

        The cache is keyed on the identity of the bodies and elements and on the
        outputs, so any change to the model (or a different model) rebuilds it.
        """
        key = (
            tuple(map(id, self.bodies.values())),
            tuple(map(id, self.elements)),
            tuple((n, p, d) for n, (p, d) in outs),
            tuple(sorted(self.wheels.items())),
        )
        cached = getattr(self, "_static_cache", None)
        if cached is None or cached[0] != key:
            # (the cache holds the elements and bodies, so their ids cannot be reused)
            numbers = sorted(self.wheels)
            if numbers != list(range(1, len(numbers) + 1)):
                raise ValueError(f"wheels must be numbered 1..N, got {numbers}")
            tpl = _Template(self, outs)
            cached = (key, tpl, tuple(self.elements), tuple(self.bodies.values()))
            self._static_cache = cached
        return cached[1]


class _Recorder:
    """A Stamp that records the calls of one element at one speed (see _Template)."""

    def __init__(self, st: _Assembly, speed: float) -> None:
        self.st = st
        self.speed = speed
        self.calls: list[tuple[str, object, np.ndarray, np.ndarray | None, tuple[float, ...]]] = []
        self.touched: set[str] = set()  # bodies whose rows the element read
        self.opaque = False  # it read the assembly otherwise (n, dofs, offsets, model)

    def __getattr__(self, name: str):
        self.opaque = True
        return getattr(self.st, name)  # n, dofs, offsets, model

    def row(self, point, direction) -> np.ndarray:
        if point is not None:
            self.touched.add(point.body)
        return self.st.row(point, direction)

    def add_stiffness(self, a, b, value) -> None:
        self.calls.append(("K", None, np.asarray(a), np.asarray(b), (float(value),)))

    def add_damping(self, a, b, value) -> None:
        self.calls.append(("C", None, np.asarray(a), np.asarray(b), (float(value),)))

    def add_mass(self, a, b, value) -> None:
        self.calls.append(("M", None, np.asarray(a), np.asarray(b), (float(value),)))

    def add_input(self, wheel, kind, force_row, k, c) -> None:
        if wheel not in self.st.model.wheels:
            raise ValueError(f"contact on undeclared wheel {wheel}")
        self.calls.append(("B", (wheel, kind), np.asarray(force_row), None, (float(k), float(c))))


def _speed_law(calls1, calls2, calls3) -> list[tuple[tuple[float, float], ...]] | None:
    """Per recorded call and value the pair (a, b) of v(V) = a + b/V; None if another law.

    ``calls1``/``calls2`` are recorded at V = 1 and 2 m/s, where a term that is
    constant or ∝ 1/V is split exactly (b = 0 or a = 0 in binary arithmetic);
    ``calls3`` at V = 3 m/s checks the law in between.
    """
    if not len(calls1) == len(calls2) == len(calls3):
        return None
    laws = []
    for c1, c2, c3 in zip(calls1, calls2, calls3, strict=True):
        if c1[0] != c2[0] or c1[0] != c3[0] or c1[1] != c2[1] or c1[1] != c3[1]:
            return None
        for c in (c2, c3):
            if not np.array_equal(c1[2], c[2]) or (
                c1[3] is not None and not np.array_equal(c1[3], c[3])
            ):
                return None
        law = []
        for v1, v2, v3 in zip(c1[4], c2[4], c3[4], strict=True):
            a, b = 2.0 * v2 - v1, 2.0 * (v1 - v2)
            if not abs(a + b / 3.0 - v3) <= 1e-13 * max(abs(v1), abs(v3)):
                return None
            law.append((a, b))
        laws.append(tuple(law))
    return laws


def _record(el: Element, st0: _Assembly, memo: dict | None):
    """(calls at V = 1, speed laws or None) of one element, kept in ``memo``."""
    if el.speed_dependent:  # find its law from stamps at three speeds
        rec = [_Recorder(st0, v) for v in (1.0, 2.0, 3.0)]
        for r in rec:
            el.stamp(r)
        laws = _speed_law(*(r.calls for r in rec))
    else:  # declared independent of V: one stamp, every value constant
        rec = [_Recorder(st0, 1.0)]
        el.stamp(rec[0])
        laws = [tuple((v, 0.0) for v in c[4]) for c in rec[0].calls]
    if memo is not None and el.rows_only and not any(r.opaque for r in rec):
        memo["stamps"][id(el)] = _Stamped.make(el, st0, rec[0], laws)
    return rec[0].calls, laws


class _Stamped:
    """The recorded stamps of one element on the bodies it touched (see
    :func:`reuse_stamps`): the calls with their rows restricted to the DOFs of
    those bodies, valid for any model holding the same body objects at the same
    offsets."""

    __slots__ = ("el", "layout", "idx", "calls", "laws", "other", "adds", "wheels", "_flat", "_raw")

    @classmethod
    def make(cls, el: Element, st0: _Assembly, rec: _Recorder, laws) -> _Stamped:
        """The record, its blocks formed on its first re-use (:meth:`_complete`): most
        elements of a fit's trial vehicles are new every time and never re-used."""
        self = cls()
        self.el, self.laws = el, laws
        self.layout = tuple(
            (name, st0.model.bodies[name], st0.offsets[name]) for name in sorted(rec.touched)
        )
        self.wheels = {ch[0] for what, ch, *_ in rec.calls if what == "B"}  # its input wheels
        self._raw = rec.calls
        return self

    def _complete(self) -> None:
        calls = self._raw
        idx = np.concatenate(
            [np.arange(off, off + len(b.dof_names)) for _, b, off in self.layout]
            or [np.zeros(0, int)]
        )
        # rows_only elements: their vectors vanish outside the bodies they read
        self.calls = [
            (what, ch, a[idx], None if b is None else b[idx], vals)
            for what, ch, a, b, vals in calls
        ]
        self.idx = idx
        self.other = _is_other(self.calls, self.laws)
        # the matrix contributions law·a bᵀ on the rows and columns idx, as _Template adds
        # them (the same products: bitwise the same sums), (what, law term, values)
        self.adds = []
        if not self.other:
            for (what, _, a, b, _), law in zip(self.calls, self.laws, strict=True):
                if what != "B":
                    for lw in (0, 1):
                        if law[0][lw]:
                            self.adds.append((what, lw, (law[0][lw] * np.outer(a, b)).ravel()))
        self._flat = {}
        self._raw = None

    def flat(self, n: int) -> np.ndarray:
        """Flat indices into an n×n matrix of the (idx × idx) block, row-major."""
        got = self._flat.get(n)
        if got is None:
            got = self._flat[n] = (self.idx[:, None] * n + self.idx[None, :]).ravel()
        return got

    @staticmethod
    def find(memo: dict | None, el: Element, st0: _Assembly) -> _Stamped | None:
        """The record of ``el`` if it is valid in the model of ``st0``, else None."""
        if memo is None:
            return None
        hit = memo["stamps"].get(id(el))
        if hit is None or hit.el is not el:
            return None
        bodies, offsets = st0.model.bodies, st0.offsets
        for name, body, off in hit.layout:
            if bodies.get(name) is not body or offsets[name] != off:
                return None
        if not hit.wheels.issubset(st0.model.wheels):
            return None  # let the element raise its own error
        if hit._raw is not None:
            hit._complete()
        memo["hits"] += 1
        return hit

    def expand(self, n: int, inputs_only: bool = False):
        """The recorded calls with their vectors on all n DOFs (only the input
        calls with ``inputs_only``)."""
        calls, idx = [], self.idx
        for what, ch, a, b, vals in self.calls:
            if inputs_only and what != "B":
                calls.append(None)
                continue
            fa = np.zeros(n)
            fa[idx] = a
            if b is None:
                fb = None
            else:
                fb = np.zeros(n)
                fb[idx] = b
            calls.append((what, ch, fa, fb, vals))
        return calls


def _is_other(calls, laws) -> bool:
    """Whether an element's stamps follow another law of V than a + b/V (or give a
    speed-dependent mass): such elements are stamped at every speed."""
    return laws is None or any(
        c[0] == "M" and law[0][1] for c, law in zip(calls, laws, strict=True)
    )


#: Memory for the partial sums kept of one model in :class:`_Prefix` [bytes].
PREFIX_BYTES = 16 * 2**20


class _Prefix:
    """Partial sums of a model's assembly after its first j elements (see
    :func:`reuse_stamps`), for models that start with the same bodies and elements.

    A trial vehicle of a calibration holds the declared vehicle's bodies (the same
    objects, first, at the same offsets) and its elements up to the first one an
    effect replaced, then its own: a suspended mass appends a body and two
    elements, scaled dampers replace a few in the middle.  Its template then
    starts from the declared model's sums after the longest shared first part
    (kept every ``step`` elements, :data:`PREFIX_BYTES` per model) and adds only
    the rest.  Per matrix entry the contributions still arrive in element order, so
    the sums are bitwise those of a fresh assembly; the new DOFs start as a fresh
    assembly starts them (their masses, modal stiffness and damping) — no element
    of the shared part touches them.  Only elements whose stamps are recorded for
    re-use (rows only, :class:`_Stamped`) may be in the shared part."""

    __slots__ = ("bodies", "names", "elements", "wheels", "n", "step", "sums", "others", "ok")

    @classmethod
    def lookup(cls, memo, model: Model) -> tuple[_Prefix, int] | None:
        """(kept model, j): the longest kept first part of ``model``'s elements."""
        if memo is None or not memo.get("prefixes"):
            return None
        bodies = list(model.bodies.values())
        best = None
        for pre in memo["prefixes"]:
            nb = len(pre.bodies)
            if len(bodies) < nb or model.wheels != pre.wheels:
                continue
            if any(b is not c for b, c in zip(bodies, pre.bodies, strict=False)):
                continue
            if tuple(list(model.bodies)[:nb]) != pre.names:
                continue
            els, mine = model.elements, pre.elements
            j = 0
            top = min(len(els), len(mine))
            while j < top and els[j] is mine[j]:
                j += 1
            j = max((k for k in pre.sums if k <= j), default=0)
            if j and (best is None or j > best[1]):
                best = (pre, j)
        return best

    @classmethod
    def recorder(cls, memo, model: Model, st0: _Assembly, start: int) -> _Prefix | None:
        """A record of this model's partial sums if it is the first model of 8 or
        more elements assembled inside :func:`reuse_stamps` (in a calibration: the
        declared vehicle, which every trial vehicle extends)."""
        if memo is None or start or len(model.elements) < 8 or "prefixes" in memo:
            return None
        memo["prefixes"] = []
        pre = cls()
        pre.bodies = tuple(model.bodies.values())
        pre.names = tuple(model.bodies)
        pre.elements = tuple(model.elements)
        pre.wheels = dict(model.wheels)
        pre.n = st0.n
        size = 8 * 6 * st0.n * st0.n + 1
        count = max(1, PREFIX_BYTES // size)
        pre.step = max(1, -(-len(pre.elements) // count))
        pre.sums, pre.others, pre.ok = {}, {}, True
        return pre

    def wants(self, i: int) -> bool:
        return self.ok and i > 0 and i % self.step == 0

    def keep(self, j: int, parts, inputs, other) -> None:
        if self.ok:
            self.sums[j] = (
                {w: p.copy() for w, p in parts.items()},
                {ch: a.copy() for ch, a in inputs.items()},
            )
            self.others[j] = tuple(other)

    def check(self, i: int, el: Element) -> None:
        """Stop keeping sums past an element whose stamps are not recorded for re-use."""
        if self.ok:
            hit = _REUSE.get()["stamps"].get(id(el))
            if hit is None or hit.el is not el:
                self.ok = False
                self.sums = {j: v for j, v in self.sums.items() if j <= i}

    def store(self) -> None:
        if self.sums:
            _REUSE.get()["prefixes"].append(self)

    def restore(self, j: int, parts, inputs, n: int) -> list:
        """Load the sums after element j into ``parts``/``inputs`` (n DOFs, the kept
        model's first); returns the elements of another speed law among them."""
        sums, ins = self.sums[j]
        m = self.n
        for what, p in sums.items():
            parts[what][:, :m, :m] = p
        for ch, a in ins.items():
            full = np.zeros((2, 2, n))
            full[:, :, :m] = a
            inputs[ch] = full
        return list(self.others[j])


class _Template:
    """The assembled model split as X₀ + X₁/V (see :meth:`Model.assemble`)."""

    def __init__(self, model: Model, outs) -> None:
        self.model = model
        st0 = _Assembly(model, 1.0)
        self.dofs, n = st0.dofs, st0.n
        parts = {"M": np.zeros((2, n, n)), "K": np.zeros((2, n, n)), "C": np.zeros((2, n, n))}
        parts["M"][0], parts["K"][0], parts["C"][0] = st0.M, st0.K, st0.C
        inputs: dict[tuple[int, str], np.ndarray] = {}  # channel → (law, k|c, n)
        self.other: list[Element] = []
        memo = _REUSE.get()
        # re-used stamps are added by np.add.at, which adds in index order: per matrix
        # entry the contributions arrive in element order, as with fresh stamps
        pending: dict[tuple[str, int], list] = {}

        def flush():
            for (what, lw), items in pending.items():
                flat = np.concatenate([i for i, _ in items])
                np.add.at(parts[what][lw].reshape(-1), flat, np.concatenate([v for _, v in items]))
            pending.clear()

        elements = model.elements
        start, prefix = 0, _Prefix.lookup(memo, model)
        if prefix is not None:  # the partial sums of a shared first part of the elements
            start = prefix[1]
            self.other = prefix[0].restore(start, parts, inputs, n)
            memo["hits"] += start
        record = _Prefix.recorder(memo, model, st0, start)
        for i in range(start, len(elements)):
            el = elements[i]
            if record is not None and record.wants(i):
                flush()
                record.keep(i, parts, inputs, self.other)
            hit = _Stamped.find(memo, el, st0)
            if hit is not None and not hit.other:
                flat = hit.flat(n)
                for what, lw, vals in hit.adds:
                    pending.setdefault((what, lw), []).append((flat, vals))
                if not hit.wheels:
                    continue  # no input matrices: nothing else to add
                calls, laws = hit.expand(n, inputs_only=True), hit.laws
            else:
                flush()
                if hit is None:
                    calls, laws = _record(el, st0, memo)
                else:
                    calls, laws = hit.expand(n), hit.laws
                if _is_other(calls, laws):
                    self.other.append(el)  # another law of V (or a speed-dependent mass)
                    continue
            for call, law in zip(calls, laws, strict=True):
                if call is None:
                    continue
                what, ch, a, b, _ = call
                if what == "B":
                    arr = inputs.setdefault(ch, np.zeros((2, 2, n)))
                    for i, ab in enumerate(law):  # i: k then c
                        for lw in (0, 1):
                            if ab[lw]:
                                arr[lw, i] += ab[lw] * a
                elif hit is None or hit.other:
                    for lw in (0, 1):
                        if law[0][lw]:
                            parts[what][lw] += law[0][lw] * np.outer(a, b)
            if record is not None:
                record.check(i, el)
        flush()
        if record is not None:
            record.keep(len(elements), parts, inputs, self.other)
            record.store()
        self.M = parts["M"][0]
        self.K0, self.K1 = parts["K"]
        self.C0, self.C1 = parts["C"]
        self.channels = tuple(sorted(inputs))
        cols = [inputs[ch] for ch in self.channels]
        stack = np.stack(cols, axis=-1) if cols else np.zeros((2, 2, n, 0))
        self.Bk0, self.Bk1 = stack[0, 0], stack[1, 0]
        self.Bc0, self.Bc1 = stack[0, 1], stack[1, 1]
        self.D = np.zeros((len(outs), n))  # output rows, filled on their bodies' DOFs
        for k, (_, (p, d)) in enumerate(outs):
            st0.fill_row(self.D[k], p, d)
        self.wheel_positions = np.array([model.wheels[i] for i in sorted(model.wheels)])
        self.symmetric = all(el.symmetric for el in model.elements)
        self._st0 = st0

    def blank(self, speed: float) -> _Assembly:
        """An empty assembly (zero matrices, no inputs) of the model at ``speed``."""
        st = _Assembly.__new__(_Assembly)
        st.__dict__.update(self._st0.__dict__)
        st.speed = speed
        n = st.n
        st.M, st.K, st.C = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
        st.inputs = {}
        return st


class _Assembly:
    """Matrices being filled; implements the Stamp protocol for elements."""

    def __init__(self, model: Model, speed: float) -> None:
        self.model = model
        self.speed = speed
        self.dofs = model.dofs
        self.n = len(self.dofs)
        self.offsets: dict[str, int] = {}
        i = 0
        diag = []
        for b in model.bodies.values():
            self.offsets[b.name] = i
            i += len(b.dof_names)
            diag.append(b.mass_diagonal())
        self.M = np.diag(np.concatenate(diag)) if diag else np.zeros((0, 0))
        self.K = np.zeros((self.n, self.n))
        self.C = np.zeros((self.n, self.n))
        # modal stiffness and damping of flexible bodies
        for b in model.bodies.values():
            j = self.offsets[b.name] + len(b.dofs)
            for k, mode in enumerate(b.modes):
                self.K[j + k, j + k] += mode.stiffness
                self.C[j + k, j + k] += mode.damping_coefficient
        self.inputs: dict[tuple[int, str], tuple[np.ndarray, np.ndarray]] = {}
        self._rows: dict = {}

    def row(self, point: Point | None, direction) -> np.ndarray:
        """Displacement row of ``point`` along ``direction`` (zero for ground).

        Rows are memoised per assembly (elements and outputs share points, and an
        element of unknown speed law is stamped three times); each call returns a
        fresh copy, which the caller may modify."""
        try:
            key = (point, direction)
            hit = self._rows.get(key)
        except TypeError:  # an unhashable direction (an array): not memoised
            key, hit = None, None
        if hit is None:
            hit = self._row(point, direction)
            if key is not None:
                self._rows[key] = hit
        return hit.copy()

    def _row(self, point: Point | None, direction) -> np.ndarray:
        r = np.zeros(self.n)
        self.fill_row(r, point, direction)
        return r

    def fill_row(self, out: np.ndarray, point: Point | None, direction) -> None:
        """Write the row of ``point`` along ``direction`` into the zeroed ``out`` (n,):
        its body's block (:func:`_body_row`) at the body's DOFs; nothing for ground."""
        if point is None:
            return
        body = self.model.bodies[point.body]
        i0 = self.offsets[body.name]
        block = _body_row(body, point, direction)
        out[i0 : i0 + block.size] = block

    def add_stiffness(self, a: np.ndarray, b: np.ndarray, value: float) -> None:
        if value:
            self.K += value * np.outer(a, b)

    def add_damping(self, a: np.ndarray, b: np.ndarray, value: float) -> None:
        if value:
            self.C += value * np.outer(a, b)

    def add_mass(self, a: np.ndarray, b: np.ndarray, value: float) -> None:
        if value:
            self.M += value * np.outer(a, b)

    def add_input(self, wheel: int, kind: str, force_row: np.ndarray, k: float, c: float) -> None:
        if wheel not in self.model.wheels:
            raise ValueError(f"contact on undeclared wheel {wheel}")
        bk, bc = self.inputs.get((wheel, kind), (np.zeros(self.n), np.zeros(self.n)))
        self.inputs[(wheel, kind)] = (bk + k * force_row, bc + c * force_row)


def _body_row(body: Body, point: Point, direction) -> np.ndarray:
    """The row of ``point`` along ``direction`` on the DOFs of ``body`` alone (shared
    by every assembly inside :func:`reuse_stamps` that holds the same body object)."""
    memo = _REUSE.get()
    key = None
    if memo is not None and isinstance(direction, (str, tuple)):
        key = (id(body), point, direction)
        hit = memo["rows"].get(key)
        if hit is not None and hit[0] is body:
            return hit[1]
    vec = np.asarray(AXES[direction] if isinstance(direction, str) else direction, dtype=float)
    arm = (point.x - body.position[0], point.y - body.position[1], point.z - body.position[2])
    block = np.zeros(len(body.dof_names))
    for comp, axis in zip(vec, "xyz", strict=True):
        if comp != 0.0:
            block += comp * body.displacement_coefficients(arm, axis)
    if key is not None:
        block.flags.writeable = False
        memo["rows"][key] = (body, block)
    return block
