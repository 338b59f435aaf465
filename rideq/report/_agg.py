"""Figure and Agg canvas subclasses of rideq's figures (:func:`rideq.report.figures._figure`).

Imported only when a figure is made (matplotlib is imported here).  They save repeated
layout work and nothing else: the pixels are those of a plain
:class:`~matplotlib.figure.Figure` on a plain Agg canvas (tested byte for byte), and
being module-level classes the figures stay picklable.

* ``tight_layout`` measures each Axes once: with a ``rect`` matplotlib runs its
  layout twice (the whole figure, then the rect it derives), measuring the tight
  box of every Axes in each pass although nothing moves in between; the second
  pass reuses the first pass's boxes, so the subplot parameters are the same.
* ``savefig(bbox_inches="tight")`` without the dry-run draw: matplotlib draws the
  whole figure once without rendering, measures its tight box and draws it again,
  cropped.  A rideq figure has no layout engine by then (``tight_layout`` made its
  layout when it was built) and :meth:`~matplotlib.figure.Figure.get_tightbbox`
  updates every position it measures itself (titles, axis labels, tick labels),
  so the box is measured directly at the saving dpi and handed to ``savefig`` as
  an explicit box: the same file, one full draw less.  Any other call (a layout
  engine, another format, backend or padding) goes through unchanged.
* one text-metrics cache and one mathtext parser for every renderer: matplotlib
  keeps both per renderer, and a figure gets a new Agg renderer whenever its pixel
  size or dpi changes (layout at the figure dpi, the tight box at the saving dpi,
  the cropped final draw), each measuring every tick label and parsing every
  ``10^k`` anew.  The extents are a pure function of (text, font properties, math
  flag, dpi, hinting and antialiasing settings), the key of the shared cache.
"""

from __future__ import annotations

import matplotlib as mpl
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import PlaceHolderLayoutEngine

__all__ = ["RideqCanvas", "RideqFigure"]

_METRICS: dict = {}  # text extents, shared by the renderers of every figure
_PARSER: list = []  # the one mathtext parser of every renderer (made with the first)


class RideqFigure(Figure):
    """A Figure whose ``tight_layout`` measures each Axes once per call."""

    def tight_layout(self, *, pad=1.08, h_pad=None, w_pad=None, rect=None):
        boxes: dict = {}
        for ax in self.axes:

            def once(renderer=None, *args, _ax=ax, **kwargs):
                if args or renderer is None or kwargs != {"for_layout_only": True}:
                    return type(_ax).get_tightbbox(_ax, renderer, *args, **kwargs)
                key = (id(_ax), id(renderer))
                if key not in boxes:
                    boxes[key] = type(_ax).get_tightbbox(_ax, renderer, **kwargs)
                return boxes[key]

            ax.get_tightbbox = once  # this call only: removed below
        try:
            super().tight_layout(pad=pad, h_pad=h_pad, w_pad=w_pad, rect=rect)
        finally:
            for ax in self.axes:
                ax.__dict__.pop("get_tightbbox", None)


class _Renderer(RendererAgg):
    """RendererAgg with the text extents looked up in the shared cache."""

    def get_text_width_height_descent(self, s, prop, ismath):
        rc = mpl.rcParams
        key = (s, prop.copy(), ismath, self.dpi, rc["text.hinting"],
               rc["text.hinting_factor"], rc["text.antialiased"])  # fmt: skip
        hit = _METRICS.get(key)
        if hit is None:
            if len(_METRICS) >= 8192:
                _METRICS.clear()
            hit = _METRICS[key] = super().get_text_width_height_descent(s, prop, ismath)
        return hit


class RideqCanvas(FigureCanvasAgg):
    """The Agg canvas with shared text caches and a tight ``savefig`` in one draw."""

    def get_renderer(self):
        w, h = self.get_width_height(physical=True)
        key = w, h, self.figure.dpi
        if self._lastKey != key:  # as FigureCanvasAgg, with the shared caches
            self.renderer = _Renderer(w, h, self.figure.dpi)
            if not _PARSER:
                _PARSER.append(self.renderer.mathtext_parser)
            self.renderer.mathtext_parser = _PARSER[0]  # one parse cache for all renderers
            self._lastKey = key
        return self.renderer

    def print_figure(self, filename, dpi=None, *args, **kwargs):
        fig = self.figure
        engine = fig.get_layout_engine()  # after tight_layout: a placeholder, no layout
        if (
            args
            or kwargs.get("bbox_inches", mpl.rcParams["savefig.bbox"]) != "tight"
            or not (engine is None or isinstance(engine, PlaceHolderLayoutEngine))
            or kwargs.get("backend") is not None
            or kwargs.get("format", "png") not in ("png", None)
            or kwargs.get("pad_inches") not in (None, "layout")
        ):
            return super().print_figure(filename, dpi, *args, **kwargs)
        save_dpi = mpl.rcParams["savefig.dpi"] if dpi is None else dpi
        if save_dpi == "figure":
            save_dpi = getattr(fig, "_original_dpi", fig.dpi)
        old = fig.dpi
        fig.dpi = save_dpi
        try:
            box = fig.get_tightbbox(
                self.get_renderer(), bbox_extra_artists=kwargs.get("bbox_extra_artists")
            )
        finally:
            fig.dpi = old
        pad = mpl.rcParams["savefig.pad_inches"]
        kwargs["bbox_inches"] = box.padded(pad, pad)
        fig.set_layout_engine(None)  # no engine: savefig skips its layout (dry) draw
        try:
            if fig.get_layout_engine() is not None:  # rcParams chose one: the plain path
                kwargs["bbox_inches"] = "tight"
                fig.set_layout_engine(engine)
            return super().print_figure(filename, dpi, **kwargs)
        finally:
            fig.set_layout_engine(engine)
