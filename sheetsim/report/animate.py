"""A run as an animation: the body outline, the wheels at their suspension travel, the
ramp and the ground, seen from behind, the side or above (or all three), with time, roll
and pitch stamped on each frame and the frames past ``model_valid`` marked.

Frames (docs/report.md): an animation of D simulated seconds at ``fps`` frames per second,
``slowmo`` times slower than real time, has ceil(D x fps x slowmo) + 1 frames: frame k
shows the row nearest to t0 + min(k / (fps x slowmo), D), so the first frame is the start
and the last the end instant itself; each frame lasts 1/fps s.  D runs to first ground
contact (the last row where the paper's model applies) with the sliding phase off, to rest
(or t_end) with it on, to t_end when there is no contact, or to t_end with ``to_end``.

GIF through Pillow (frame delays are whole hundredths of a second, so 1000/fps ms is
rounded to 10 ms: 25 fps is exact), MP4 through the optional imageio-ffmpeg.
"""
from __future__ import annotations

import io
import math

import numpy as np

from ..errors import SheetsimError
from ..outputs import atomic_write, check_output
from .geometry import VIEWS, Body, frame_geometry, ramp_shapes
from ..engine import summarize

FPS, SLOWMO, DPI = 25.0, 4.0, 80
ALL_VIEWS = VIEWS + ("all",)
SUFFIXES = (".gif", ".mp4")
_SIZE = {"rear": (5.0, 4.4), "side": (9.0, 3.6), "top": (9.0, 3.6), "all": (12.0, 6.4)}
BEYOND_STAMP = "beyond the paper's model (model_valid = 0)"
_BODY, _EDGE, _WHEEL, _RAMP = "#BDD7EE", "#1F4E78", "#262626", "#C9C9C9"


def frame_times(duration: float, fps: float, slowmo: float) -> np.ndarray:
    """Simulated time of each frame from the start: ceil(D x fps x slowmo) + 1 frames."""
    n = int(math.ceil(duration * fps * slowmo - 1e-9)) + 1
    return np.minimum(np.arange(n) / (fps * slowmo), duration)


def end_row(frame, params, summary, to_end: bool = False) -> int:
    """The last row animated (see the module docstring)."""
    last = len(frame) - 1
    if to_end:
        return last
    key = "rest_time_s" if params["slide_on"] > 0 else "ground_contact_time_s"
    t_stop = summary.get(key)
    if t_stop is None:
        return last
    return min(int(round(t_stop / params["dt"])), last)


