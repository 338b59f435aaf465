"""Peaks of a sampled curve: local maxima, their prominence and width.

The definitions are those of topographic prominence as ``scipy.signal.find_peaks``
applies them (tested equal on random and plateaued curves), written here in numpy
so that a calibration does not import ``scipy.signal`` (about 0.3 s of its start-up):

* a peak is a sample (or the middle of a flat run) higher than its neighbours; the
  first and last samples are never peaks;
* its prominence is its height above the higher of the two lowest points reached
  on the way, left and right, to the nearest higher sample (or to the end);
* its width [samples] is that of the peak at half its prominence below the top,
  between the crossings linearly interpolated, inside the prominence bases.
"""

from __future__ import annotations

import numpy as np

__all__ = ["local_maxima", "prominences", "widths", "find_peaks"]


def local_maxima(x: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of ``x``; a flat top's middle sample (the left one
    of the two middle samples for an even run)."""
    x = np.asarray(x, dtype=float)
    if x.size < 3:
        return np.zeros(0, dtype=np.intp)
    d = np.diff(x)
    nz = np.flatnonzero(d)  # the steps that are not flat
    if nz.size < 2:
        return np.zeros(0, dtype=np.intp)
    up = d[nz[:-1]] > 0  # a rise …
    down = d[nz[1:]] < 0  # … followed, after a flat run or none, by a fall
    k = np.flatnonzero(up & down)
    left = nz[k] + 1  # first sample of the top
    right = nz[k + 1]  # last sample of the top
    return ((left + right) // 2).astype(np.intp)


def prominences(x: np.ndarray, peaks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(prominence, left base, right base) of each peak of ``x`` (no window length)."""
    x = np.asarray(x, dtype=float)
    prom = np.empty(peaks.size)
    lb = np.empty(peaks.size, dtype=np.intp)
    rb = np.empty(peaks.size, dtype=np.intp)
    for j, p in enumerate(peaks):
        top = x[p]
        higher = np.flatnonzero(x[:p] > top)
        i0 = higher[-1] + 1 if higher.size else 0
        seg = x[i0 : p + 1]
        li = i0 + int(seg.size - 1 - np.argmin(seg[::-1]))  # the lowest, nearest the peak
        higher = np.flatnonzero(x[p + 1 :] > top)
        i1 = p + 1 + higher[0] if higher.size else x.size
        seg = x[p:i1]
        ri = p + int(np.argmin(seg))
        lb[j], rb[j] = li, ri
        prom[j] = top - max(x[li], x[ri])
    return prom, lb, rb


def widths(x, peaks, prom, lb, rb, rel_height: float = 0.5) -> np.ndarray:
    """Width [samples] of each peak at ``rel_height`` × its prominence below the top,
    between linearly interpolated crossings searched inside the bases."""
    x = np.asarray(x, dtype=float)
    out = np.empty(peaks.size)
    for j, p in enumerate(peaks):
        h = x[p] - prom[j] * rel_height
        i = p
        while lb[j] < i and h < x[i]:
            i -= 1
        left = float(i)
        if x[i] < h:
            left += (h - x[i]) / (x[i + 1] - x[i])
        i = p
        while i < rb[j] and h < x[i]:
            i += 1
        right = float(i)
        if x[i] < h:
            right -= (h - x[i]) / (x[i - 1] - x[i])
        out[j] = right - left
    return out


def find_peaks(x, height: float | None = None, prominence: float | None = None, width=None):
    """Peaks of ``x`` with at least ``height``, ``prominence`` and ``width`` [samples]
    (each optional, a lower bound): (indices, properties) with the properties
    ``prominences``, ``left_bases``, ``right_bases`` and ``widths`` where computed.

    The filters apply in that order, as in ``scipy.signal.find_peaks``."""
    x = np.asarray(x, dtype=float)
    peaks = local_maxima(x)
    props: dict[str, np.ndarray] = {}
    if height is not None:
        peaks = peaks[x[peaks] >= height]
    if prominence is not None or width is not None:
        prom, lb, rb = prominences(x, peaks)
        if prominence is not None:
            keep = prom >= prominence
            peaks, prom, lb, rb = peaks[keep], prom[keep], lb[keep], rb[keep]
        props.update(prominences=prom, left_bases=lb, right_bases=rb)
        if width is not None:
            wd = widths(x, peaks, prom, lb, rb)
            keep = wd >= width
            peaks = peaks[keep]
            props = {k: v[keep] for k, v in props.items()}
            props["widths"] = wd[keep]
    return peaks, props
