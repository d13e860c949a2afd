"""What the tuners return: requirements, flexible margins and the :class:`TuningResult`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control

from ..config.loops import loop_table, loops_toml
from ..errors import ParameterError
from ..loops import GimbalLoop, RollOff, WheelLoop
from ..statespace import BoomModel, Pole
from ..units import HZ
from .defaults import GROUPS


class TuningError(ParameterError):
    """A tuning request that cannot even be posed (e.g. a wheel design with the orbit off)."""


# --- results ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Requirement:
    """One requirement and how the design meets it.

    Attributes
    ----------
    name : str
        Keyword of the tuner (``"bandwidth_hz"``, ``"min_gain_margin"``, ...).
    description : str
        What is bounded.
    relation : str
        ``">="``, ``"<="`` or ``"=="`` (equality to :data:`EQUALITY_RTOL`).
    required, achieved : float
        In ``unit``.
    unit : str
    met : bool
    detail : str
        The mode or signal that sets the achieved value (``"flexible 1 at 0.01363 Hz"``).
    """

    name: str
    description: str
    relation: str
    required: float
    achieved: float
    unit: str
    met: bool
    detail: str = ""

    def line(self) -> str:
        """One line of the report: ``OK``/``FAIL``, the description, achieved against required."""
        unit = f" {self.unit}" if self.unit else ""
        detail = f"  ({self.detail})" if self.detail else ""
        return (f"{'OK  ' if self.met else 'FAIL'}  {self.description}: {format_number(self.achieved)}{unit} "
                f"{self.relation} {format_number(self.required)}{unit} required{detail}")

    def as_dict(self) -> dict:
        return {"name": self.name, "description": self.description, "relation": self.relation,
                "required": json_float(self.required), "achieved": json_float(self.achieved), "unit": self.unit,
                "met": self.met, "detail": self.detail}


@dataclass(frozen=True, eq=False)
class TuningResult:
    """What a tuner returns.

    Attributes
    ----------
    tuned : str
        ``"gimbal"``, ``"wheel"`` or ``"both"``.
    gimbal : GimbalLoop or None
    wheel : WheelLoop or None
        The loops of the closed loop (``None``: open).
    model : BoomModel
    requirements : tuple of Requirement
    closed_loop_poles : tuple of Pole
        Labelled as :func:`reactionboom.locus.closed_loop_poles` does, by natural frequency.
    groups : tuple of str
        The group of each pole (``"attitude"``, ``"wheel-loop"``, ``"flexible"``, ``"delay"``: module
        docstring), aligned with ``closed_loop_poles``.
    margins : tuple of reactionboom.margins.ModeMargin
        Per flexible mode and tuned loop.
    reason : str
        Empty when every requirement is met; otherwise one sentence per failed requirement.
    method : str
        What was done.
    elapsed : float
        Wall time of the tuning (s).
    closed_loop : control.StateSpace
        :func:`reactionboom.loops.closed_loop` of the tuned loops.
    """

    tuned: str
    gimbal: GimbalLoop | None
    wheel: WheelLoop | None
    model: BoomModel
    requirements: tuple
    closed_loop_poles: tuple
    groups: tuple
    margins: tuple
    reason: str
    method: str
    elapsed: float
    closed_loop: control.StateSpace = field(repr=False)

    @property
    def feasible(self) -> bool:
        """Whether every requirement is met."""
        return all(r.met for r in self.requirements)

    def __repr__(self) -> str:
        loops = {"gimbal": "gimbal", "wheel": "wheel", "both": "gimbal+wheel"}.get(self.tuned, self.tuned)
        gains = []
        if self.gimbal is not None and self.tuned in ("gimbal", "both"):
            gains += [f"K_B={self.gimbal.K_B:.4g}", f"D_B={self.gimbal.D_B:.4g}"]
        if self.wheel is not None and self.tuned in ("wheel", "both"):
            gains += [f"K_W={self.wheel.K_W:.4g}", f"D_W={self.wheel.D_W:.4g}"]
        verdict = ("feasible" if self.feasible else
                   f"NOT feasible ({len(self.failed)} of {len(self.requirements)} requirements fail)")
        return f"<TuningResult {loops} {verdict}: {' '.join(gains)}>"

    def _repr_html_(self) -> str:
        """Jupyter: the tuned gains, then each requirement (met or not)."""
        from ..display import html_table

        gains = []
        if self.gimbal is not None and self.tuned in ("gimbal", "both"):
            gains += [("K_B", self.gimbal.K_B, "N*m/rad"), ("D_B", self.gimbal.D_B, "N*m*s"),
                      ("delay", self.gimbal.delay, "s")]
        if self.wheel is not None and self.tuned in ("wheel", "both"):
            gains += [("K_W", self.wheel.K_W, "N*m/rad"), ("D_W", self.wheel.D_W, "s")]
        verdict = "all requirements met" if self.feasible else f"NOT FEASIBLE: {self.reason}"
        reqs = [("OK" if r.met else "FAIL", r.description, r.achieved, r.relation, r.required, r.unit, r.detail)
                for r in self.requirements]
        return (html_table(["gain", "value", "unit"], [(n, v, u) for n, v, u in gains], caption=f"tuned {self.tuned}: "
                           f"{verdict}")
                + html_table(["", "requirement", "achieved", "", "required", "unit", "detail"], reqs,
                             caption="requirements"))

    @property
    def loop(self):
        """The tuned loop: a GimbalLoop, a WheelLoop, or ``(gimbal, wheel)`` for ``tuned == "both"``."""
        return {"gimbal": self.gimbal, "wheel": self.wheel}.get(self.tuned, (self.gimbal, self.wheel))

    def poles(self) -> list[Pole]:
        """The labelled closed-loop poles (what :mod:`reactionboom.testing` reads)."""
        return list(self.closed_loop_poles)

    def group(self, name: str) -> list[Pole]:
        """Poles of a group: ``"attitude"``, ``"wheel-loop"``, ``"flexible"``, ``"delay"``."""
        if name not in GROUPS:
            raise ParameterError(f"unknown group {name!r}; groups: {', '.join(GROUPS)}")
        return [p for p, g in zip(self.closed_loop_poles, self.groups, strict=True) if g == name]

    def requirement(self, name: str) -> Requirement:
        for r in self.requirements:
            if r.name == name:
                return r
        raise KeyError(f"no requirement {name!r}; requirements: {', '.join(r.name for r in self.requirements)}")

    @property
    def failed(self) -> list[Requirement]:
        return [r for r in self.requirements if not r.met]

    def report(self) -> str:
        """The human-readable report: loops, requirements (OK/FAIL), margins, poles of the slow band."""
        lines = [f"tuned {self.tuned} loop{'s' if self.tuned == 'both' else ''}: {self.method} "
                 f"({self.elapsed:.2f} s); {self.model.n_modes} {self.model.basis} modes"]
        if self.gimbal is not None and self.tuned in ("gimbal", "both"):
            lines.append("gimbal loop: " + _describe_gimbal(self.gimbal))
        if self.wheel is not None and self.tuned in ("wheel", "both"):
            lines.append("wheel loop:  " + _describe_wheel(self.wheel, self.model))
        lines.append("requirements:")
        lines += ["  " + r.line() for r in self.requirements]
        worst = sorted(self.margins, key=lambda m: m.margin)[:3]
        if worst:
            lines.append("smallest flexible gain margins: " + "; ".join(
                f"{m.label} ({m.loop}) {format_number(m.margin)} at {m.natural_frequency_hz:.4g} Hz" for m in worst))
        for name in ("wheel-loop", "attitude"):
            ps = [p for p in self.group(name) if p.value.imag >= 0]
            lines.append(f"{name} poles: " + "; ".join(
                f"{p.label} {p.natural_frequency / HZ:.3g} Hz zeta {format_number(p.damping_ratio)}" for p in ps))
        lines.append("all requirements met" if self.feasible else f"NOT FEASIBLE: {self.reason}")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "tuned": self.tuned,
            "feasible": self.feasible,
            "reason": self.reason,
            "method": self.method,
            "elapsed_s": self.elapsed,
            "gimbal_loop": None if self.gimbal is None else loop_table(self.gimbal),
            "wheel_loop": None if self.wheel is None else loop_table(self.wheel),
            "requirements": [r.as_dict() for r in self.requirements],
            "margins": [m.as_dict() for m in self.margins],
            "poles": [
                {"label": p.label, "group": g, "real": p.value.real, "imag": p.value.imag,
                 "natural_frequency_hz": p.natural_frequency / HZ, "damping_ratio": json_float(p.damping_ratio)}
                for p, g in zip(self.closed_loop_poles, self.groups, strict=True)
            ],
        }

    def config_text(self) -> str:
        """The loops as ``[gimbal_loop]`` / ``[wheel_loop]`` TOML tables (what ``--config`` reads)."""
        return loops_toml(self.gimbal, self.wheel, comment=self.config_comment())

    def config_comment(self) -> str:
        """The comment :meth:`config_text` writes above the tables: the verdict and one line per requirement."""
        lines = [f"tuned by reactionboom ({self.tuned}): {'all requirements met' if self.feasible else 'NOT FEASIBLE'}"]
        lines += [r.line() for r in self.requirements]
        return "\n".join(lines)



def format_number(x: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.4g}"


def json_float(x):
    return None if x is None or not math.isfinite(x) else float(x)


def _describe_gimbal(g: GimbalLoop) -> str:
    text = f"K_B = {g.K_B:.6g} N*m/rad, D_B = {g.D_B:.6g} N*m*s, delay {g.delay:g} s (Pade {g.pade_order})"
    return text + ", " + _describe_roll_off(g.roll_off)


def _describe_wheel(w: WheelLoop, model: BoomModel) -> str:
    text = f"K_W = {w.K_W:.6g} N*m/rad, D_W = {w.D_W:.6g} s"
    text += ", " + _describe_roll_off(w.roll_off)
    if w.roll_off is not None and w.roll_off.lowpass_frequency and model.config.orbit.rate > 0:
        text += f" ({w.roll_off.lowpass_frequency / model.config.orbit.rate:.4g} x orbital rate)"
    return text


def _describe_roll_off(f: RollOff | None) -> str:
    if f is None or not f.n_states:
        return "no roll-off"
    parts = []
    if f.lowpass_frequency is not None:
        parts.append(f"order-{f.lowpass_order} low-pass at {f.lowpass_frequency / HZ:.6g} Hz")
    parts += [f"notch at {n.frequency / HZ:.6g} Hz" for n in f.notches]
    return "roll-off " + " and ".join(parts)

