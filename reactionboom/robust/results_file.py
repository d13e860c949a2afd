"""The results file of a study: CSV, one row per sample, written as batches finish and read back to resume.

Columns: ``index``, one per parameter (its config path, SI), then per requirement its achieved value
(``NAME``) and whether it is met (``NAME.met``, 0 or 1), ``stable`` (0/1), the margins
(``gimbal.phase_margin_deg``, ...; empty when not measured) and ``error`` (empty when the sample was
evaluated).  Floats are written with ``repr`` (exact round trip; ``inf``, ``nan``).

The header is written atomically (a temporary file renamed over the target); each finished batch is
appended with one ``write`` and flushed, so an interrupted study leaves whole rows (a torn last line,
without its newline, is ignored on reading).  Resuming (:func:`read_results`) checks that the file's columns
are this study's and that each row's parameter values are exactly those this study draws for its index
(another seed or method is refused), then only the missing samples are evaluated.
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

from ..errors import ReactionBoomError
from .evaluate import LOOPS, MARGIN_NAMES, SampleResult


def columns(names, requirements) -> list[str]:
    cols = ["index", *names]
    for r in requirements:
        cols += [r, f"{r}.met"]
    cols.append("stable")
    cols += [f"{loop}.{m}" for loop in LOOPS for m in MARGIN_NAMES]
    cols.append("error")
    return cols


def _float(x) -> str:
    return repr(float(x))


def row(sample: SampleResult, requirements) -> list[str]:
    out = [str(sample.index), *(_float(v) for v in sample.values)]
    for r in requirements:
        achieved, met = sample.requirements.get(r, (math.nan, False))
        out += [_float(achieved), "1" if met else "0"]
    out.append("1" if sample.stable else "0")
    out += [_float(sample.margins[loop][m]) if loop in sample.margins else "" for loop in LOOPS for m in MARGIN_NAMES]
    out.append(sample.error)
    return out


def _lines(rows) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(rows)
    return buffer.getvalue()


def start(path, names, requirements) -> None:
    """Write the header (atomically), replacing any file there."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.partial")
    try:
        tmp.write_text(_lines([columns(names, requirements)]), encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        raise ReactionBoomError(f"cannot write the results file {str(path)!r}: {exc.strerror or exc}") from None


def append(path, samples, requirements) -> None:
    """Append finished samples (one write, flushed to disk)."""
    text = _lines([row(s, requirements) for s in samples])
    with open(path, "a", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())


def read_results(path, names, requirements, values) -> dict[int, SampleResult]:
    """The samples already in ``path`` (``{index: SampleResult}``), checked against this study (module
    docstring); ``values`` is the study's ``(n, p)`` array."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]  # a torn last row: cut off (atomically), so the next batch starts a line
        tmp = path.with_name(f".{path.name}.{os.getpid()}.partial")
        tmp.write_text("".join(lines), encoding="utf-8")
        os.replace(tmp, path)
    reader = list(csv.reader(lines))
    expected = columns(names, requirements)
    if not reader or reader[0] != expected:
        raise ReactionBoomError(f"{path}: not the results file of this study (its columns differ: other parameters "
                                "or requirements); give another file, or --force to start it afresh")
    out = {}
    p = len(names)
    for number, fields in enumerate(reader[1:], start=2):
        if len(fields) != len(expected):
            raise ReactionBoomError(f"{path}: line {number} has {len(fields)} fields, expected {len(expected)}")
        try:
            index = int(fields[0])
            vals = tuple(float(x) for x in fields[1:1 + p])
        except ValueError:
            raise ReactionBoomError(f"{path}: line {number} is not a row of numbers") from None
        if not 0 <= index < len(values) or vals != tuple(float(v) for v in values[index]):
            raise ReactionBoomError(f"{path}: line {number} (sample {index}) has other parameter values than this "
                                    "study draws (another seed, method or sample count?); give --force to start "
                                    "it afresh")
        reqs, k = {}, 1 + p
        for r in requirements:
            reqs[r] = (float(fields[k]), fields[k + 1] == "1")
            k += 2
        stable = fields[k] == "1"
        k += 1
        margins = {}
        for loop in LOOPS:
            got = fields[k:k + len(MARGIN_NAMES)]
            k += len(MARGIN_NAMES)
            if all(got):
                margins[loop] = {m: float(x) for m, x in zip(MARGIN_NAMES, got, strict=True)}
        out[index] = SampleResult(vals, reqs, stable=stable, margins=margins, error=fields[k], index=index)
    return out
