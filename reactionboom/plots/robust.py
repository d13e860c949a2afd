"""Pictures of a robustness study: the pole cloud, the requirement histograms, the Bode band, the
sensitivity bars.

Every function takes plain arrays (what a study holds: one row per sample) and follows the plot
contract of :mod:`reactionboom.plots.figures` (``ax=``, returns a :class:`control.ControlPlot`).
:func:`bode_band` is the envelope itself (numpy only), for a caller that wants the numbers.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .figures import control_plot, figure_axes

__all__ = ["bode_band", "bode_band_plot", "pole_cloud_plot", "requirement_histograms_plot", "sensitivity_plot"]

_MET, _FAILED = "tab:green", "tab:red"
#: Without a ``flexible`` mask, the zoom panel shows the poles lighter damped than this.
LIGHT_DAMPING = 0.05


def _ragged(poles) -> list[np.ndarray]:
    rows = [np.asarray(row, dtype=complex).ravel() for row in (poles if not isinstance(poles, np.ndarray)
                                                                 or poles.ndim > 1 else [poles])]
    if not rows:
        raise ParameterError("poles: give at least one sample")
    return rows


def pole_cloud_plot(poles, met=None, *, flexible=None, ax=None, title: str | None = None):
    """The closed-loop poles of every sample on the s-plane, and the flexible modes zoomed.

    Parameters
    ----------
    poles : array_like of complex
        Shape ``(samples, poles)``, or a list of 1-D arrays (one per sample; lengths may differ), rad/s.
    met : array_like of bool, optional
        Per sample: whether it meets every requirement (green) or not (red); default all met.
    flexible : array_like of bool, optional
        Shaped like ``poles``: the flexible-mode poles, drawn in the zoom panel; default the poles
        with damping ratio below :data:`LIGHT_DAMPING`.
    ax : two matplotlib Axes, optional
        The whole plane and the zoom; default a new figure.
    title : str, optional

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (1, 2); ``lines[0, k]`` the met samples' poles then the failed ones' (markers).
    """
    rows = _ragged(poles)
    met = np.ones(len(rows), dtype=bool) if met is None else np.asarray(met, dtype=bool).ravel()
    if met.size != len(rows):
        raise ParameterError(f"met must give one flag per sample ({len(rows)}), got {met.size}")
    if flexible is None:
        masks = [(-r.real / np.maximum(np.abs(r), 1e-300) < LIGHT_DAMPING) & (np.abs(r) > 0) for r in rows]
    else:
        masks = [np.asarray(m, dtype=bool).ravel() for m in (flexible if not isinstance(flexible, np.ndarray)
                                                              or flexible.ndim > 1 else [flexible])]
        if len(masks) != len(rows) or any(m.size != r.size for m, r in zip(masks, rows, strict=True)):
            raise ParameterError("flexible must be shaped like poles")
    fig, axes = figure_axes(ax, (1, 2), figsize=(11, 4.5), layout="constrained")
    lines = {}
    for a, zoom in zip(axes[0], (False, True), strict=True):
        lines[a] = []
        for ok, color, name in ((True, _MET, "requirements met"), (False, _FAILED, "a requirement fails")):
            pts = [r[m] if zoom else r for r, m, flag in zip(rows, masks, met, strict=True) if flag == ok]
            pts = np.concatenate(pts) if pts else np.zeros(0, complex)
            lines[a] += a.plot(pts.real, pts.imag, "x" if zoom else ".", color=color, ls="none", ms=4,
                               label=f"{name} ({int(np.sum(met == ok))} samples)")
        a.axvline(0.0, color="k", lw=0.8)
        a.set_xlabel("real part (1/s)")
        a.set_ylabel("imaginary part (rad/s)")
        a.grid(True, alpha=0.3)
    axes[0, 0].set_title("closed-loop poles, every sample")
    axes[0, 1].set_title("flexible modes (zoom)")
    axes[0, 0].legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    return control_plot(axes, lines, fig)


def requirement_histograms_plot(values, required, *, names, relations=None, units=None, ax=None, bins: int = 20,
                                title: str | None = None):
    """One histogram per requirement of its value over the samples, with the requirement's line.

    Parameters
    ----------
    values : array_like
        Shape ``(samples, k)``: the achieved value of each of ``k`` requirements per sample.
    required : array_like
        Shape ``(k,)``: the required values (the vertical lines).
    names : sequence of str
        The ``k`` requirements (the axes' labels).
    relations : sequence of str, optional
        ``">="``, ``"<="`` or ``"<"`` per requirement: the side that fails is shaded.
    units : sequence of str, optional
        Units of each requirement (``""`` for a ratio).
    ax : ``k`` matplotlib Axes, optional
        Default a new figure, three panels a row.
    bins : int
    title : str, optional

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape ``(1, k)`` when ``ax`` is given, else ``(rows, 3)`` (unused panels hidden);
        ``lines[i, j]`` the histogram's bars (Rectangles), then the requirement line.  Non-finite values
        (an infinite gain margin) are not drawn; the panel's title counts them.
    """
    values = np.atleast_2d(np.asarray(values, dtype=float))
    required = np.asarray(required, dtype=float).ravel()
    names = list(names)
    k = len(names)
    if values.shape[1] != k or required.size != k:
        raise ParameterError(f"values must be (samples, {k}) and required ({k},): got {values.shape}, "
                             f"{required.shape}")
    units = [""] * k if units is None else list(units)
    shape = (1, k) if ax is not None else (-(-k // 3), min(3, k))
    fig, axes = figure_axes(ax, shape, figsize=(4 * shape[1], 3.2 * shape[0]), layout="constrained")
    lines = {}
    flat = list(axes.flat)
    for j in range(len(flat)):
        a = flat[j]
        if j >= k:
            a.set_visible(False)
            continue
        column = values[:, j]
        finite = column[np.isfinite(column)]
        lines[a] = []
        if finite.size:
            lo, hi = min(finite.min(), required[j]), max(finite.max(), required[j])
            span = hi - lo if hi > lo else max(abs(hi), 1.0) * 1e-3
            _, _, bars = a.hist(finite, bins=bins, range=(lo - 0.02 * span, hi + 0.02 * span),
                                         color="tab:blue", alpha=0.7)
            lines[a] += list(bars)
        if np.isfinite(required[j]):
            lines[a].append(a.axvline(required[j], color=_FAILED, ls="--", lw=1.5, label="required"))
            if relations is not None and finite.size:
                left, right = a.get_xlim()
                bad = (left, required[j]) if relations[j] == ">=" else (required[j], right)
                a.axvspan(*bad, color=_FAILED, alpha=0.08)
                a.set_xlim(left, right)
        unit = f" ({units[j]})" if units[j] else " (-)"
        a.set_xlabel(f"{names[j]}{unit}")
        a.set_ylabel("samples")
        skipped = column.size - finite.size
        a.set_title(names[j] + (f" ({skipped} of {column.size} not finite, not drawn)" if skipped else ""),
                    fontsize=9)
        a.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return control_plot(axes, lines, fig)


def bode_band(frequency_hz, responses, *, reference=None) -> dict:
    """The min/max envelope of frequency responses over samples.

    Parameters
    ----------
    frequency_hz : array_like
        Shape ``(n,)``, increasing (Hz).
    responses : array_like of complex
        Shape ``(samples, n)``: e.g. each sample's loop transfer ``L(j 2 pi f)``.
    reference : array_like of complex, optional
        Shape ``(n,)``: the nominal response; each sample's unwrapped phase is shifted by a multiple of
        360 deg to start nearest its phase (default nearest the first sample's).

    Returns
    -------
    dict
        ``magnitude_db`` and ``phase_deg`` (``(samples, n)``, phase unwrapped along frequency),
        ``magnitude_db_min``, ``magnitude_db_max``, ``phase_deg_min``, ``phase_deg_max`` (``(n,)``).
    """
    f = np.asarray(frequency_hz, dtype=float).ravel()
    G = np.atleast_2d(np.asarray(responses, dtype=complex))
    if G.shape[1] != f.size:
        raise ParameterError(f"responses must be (samples, {f.size}), got {G.shape}")
    with np.errstate(divide="ignore"):
        mag = 20.0 * np.log10(np.abs(G))
    phase = np.degrees(np.unwrap(np.angle(G), axis=1))
    ref = phase[0, 0] if reference is None else np.degrees(np.angle(np.asarray(reference, dtype=complex).ravel()[0]))
    phase -= 360.0 * np.round((phase[:, :1] - ref) / 360.0)
    return {"magnitude_db": mag, "phase_deg": phase, "magnitude_db_min": mag.min(axis=0),
            "magnitude_db_max": mag.max(axis=0), "phase_deg_min": phase.min(axis=0),
            "phase_deg_max": phase.max(axis=0)}


def bode_band_plot(frequency_hz, responses, *, nominal=None, ax=None, title: str | None = None,
                   name: str = "L"):
    """The band of a loop transfer over the samples: magnitude and phase, min/max envelopes filled.

    Parameters
    ----------
    frequency_hz, responses, nominal
        As :func:`bode_band` (``nominal`` is its ``reference``, drawn in black).
    ax : two matplotlib Axes, optional
        Magnitude and phase; default a new figure.
    title : str, optional
    name : str
        The transfer's name in the labels (``"L"``: the loop transfer, dimensionless).

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (2, 1); ``lines[0, 0]`` the magnitude's upper and lower envelope (dB), then
        the nominal; ``lines[1, 0]`` the same for the phase (deg).
    """
    band = bode_band(frequency_hz, responses, reference=nominal)
    f = np.asarray(frequency_hz, dtype=float).ravel()
    fig, axes = figure_axes(ax, (2, 1), figsize=(8, 6), sharex=True, layout="constrained")
    ax_m, ax_p = axes[:, 0]
    n = band["magnitude_db"].shape[0]
    lines = {}
    for a, key in ((ax_m, "magnitude_db"), (ax_p, "phase_deg")):
        lo, hi = band[f"{key}_min"], band[f"{key}_max"]
        a.fill_between(f, lo, hi, color="tab:blue", alpha=0.25, label=f"envelope of {n} samples")
        lines[a] = a.semilogx(f, hi, color="tab:blue", lw=0.8) + a.semilogx(f, lo, color="tab:blue", lw=0.8)
        a.grid(True, which="both", alpha=0.3)
    if nominal is not None:
        one = bode_band(f, np.asarray(nominal, dtype=complex)[None, :])
        lines[ax_m] += ax_m.semilogx(f, one["magnitude_db"][0], color="k", lw=1.2, label="nominal")
        lines[ax_p] += ax_p.semilogx(f, one["phase_deg"][0], color="k", lw=1.2)
    ax_m.axhline(0.0, color="k", lw=0.6, ls=":")
    ax_m.set_ylabel(f"|{name}| (dB)")
    ax_p.set_ylabel(f"phase of {name} (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    ax_m.legend(loc="best", fontsize=8)
    ax_m.set_title(title or f"{name}: band over {n} samples")
    return control_plot(axes, lines, fig)


def sensitivity_plot(names, sensitivities, *, requirements=None, ax=None, title: str | None = None,
                     measure: str = "rank correlation"):
    """Horizontal bars: how strongly each uncertain parameter drives each requirement.

    Parameters
    ----------
    names : sequence of str
        The ``p`` parameters.
    sensitivities : array_like
        Shape ``(p,)`` or ``(k, p)``: one row per requirement (e.g. Spearman's rank correlation of the
        requirement's value with each parameter over the samples, between -1 and 1).
    requirements : sequence of str, optional
        The ``k`` requirements (the legend).
    ax : matplotlib Axes, optional
    title : str, optional
    measure : str
        What the numbers are (the x label; dimensionless).

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape (1, 1); ``lines[0, 0]`` the bars (Rectangles), requirement by requirement,
        bar ``i`` of each the parameter ``names[i]``.
    """
    names = list(names)
    S = np.atleast_2d(np.asarray(sensitivities, dtype=float))
    if S.shape[1] != len(names):
        raise ParameterError(f"sensitivities must have {len(names)} columns (one per parameter), got {S.shape}")
    requirements = [f"requirement {i + 1}" for i in range(S.shape[0])] if requirements is None else list(requirements)
    if len(requirements) != S.shape[0]:
        raise ParameterError(f"requirements must name the {S.shape[0]} rows of sensitivities")
    fig, axes = figure_axes(ax, (1, 1), figsize=(7, 1.0 + 0.5 * len(names) * max(1, S.shape[0]) ** 0.5),
                            layout="constrained")
    a = axes[0, 0]
    k = S.shape[0]
    height = 0.8 / k
    y = np.arange(len(names))
    bars = [a.barh(y - 0.4 + height * (i + 0.5), S[i], height=height, label=requirements[i]) for i in range(k)]
    a.axvline(0.0, color="k", lw=0.8)
    a.set_yticks(y, names)
    a.set_xlabel(f"{measure} (-)")
    a.set_ylabel("uncertain parameter")
    a.grid(True, axis="x", alpha=0.3)
    if k > 1 or requirements:
        a.legend(loc="best", fontsize=8)
    a.set_title(title or f"what drives the requirements ({measure})")
    return control_plot(axes, {a: [rect for group in bars for rect in group]}, fig)
