"""Distributions over many trials: median and 5–95 % per group, and group Welch spectra.

A campaign of hundreds of dives is summarised per (experiment, controller) by the
median and the 5 % and 95 % quantiles of each metric (linear interpolation between
order statistics, ``numpy.percentile``; fewer than 3 trials give only the median), and
by the average of the trials' Welch spectra (:func:`analysis.welch.average`: the degrees
of freedom add up, so a group's spectrum has error bars narrower by √N).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from analysis.metrics import finite, group_stats
from analysis.welch import WelchSpectrum, average

QUANTILES = (5.0, 50.0, 95.0)


@dataclass(frozen=True)
class Distribution:
    """Median and 5–95 % band of one metric over ``n`` finite values."""

    median: float
    p5: float
    p95: float
    n: int


def distribution(values: Iterable[float | None]) -> Distribution:
    """Median, 5 % and 95 % over the finite values (band NaN below 3 values)."""
    v = finite(values)
    if v.size == 0:
        return Distribution(math.nan, math.nan, math.nan, 0)
    if v.size < 3:
        return Distribution(float(np.median(v)), math.nan, math.nan, int(v.size))
    lo, med, hi = np.percentile(v, QUANTILES)
    return Distribution(float(med), float(lo), float(hi), int(v.size))


def group_distributions(rows: Sequence[Mapping[str, object]], keys: Sequence[str],
                        by: Sequence[str]) -> dict[str, dict[str, Distribution]]:
    """``{group: {key: Distribution}}``, groups named by joining the ``by`` fields with '/'."""
    return group_stats(rows, keys, by, distribution)  # type: ignore[return-value]


def group_welch(items: Iterable[tuple[str, Mapping[str, WelchSpectrum]]]
                ) -> dict[str, dict[str, WelchSpectrum]]:
    """``{group: {signal: averaged spectrum}}`` from (group, {signal: spectrum}) pairs."""
    acc: dict[str, dict[str, list[WelchSpectrum]]] = {}
    for group, spectra in items:
        for name, s in spectra.items():
            acc.setdefault(group, {}).setdefault(name, []).append(s)
    return {g: {name: average(ss) for name, ss in sig.items()} for g, sig in sorted(acc.items())}