class Animation:
    """The frames of one run in one view ("rear", "side", "top" or "all").  ``geometry(k)``
    is what frame k draws (per view, see geometry.frame_geometry); ``draw(k)`` draws it and
    returns it; ``rgb(k)`` the rendered pixels."""

    def __init__(self, frame, params, view: str = "rear", fps: float = FPS, slowmo: float = SLOWMO,
                 to_end: bool = False, dpi: int = DPI, summary=None, title: str | None = None):
        if view not in ALL_VIEWS:
            raise SheetsimError(f"--view {view!r}: expected one of {', '.join(ALL_VIEWS)}")
        for name, v in (("--fps", fps), ("--slowmo", slowmo)):
            if not (math.isfinite(v) and v > 0):
                raise SheetsimError(f"{name} {v:g}: expected a number greater than 0")
        dt = params["dt"]
        if fps * slowmo * dt > 1 + 1e-9:
            raise SheetsimError(f"--fps {fps:g} x --slowmo {slowmo:g} asks for {fps * slowmo:g} frames per simulated "
                                f"second; the run has {1 / dt:g} rows per second (dt = {dt:g} s): lower one of them")
        self.frame, self.params, self.view, self.fps, self.slowmo, self.dpi = frame, params, view, fps, slowmo, dpi
        self.summary = summary or summarize(frame)
        last = end_row(frame, params, self.summary, to_end)
        t0 = float(frame["t"].iloc[0])
        self.duration = float(frame["t"].iloc[last]) - t0
        self.times = frame_times(self.duration, fps, slowmo)
        self.rows = np.minimum(np.rint(self.times / dt).astype(int), last)
        self.views = VIEWS if view == "all" else (view,)
        self.body = Body.of(params)
        self.shapes = {v: ramp_shapes(params, v) for v in self.views}
        self.title = title if title is not None else (
            f"{params.vehicle or 'custom'} on {params.ramp or 'custom'} at {params['speed_kmh']:g} km/h"
            + ("" if slowmo == 1 else f", {slowmo:g}x slower than real time"))
        self._decimals = max(3, int(math.ceil(-math.log10(dt) - 1e-9)))
        self._fig = None

    @property
    def n_frames(self) -> int:
        return len(self.rows)

    @property
    def frame_ms(self) -> float:
        return 1000.0 / self.fps

    def geometry(self, k: int) -> dict:
        return {v: frame_geometry(self.frame, int(self.rows[k]), self.params, self.body, v) for v in self.views}

    # -- drawing ----------------------------------------------------------------------
    def _setup(self):
        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # no pyplot: no backend to choose
        from matplotlib.figure import Figure

        geoms = [self.geometry(k) for k in range(self.n_frames)]
        # the yaw in the stamp only where the car can turn (the paper's stamp stays)
        self._yaw = "yaw" in self.frame and bool(np.any(self.frame["yaw"].to_numpy() != 0))
        with matplotlib.rc_context({"font.size": 8}):
            fig = Figure(figsize=_SIZE[self.view], dpi=self.dpi)
            FigureCanvasAgg(fig)
            if self.view == "all":
                grid = fig.add_gridspec(2, 2, width_ratios=[1, 1.9], left=0.06, right=0.98, bottom=0.08, top=0.85,
                                        wspace=0.15, hspace=0.3)
                axes = {"rear": fig.add_subplot(grid[:, 0]), "side": fig.add_subplot(grid[0, 1]),
                        "top": fig.add_subplot(grid[1, 1])}
            else:
                axes = {self.view: fig.add_axes([0.12, 0.12, 0.84, 0.70])}
            self._artists = {v: _artists(axes[v], v, self.shapes[v], [g[v] for g in geoms]) for v in self.views}
            fig.text(0.5, 0.975, self.title, ha="center", va="top", fontsize=9)
            self._stamp = fig.text(0.5, 0.925, "", ha="center", va="top", fontsize=10, family="monospace")
        # blitting: everything that moves is drawn per frame over one drawing of the rest
        self._moving = [(self._artists[v]["ax"], m) for v in self.views for m in _moving(self._artists[v])]
        for _, m in self._moving:
            m.set_animated(True)
        self._stamp.set_animated(True)
        fig.canvas.draw()
        self._background = fig.canvas.copy_from_bbox(fig.bbox)
        self._fig, self._geoms = fig, geoms

    def draw(self, k: int) -> dict:
        if self._fig is None:
            self._setup()
        geom = self._geoms[k]
        for v in self.views:
            _update(self._artists[v], geom[v])
        g = geom[self.views[0]]
        self._stamp.set_text(f"t = {g['t']:.{self._decimals}f} s   roll {g['roll_deg']:7.1f} deg   "
                             f"pitch {g['pitch_deg']:6.1f} deg" + (f"   yaw {g['yaw_deg']:6.1f} deg" if self._yaw else ""))
        return geom

    def drawn(self, view: str | None = None) -> dict:
        """What the last ``draw`` put on the canvas, read back from the artists themselves:
        body (the hull polygon), rear (the rear outline), wheels, struts, whether the frame
        is marked beyond the model, and the stamp."""
        a = self._artists[view or self.views[0]]
        return {"body": a["body"].get_xy()[:-1], "rear": np.column_stack(a["rear"].get_data()),
                "wheels": {c: p.get_xy()[:-1] for c, p in a["wheels"].items()},
                "struts": {c: np.column_stack(line.get_data()) for c, line in a["struts"].items()},
                "beyond": a["beyond"].get_visible(), "stamp": self._stamp.get_text()}

    def rgb(self, k: int) -> np.ndarray:
        """Frame k's pixels (height x width x 3): the still background, then what moves."""
        self.draw(k)
        canvas = self._fig.canvas
        canvas.restore_region(self._background)
        for ax, m in self._moving:
            ax.draw_artist(m)
        self._fig.draw_artist(self._stamp)
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    def frames(self):
        for k in range(self.n_frames):
            yield self.rgb(k)

    # -- writing ----------------------------------------------------------------------
    def gif_bytes(self, colors: int = 96) -> bytes:
        from PIL import Image

        images = [Image.fromarray(a).quantize(colors=colors, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
                  for a in self.frames()]
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], loop=0,
                       duration=int(round(self.frame_ms)), disposal=1, optimize=False)
        return buf.getvalue()

    def write(self, path, force: bool = False):
        path = check_output(path, force, SUFFIXES)
        if path.suffix.lower() == ".gif":
            data = self.gif_bytes()
            atomic_write(path, lambda tmp: open(tmp, "wb").write(data))
        else:
            write_frames = _ffmpeg()
            atomic_write(path, lambda tmp: _mp4(self, tmp, write_frames))
        return path


def _ffmpeg():
    try:
        from imageio_ffmpeg import write_frames
    except ImportError:
        raise SheetsimError("writing .mp4 needs imageio-ffmpeg: pip install sheetsim[mp4] "
                            "(or write a .gif, which needs nothing more)") from None
    return write_frames


def _mp4(anim: Animation, tmp: str, write_frames):
    first = _even(anim.rgb(0))
    h, w = first.shape[:2]
    writer = write_frames(tmp, (w, h), fps=anim.fps, codec="libx264", pix_fmt_in="rgb24", pix_fmt_out="yuv420p",
                          macro_block_size=1, ffmpeg_log_level="error",
                          output_params=["-f", "mp4", "-fflags", "+bitexact", "-flags:v", "+bitexact",
                                         "-map_metadata", "-1"])
    writer.send(None)
    writer.send(np.ascontiguousarray(first).tobytes())
    for k in range(1, anim.n_frames):
        writer.send(np.ascontiguousarray(_even(anim.rgb(k))).tobytes())
    writer.close()


def _even(a: np.ndarray) -> np.ndarray:
    """libx264's yuv420p needs even width and height: repeat the last row/column."""
    h, w = a.shape[:2]
    return np.pad(a, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")


def _artists(ax, view, shapes, geoms, key: bool = True):
    from matplotlib.patches import Polygon, Rectangle

    ax.add_patch(Polygon(shapes["ramp"], closed=True, fc=_RAMP, ec="0.45", lw=0.8, zorder=1))
    if shapes["ground"]:
        ax.axhline(0, color="0.25", lw=1.0, zorder=1)
    a = {"ax": ax, "body": ax.add_patch(Polygon(geoms[0]["body"], closed=True, fc=_BODY, ec=_EDGE, lw=1.0,
                                                alpha=0.9, zorder=3))}
    a["rear"], = ax.plot(*geoms[0]["rear"].T, color=_EDGE, lw=1.4, zorder=4)
    a["points"], = ax.plot(*geoms[0]["points"].T, ls="none", marker="o", ms=2.5, color=_EDGE, zorder=4)
    # seen from behind, the front wheels are behind the body and the rear ones in front of it
    far = {c: view == "rear" and c[0] == "f" for c in geoms[0]["wheels"]}
    a["wheels"] = {c: ax.add_patch(Polygon(w, closed=True, fc="#8C8C8C" if far[c] else _WHEEL, ec="k", lw=0.6,
                                           zorder=2 if far[c] else 5))
                   for c, w in geoms[0]["wheels"].items()}
    a["struts"] = {c: ax.plot(*s.T, color="#C55A11", lw=1.6, zorder=2.5 if far[c] else 6)[0]
                   for c, s in geoms[0]["struts"].items()}
    # the top view: the c.g.'s path so far, the drift (and the body turned by the yaw)
    a["path"], = ax.plot(*geoms[0]["path"].T, color="#2F5597", lw=1.0, ls="--", visible=view == "top", zorder=4.5)
    a["beyond"] = ax.text(0.5, 0.04, BEYOND_STAMP, transform=ax.transAxes, ha="center", color="#C00000",
                          fontsize=8, visible=False, zorder=7)
    a["tint"] = ax.add_patch(Rectangle((0, 0), 1, 1, transform=ax.transAxes, fc="#E8B4B4", ec="none", alpha=0.35,
                                       visible=False, zorder=0.5))
    _limits(ax, view, shapes, geoms)
    if key:
        # under every moving part (frames are blitted over a still background holding the key)
        ax.legend(handles=_key_handles(view), loc="upper left", fontsize=6, framealpha=0.8).set_zorder(0.6)
    return a


def _key_handles(view) -> list:
    """What the colours are: the orange lines are the suspension struts (wheel to body)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Patch(fc=_BODY, ec=_EDGE, label="body"), Patch(fc=_WHEEL, ec="k", label="wheel"),
               Line2D([], [], color="#C55A11", lw=1.6, label="suspension strut (wheel to body)"),
               Patch(fc=_RAMP, ec="0.45", label="ramp")]
    if view == "top":
        handles.append(Line2D([], [], color="#2F5597", lw=1.0, ls="--", label="c.g. path (drift)"))
    if view == "rear":
        handles.insert(2, Patch(fc="#8C8C8C", ec="k", label="front wheel (behind)"))
    return handles


def _update(a, g):
    a["body"].set_xy(g["body"])
    a["rear"].set_data(*g["rear"].T)
    a["points"].set_data(*g["points"].T)
    a["path"].set_data(*g["path"].T)
    for c, w in g["wheels"].items():
        a["wheels"][c].set_xy(w)
        a["struts"][c].set_data(*g["struts"][c].T)
    a["beyond"].set_visible(not g["valid"])
    a["tint"].set_visible(not g["valid"])


def _moving(a) -> list:
    """A view's artists that change from frame to frame, in drawing order."""
    out = [a["tint"], a["body"], a["rear"], a["points"], a["path"], *a["wheels"].values(), *a["struts"].values(),
           a["beyond"]]
    return sorted(out, key=lambda m: m.get_zorder())


def _limits(ax, view, shapes, geoms):
    """One camera for the whole animation: everything any frame draws, and the ramp, at
    equal scales (the shorter range widened to the axes' shape, so nothing is cut off)."""
    pts = [shapes["ramp"]] + [g["body"] for g in geoms] + [w for g in geoms for w in g["wheels"].values()]
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    if shapes["ground"]:
        lo[1] = min(lo[1], 0.0)
    pad = 0.04 * max(hi - lo) + 0.15
    lo, hi = lo - pad, hi + pad
    fig_w, fig_h = ax.figure.get_size_inches()
    box = ax.get_position()
    shape = (box.height * fig_h) / (box.width * fig_w)          # height / width of the axes
    span = hi - lo
    if span[1] / span[0] < shape:
        grow = (span[0] * shape - span[1]) / 2
        lo[1], hi[1] = lo[1] - grow, hi[1] + grow
    else:
        grow = (span[1] / shape - span[0]) / 2
        lo[0], hi[0] = lo[0] - grow, hi[0] + grow
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="box")
    labels = {"rear": ("Y, + left (m): from behind", "Z (m)"), "side": ("X (m): from the right", "Z (m)"),
              "top": ("X (m): from above", "Y, + left (m)")}[view]
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.grid(alpha=0.25)
    if view == "rear":
        ax.invert_xaxis()


def filmstrip(frame, params, summary, panels: int = 6, dpi: int = 70):
    """The rear view at ``panels`` evenly spaced instants up to the animation's end, side by
    side (a matplotlib Figure): the report's printable stand-in for the animated GIF.  One
    key for all the frames, in its own strip below them: a key in each frame was wider than
    the frame and covered the car once it rolled."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    anim = Animation(frame, params, "rear", fps=1, slowmo=1, summary=summary)
    last = end_row(frame, params, summary)
    rows = np.unique(np.rint(np.linspace(0, last, panels)).astype(int))
    body, shapes = anim.body, anim.shapes["rear"]
    geoms = [{"rear": frame_geometry(frame, int(i), params, body, "rear")} for i in rows]
    fig = Figure(figsize=(2.0 * len(rows), 2.9), dpi=dpi, constrained_layout=True)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, len(rows), height_ratios=[1, 0.16])
    axes = [fig.add_subplot(grid[0, k]) for k in range(len(rows))]
    for k, (ax, g) in enumerate(zip(axes, geoms)):
        arts = _artists(ax, "rear", shapes, [x["rear"] for x in geoms], key=False)
        _update(arts, g["rear"])
        ax.set_title(f"t = {g['rear']['t']:.3f} s, roll {g['rear']['roll_deg']:.0f} deg", fontsize=7)
        ax.set_xlabel("")
        ax.tick_params(labelsize=6)
        if k:
            ax.set_ylabel("")
            ax.tick_params(labelleft=False)
    key = fig.add_subplot(grid[1, :])
    key.axis("off")
    key.legend(handles=_key_handles("rear"), loc="center", ncol=5, fontsize=7, frameon=False)
    return fig
