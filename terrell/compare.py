"""The measured image error of the rasterizer: every tessellation mode against the ray tracer.

:func:`compare` renders a scene with the rasterizer (one sample per pixel, with the ID pass)
and with the independent ray tracer :func:`terrell.reference.trace`, both sampled at the
pixel centres, and measures per tessellation mode:

* ``mismatched_pixels_pct`` — the percentage of pixels whose **object** ID differs. Triangle
  IDs are not compared: inside one object they legitimately differ wherever a pixel centre
  lies within rounding of an edge between two of its triangles.
* ``max_edge_error_px``, ``mean_edge_error_px`` — how far edges and silhouettes are
  displaced. Every mismatched pixel centre p, where the rasterizer shows object a (or the
  background, a = −1) but the truth shows another, is a point that the rasterizer puts on
  the wrong side of an edge; its error is the distance from p to the nearest point that
  truly shows a. It is found on the reference traced ``supersample`` (5) times finer (an
  exact Euclidean distance transform, NumPy only), then, for errors above 0.25 px, by
  tracing a local 51 × 51 grid of rays around p, repeatedly (:func:`refine_misplacement`),
  so that features thinner than a fine sample (far grid lines) are found too. Correct pixels
  have error 0; the max is over all pixels, the mean over the mismatched ones (0 when there
  are none). This covers both directions (the rasterizer drawing where nothing is, and
  missing what is there). Each value is an upper bound on the true distance, within
  1/supersample px (0.2 px: the smallest non-zero value) for errors up to 0.25 px and within
  3 % for larger ones. It is also a lower bound on how far the drawn edge is from the true
  one at that pixel. "Every edge within one pixel" means a max below 1.
* ``edgel_max_px``, ``edgel_mean_px`` — the pixel-grid measure, kept for comparison: edgels
  (midpoints between 4-neighbouring pixel centres of different object IDs, labelled by the
  ID pair) of each image matched to the nearest same-label edgel of the other (symmetric
  Hausdorff-style max and mean). It reads a sub-pixel displacement as 0 or 1 px (√2 at a
  diagonal step) and is confused by features thinner than a pixel, which flicker between
  pixel centres (a 0.1-px error there can read as several pixels).
* ``colour_error_rel`` — the mean over pixels where both images show the same object (and
  the reference colour is defined and not black, |rgb| > 1e-30) of
  |rgb_raster − rgb_reference| / |rgb_reference| (linear sRGB, Euclidean norms).
* ``delta_e`` — the mean CIE76 ΔE*ab over the same pixels, of the **displayed** colours
  on a fixed display, so that the numbers stay comparable: both images tone mapped with
  Reinhard's curve (:func:`terrell.image.tone_map` with ``curve="reinhard"``) at the
  scene's exposure (0 EV for ``"auto"``, :func:`metric_exposure`), then linear sRGB → XYZ →
  CIELAB with the display white, D65 at Y = 1 (linear sRGB (1, 1, 1)). ΔE ≈ 1 is a
  just-noticeable difference.
* ``triangles``, ``primitives`` — mesh triangles and triangles rasterized after
  tessellation.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .image import srgb_encode, to_uint8, tone_map
from .physics import spectra
from .physics.reflectance import xyz_to_lab
from .reference import ReferenceImage, trace

__all__ = [
    "compare",
    "metric_exposure",
    "compare_images",
    "misplacement",
    "refine_misplacement",
    "edge_errors",
    "edgels",
    "distance_to_features",
    "delta_e76",
    "write_difference_image",
    "run_compare_cli",
    "format_table",
    "RECORD_KEYS",
]

#: Keys of every record :func:`compare` returns, in table order.
RECORD_KEYS = (
    "mode",
    "triangles",
    "primitives",
    "max_edge_error_px",
    "mean_edge_error_px",
    "mismatched_pixels_pct",
    "colour_error_rel",
    "delta_e",
)
#: Default supersampling of the reference used to locate true edges (odd: the fine grid then
#: has a sample at every pixel centre).
SUPERSAMPLE = 5
#: Edge errors above this (px) are re-examined by local tracing (:func:`refine_misplacement`),
#: at most this many pixels per image.
REFINE_ABOVE_PX = 0.25
REFINE_BUDGET = 4096

#: Reference colours at or below this norm (linear sRGB) are black for the relative error.
_BLACK = 1e-30


# --------------------------------------------------------------------------------------------
# distance transform and edgels
# --------------------------------------------------------------------------------------------


def _column_distance(mask: np.ndarray) -> np.ndarray:
    """Distance along each column to the nearest True cell (inf where a column has none)."""
    h, w = mask.shape
    out = np.full((h, w), np.inf)
    run = np.full(w, np.inf)
    for i in range(h):
        run = np.where(mask[i], 0.0, run + 1.0)
        out[i] = run
    run = np.full(w, np.inf)
    for i in range(h - 1, -1, -1):
        run = np.where(mask[i], 0.0, run + 1.0)
        out[i] = np.minimum(out[i], run)
    return out


def distance_to_features(mask: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Exact Euclidean distance from grid cells to the nearest True cell of ``mask``.

    Two passes: the distance g to the nearest feature in the same column (two sweeps), then
    D(r, c)² = min over c' of (c − c')² + g(r, c')², evaluated only at the queried cells.

    Parameters
    ----------
    mask : (h, w) bool
        Feature cells.
    rows, cols : (k,) int
        Query cells.

    Returns
    -------
    (k,) float
        Distances in cells (``inf`` if ``mask`` has no True cell).
    """
    mask = np.asarray(mask, dtype=bool)
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    out = np.full(len(rows), np.inf)
    if len(rows) == 0 or not mask.any():
        return out
    g2 = _column_distance(mask) ** 2
    w = mask.shape[1]
    xs = np.arange(w, dtype=np.float64)
    step = max(1, 2_000_000 // w)
    for a in range(0, len(rows), step):
        r, c = rows[a : a + step], cols[a : a + step]
        d2 = (c[:, None] - xs[None, :]) ** 2 + g2[r]
        out[a : a + step] = np.sqrt(d2.min(axis=1))
    return out


def edgels(object_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Boundary elements between 4-neighbouring pixels of different object IDs.

    Parameters
    ----------
    object_ids : (h, w) int
        -1 for the background.

    Returns
    -------
    rows, cols : (k,) int
        Positions on the doubled grid ``(2h + 1, 2w + 1)``, whose cell (2i + 1, 2j + 1) is
        the centre of pixel (i, j): an edgel between pixels (i, j) and (i, j + 1) is at
        (2i + 1, 2j + 2), one between (i, j) and (i + 1, j) at (2i + 2, 2j + 1).
    lo, hi : (k,) int
        The two object IDs, ``lo < hi``.
    """
    ids = np.asarray(object_ids)
    a, b = ids[:, :-1], ids[:, 1:]
    ih, jh = np.nonzero(a != b)
    a2, b2 = ids[:-1, :], ids[1:, :]
    iv, jv = np.nonzero(a2 != b2)
    rows = np.concatenate([2 * ih + 1, 2 * iv + 2])
    cols = np.concatenate([2 * jh + 2, 2 * jv + 1])
    p = np.concatenate([a[ih, jh], a2[iv, jv]])
    q = np.concatenate([b[ih, jh], b2[iv, jv]])
    return rows, cols, np.minimum(p, q), np.maximum(p, q)


def _directed(
    src: tuple[np.ndarray, ...], dst: tuple[np.ndarray, ...], shape: tuple[int, int]
) -> np.ndarray:
    """Distance (pixels) from each edgel of ``src`` to the nearest same-label one of ``dst``."""
    rows, cols, lo, hi = src
    out = np.empty(len(rows))
    if len(rows) == 0:
        return out
    grid = (2 * shape[0] + 1, 2 * shape[1] + 1)
    any_mask = np.zeros(grid, dtype=bool)
    any_mask[dst[0], dst[1]] = True
    diagonal = math.hypot(*shape)
    labels = np.unique(np.stack([lo, hi], axis=1), axis=0)
    for a, b in labels:
        sel = (lo == a) & (hi == b)
        other = (dst[2] == a) & (dst[3] == b)
        if other.any():
            mask = np.zeros(grid, dtype=bool)
            mask[dst[0][other], dst[1][other]] = True
        else:
            mask = any_mask
        dist = distance_to_features(mask, rows[sel], cols[sel]) / 2.0
        out[sel] = np.where(np.isfinite(dist), dist, diagonal)
    return out


def edge_errors(raster_ids: np.ndarray, reference_ids: np.ndarray) -> tuple[float, float]:
    """Symmetric edge displacement between two object-ID images (module docstring).

    Parameters
    ----------
    raster_ids, reference_ids : (h, w) int

    Returns
    -------
    max_px, mean_px : float
        0 when neither image has a boundary.
    """
    shape = np.asarray(raster_ids).shape
    er, ef = edgels(raster_ids), edgels(reference_ids)
    dist = np.concatenate([_directed(er, ef, shape), _directed(ef, er, shape)])
    if dist.size == 0:
        return 0.0, 0.0
    return float(dist.max()), float(dist.mean())


def misplacement(
    raster_ids: np.ndarray, reference_ids: np.ndarray, fine_ids: np.ndarray, supersample: int
) -> np.ndarray:
    """Edge error at every pixel: distance to the nearest point that truly shows its object.

    Parameters
    ----------
    raster_ids, reference_ids : (h, w) int
        Object IDs of the rasterizer and of the reference at the pixel centres.
    fine_ids : (h·k, w·k) int
        Reference object IDs traced ``k = supersample`` times finer (k odd, so that fine
        sample (k i + k // 2, k j + k // 2) is the centre of pixel (i, j)).
    supersample : int

    Returns
    -------
    (h, w) float
        0 where the IDs agree; elsewhere the distance in pixels from the pixel centre to the
        nearest fine sample whose reference ID is the rasterizer's (the image diagonal if
        there is none).
    """
    k = int(supersample)
    if k < 1 or k % 2 == 0:
        raise ValueError(f"supersample must be a positive odd integer, got {supersample}")
    rid = np.asarray(raster_ids)
    fid = np.asarray(reference_ids)
    fine = np.asarray(fine_ids)
    if fine.shape != (rid.shape[0] * k, rid.shape[1] * k):
        raise ValueError(f"fine IDs {fine.shape} do not match {rid.shape} × {k}")
    out = np.zeros(rid.shape)
    bad = rid != fid
    diagonal = math.hypot(*rid.shape)
    for a in np.unique(rid[bad]):
        ii, jj = np.nonzero(bad & (rid == a))
        dist = distance_to_features(fine == a, k * ii + k // 2, k * jj + k // 2) / k
        out[ii, jj] = np.where(np.isfinite(dist), dist, diagonal)
    return out


def refine_misplacement(
    scene: Any,
    camera: Any,
    raster_ids: np.ndarray,
    error: np.ndarray,
    threshold: float = REFINE_ABOVE_PX,
    budget: int = REFINE_BUDGET,
    samples: int = 25,
    rounds: int = 4,
) -> np.ndarray:
    """Tighten the largest edge errors by tracing around their pixels.

    :func:`misplacement` finds the nearest *sample* of the true region; a feature thinner than
    the fine spacing (a far grid line) can lie between samples, which overstates the error.
    Here pixels with an error above ``threshold`` are re-examined, largest first, on local
    squares of (2·samples + 1)² rays (``_local_distance``): the error becomes the
    distance to the nearest of those rays that truly shows the rasterizer's object, refined
    (at most ``rounds`` times) while that shrinks it by more than 10 %. It stops when the
    largest error not yet re-examined is no larger than the largest re-examined one (the max
    is then final) or after ``budget`` pixels. Every value stays an upper bound on the true
    distance; a re-examined one is within about error·√2/(2·samples) of it.

    Parameters
    ----------
    scene : Scene
    camera : FrameCamera
        The frame's camera (``reference.camera``).
    raster_ids : (h, w) int
    error : (h, w) float
        From :func:`misplacement`.
    threshold : float
        Pixels at or below it are kept as they are.
    budget : int
        Most pixels re-examined.
    samples, rounds : int

    Returns
    -------
    (h, w) float
    """
    out = np.array(error, dtype=np.float64)
    flat = out.ravel()
    order = np.argsort(-flat, kind="stable")
    order = order[flat[order] > threshold][:budget]
    ids = np.asarray(raster_ids).ravel()
    done_max = -np.inf
    step = 64
    for a in range(0, order.size, step):
        if flat[order[a]] <= done_max:
            break  # nothing left can exceed the re-examined maximum
        batch = order[a : a + step]
        flat[batch] = _local_distance(
            scene, camera, batch, flat[batch], ids[batch], out.shape[1], samples, rounds
        )
        done_max = max(done_max, float(flat[batch].max()))
    return out


def _local_distance(
    scene: Any,
    camera: Any,
    pixels: np.ndarray,
    radius: np.ndarray,
    want: np.ndarray,
    width: int,
    samples: int,
    rounds: int,
) -> np.ndarray:
    """Distances (px) from pixel centres to the nearest traced point showing object ``want``.

    Square windows of (2·samples + 1)² rays around each centre: first of half-widths
    ``radius`` (the current upper bound), 2, 1/2 and 1/8 px (those below it), so that a thin
    feature close to the centre is found even when the first window's spacing steps over
    it; then, while that shrinks the distance by more than 10 %, of half-width the distance
    found.
    """
    from .reference import pixel_directions, trace_rays, world_rays

    ii, jj = np.divmod(pixels, width)
    best = radius.astype(np.float64).copy()
    grid = np.linspace(-1.0, 1.0, 2 * samples + 1)
    gx, gy = (g.ravel() for g in np.meshgrid(grid, grid))
    local = np.hypot(gx, gy)

    def search(sel: np.ndarray, half: np.ndarray) -> np.ndarray:
        r = half[:, None]
        xs = jj[sel][:, None] + 0.5 + r * gx[None, :]
        ys = ii[sel][:, None] + 0.5 + r * gy[None, :]
        dirs = pixel_directions(camera, xs.ravel(), ys.ravel())
        hit = trace_rays(scene, camera, world_rays(camera, dirs), shade=False).object_ids
        shows = hit.reshape(sel.size, -1) == want[sel][:, None]
        return np.where(shows, r * local[None, :], np.inf).min(axis=1)

    everyone = np.arange(len(pixels))
    for scale in (None, 2.0, 0.5, 0.125):
        sel = everyone if scale is None else everyone[best > scale]
        if sel.size:
            half = best[sel] if scale is None else np.full(sel.size, scale)
            best[sel] = np.minimum(best[sel], search(sel, half))
    active = everyone
    for _ in range(rounds):
        if active.size == 0:
            break
        dist = search(active, best[active])
        better = dist < 0.9 * best[active]
        best[active] = np.minimum(best[active], dist)
        active = active[better]
    return best


# --------------------------------------------------------------------------------------------
# colour
# --------------------------------------------------------------------------------------------

_D65_WHITE_XYZ = spectra.linear_srgb_to_xyz(np.ones(3))


def _lab(display_rgb: np.ndarray) -> np.ndarray:
    """CIELAB ``(..., 3)`` of display-referred linear sRGB, white D65 at Y = 1."""
    return xyz_to_lab(spectra.linear_srgb_to_xyz(display_rgb), _D65_WHITE_XYZ)


def metric_exposure(scene: Any) -> float:
    """The exposure (EV) ΔE is measured at: the scene's ``image.exposure``, 0 for ``"auto"``
    (a fixed display, independent of each image's auto exposure)."""
    exposure = scene.image.exposure
    return 0.0 if isinstance(exposure, str) else float(exposure)


def delta_e76(rgb_a: np.ndarray, rgb_b: np.ndarray, exposure_ev: float = 0.0) -> np.ndarray:
    """CIE76 ΔE*ab ``(h, w)`` between two scene-referred images as displayed.

    Both ``(h, w, 3)`` linear sRGB images are tone mapped (:func:`terrell.image.tone_map`,
    Reinhard's curve: the metric's fixed display) and compared in CIELAB with the display
    white (D65, Y = 1).

    Parameters
    ----------
    rgb_a, rgb_b : (h, w, 3) float
        Linear scene-referred sRGB.
    exposure_ev : float
        The exposure both are tone mapped with, in EV stops.

    Returns
    -------
    (h, w) float64
        ΔE*ab per pixel; about 1 is a just-noticeable difference.
    """
    la = _lab(tone_map(np.asarray(rgb_a, dtype=np.float64), exposure_ev, curve="reinhard"))
    lb = _lab(tone_map(np.asarray(rgb_b, dtype=np.float64), exposure_ev, curve="reinhard"))
    return np.linalg.norm(la - lb, axis=-1)


def compare_images(
    raster: Any,
    reference: ReferenceImage,
    fine_ids: np.ndarray,
    supersample: int = SUPERSAMPLE,
    exposure_ev: float = 0.0,
    scene: Any = None,
) -> dict[str, float]:
    """The error measures of one rasterized frame against the reference.

    Parameters
    ----------
    raster : RenderResult
        With ``object_ids`` (rendered with ``ids=True``).
    reference : ReferenceImage
        Of the same scene, time and size.
    fine_ids : (h·k, w·k) int
        Reference object IDs traced ``supersample`` times finer (:func:`misplacement`).
    supersample : int
    exposure_ev : float
        Exposure for ΔE (the scene's ``image.exposure``).
    scene : Scene, optional
        The scene, to tighten large edge errors by local tracing
        (:func:`refine_misplacement`); without it they stay fine-grid upper bounds.

    Returns
    -------
    dict
        ``max_edge_error_px``, ``mean_edge_error_px``, ``mismatched_pixels_pct``,
        ``colour_error_rel``, ``delta_e`` (NaN where no pixel qualifies), ``edgel_max_px``,
        ``edgel_mean_px`` and ``compared_pixels`` (how many pixels the colour measures
        averaged).
    """
    rid = np.asarray(raster.object_ids)
    fid = np.asarray(reference.object_ids)
    if rid.shape != fid.shape:
        raise ValueError(f"image sizes differ: {rid.shape} vs {fid.shape}")
    err = misplacement(rid, fid, fine_ids, supersample)
    if scene is not None:
        err = refine_misplacement(scene, reference.camera, rid, err)
    bad = rid != fid
    edgel_max, edgel_mean = edge_errors(rid, fid)
    got = np.asarray(raster.image, dtype=np.float64)
    want = np.asarray(reference.image, dtype=np.float64)
    norm_ref = np.linalg.norm(want, axis=-1)
    same = (rid == fid) & (fid >= 0) & reference.colour_defined
    rel_sel = same & (norm_ref > _BLACK)
    rel = np.linalg.norm(got - want, axis=-1)[rel_sel] / norm_ref[rel_sel]
    de = delta_e76(got, want, exposure_ev)[same]
    return {
        "max_edge_error_px": float(err.max()),
        "mean_edge_error_px": float(err[bad].mean()) if bad.any() else 0.0,
        "mismatched_pixels_pct": 100.0 * float(np.mean(bad)),
        "colour_error_rel": float(rel.mean()) if rel.size else float("nan"),
        "delta_e": float(de.mean()) if de.size else float("nan"),
        "edgel_max_px": edgel_max,
        "edgel_mean_px": edgel_mean,
        "compared_pixels": int(same.sum()),
    }


# --------------------------------------------------------------------------------------------
# compare
# --------------------------------------------------------------------------------------------


def compare(
    scene: Any,
    modes: Sequence[str] = ("off", "outline", "adaptive"),
    size: tuple[int, int] | None = None,
    renderer: Any = None,
    time: float | None = None,
    reference: ReferenceImage | None = None,
    keep: bool = False,
    supersample: int = SUPERSAMPLE,
) -> list[dict[str, Any]]:
    """Render a scene with each tessellation mode and measure it against the ray tracer.

    The rasterizer draws at one sample per pixel without the wireframe overlay.

    Parameters
    ----------
    scene : Scene
    modes : sequence of {"off", "outline", "adaptive"}
    size : (int, int), optional
        (width, height); default the scene's.
    renderer : Renderer, optional
        A rasterizer to reuse (default: a new one, released afterwards).
    time : float, optional
        World time t̂ (default ``scene.camera.time``).
    reference : ReferenceImage, optional
        A reference already traced for this scene, time and size.
    keep : bool
        Also return the images: each record then has ``"raster"`` (the RenderResult) and
        ``"reference"`` (the ReferenceImage).
    supersample : int
        Odd factor of the ID-only reference that locates the true edges (default 5).

    Returns
    -------
    list of dict
        One record per mode with the keys of :data:`RECORD_KEYS` (see the module
        docstring) plus ``edgel_max_px``, ``edgel_mean_px`` and ``compared_pixels``.
    """
    own = renderer is None
    if own:
        from .rasterizer import Renderer

        renderer = Renderer()
    try:
        ref = reference if reference is not None else trace(scene, time=time, size=size)
        w, h = ref.camera.width, ref.camera.height
        k = int(supersample)
        fine = trace(scene, time=time, size=(w * k, h * k), shade=False).object_ids
        out = []
        for mode in modes:
            res = renderer.render(
                scene, time=time, size=size, tessellation=mode, wireframe=False, samples=1, ids=True
            )
            rec: dict[str, Any] = {
                "mode": mode,
                "triangles": int(res.triangles),
                "primitives": int(res.primitives),
            }
            rec.update(compare_images(res, ref, fine, k, metric_exposure(scene), scene))
            if keep:
                rec["raster"], rec["reference"] = res, ref
            out.append(rec)
        return out
    finally:
        if own:
            renderer.release()


def write_difference_image(
    path: str | Path,
    raster: Any,
    reference: ReferenceImage,
    colour_scale: float = 0.05,
    exposure_ev: float = 0.0,
) -> None:
    """Write a PNG that shows where and how a rasterized frame differs from the reference.

    * pixels where both show the same object: the reference's tone-mapped luminance as a
      grey dimmed to a third, plus green in proportion to the relative colour error (full
      green at ``colour_scale``);
    * the rasterizer covers a pixel the reference leaves empty: red;
    * the reference covers a pixel the rasterizer leaves empty: blue;
    * both cover it with different objects: yellow.

    Parameters
    ----------
    path : str or Path
        Output file (PNG, or any format Pillow writes from the extension).
    raster : RenderResult
        With ``object_ids``.
    reference : ReferenceImage
    colour_scale : float
        Relative colour error shown as full green.
    exposure_ev : float
        Exposure for the dimmed reference.
    """
    from PIL import Image

    rid = np.asarray(raster.object_ids)
    fid = np.asarray(reference.object_ids)
    got = np.asarray(raster.image, dtype=np.float64)
    want = np.asarray(reference.image, dtype=np.float64)
    grey = tone_map(want, exposure_ev) @ np.array([0.2126, 0.7152, 0.0722]) / 3.0
    out = np.repeat(grey[..., None], 3, axis=-1)
    norm_ref = np.linalg.norm(want, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.linalg.norm(got - want, axis=-1) / norm_ref
    rel = np.where(norm_ref > _BLACK, rel, 0.0)
    same = (rid == fid) & (fid >= 0) & reference.colour_defined
    green = np.maximum(out[..., 1], np.clip(rel / colour_scale, 0.0, 1.0))
    out[..., 1] = np.where(same, green, out[..., 1])
    out[(rid >= 0) & (fid < 0)] = (1.0, 0.05, 0.05)
    out[(rid < 0) & (fid >= 0)] = (0.1, 0.3, 1.0)
    out[(rid >= 0) & (fid >= 0) & (rid != fid)] = (1.0, 0.85, 0.0)
    Image.fromarray(to_uint8(srgb_encode(out))).save(str(path))


# --------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------


def _fmt(value: Any, digits: int = 3) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.{digits}g}"
    return str(value)


def format_table(records: Sequence[dict[str, Any]]) -> str:
    """A plain-text table of :func:`compare` records (one row per mode).

    Parameters
    ----------
    records : sequence of dict
        As returned by :func:`compare`.

    Returns
    -------
    str
        Aligned columns: mode, triangles, drawn, max and mean edge px, mismatch %, colour
        rel, ΔE.
    """
    heads = (
        "mode",
        "triangles",
        "drawn",
        "max edge px",
        "mean edge px",
        "mismatch %",
        "colour rel",
        "ΔE",
    )
    rows = [
        [
            r["mode"],
            str(r["triangles"]),
            str(r["primitives"]),
            _fmt(r["max_edge_error_px"]),
            _fmt(r["mean_edge_error_px"]),
            _fmt(r["mismatched_pixels_pct"]),
            _fmt(r["colour_error_rel"]),
            _fmt(r["delta_e"]),
        ]
        for r in records
    ]
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(heads)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(heads, widths, strict=True))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in rows]
    return "\n".join(lines)


def _json_value(value: Any) -> Any:
    """NaN and infinities are not JSON: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _diff_paths(diff_path: Path, modes: Sequence[str]) -> list[Path]:
    if len(modes) == 1:
        return [diff_path]
    return [diff_path.with_name(f"{diff_path.stem}-{m}{diff_path.suffix}") for m in modes]


def run_compare_cli(
    scene_path: str | Path,
    size: tuple[int, int] | None = None,
    modes: Sequence[str] = ("off", "outline", "adaptive"),
    as_json: bool = False,
    diff_path: str | Path | None = None,
) -> int:
    """``terrell compare SCENE.toml [--size WxH] [--json] [-o diff.png]``.

    Prints the table of :func:`compare` (or, with ``as_json``, the records as a JSON list)
    to standard output. With ``diff_path``, writes :func:`write_difference_image` there; with
    several modes one file per mode, ``-<mode>`` added before the extension.

    Parameters
    ----------
    scene_path : str or Path
    size : (int, int), optional
        (width, height).
    modes : sequence of str
    as_json : bool
    diff_path : str or Path, optional

    Returns
    -------
    int
        0.

    Raises
    ------
    SceneError
        For a scene file that cannot be read or is invalid (the CLI reports it, exit 2).
    ValueError
        For an unknown tessellation mode.
    """
    from .scene import load_scene

    scene = load_scene(scene_path)
    known = ("off", "outline", "adaptive")
    for m in modes:
        if m not in known:
            raise ValueError(
                f"unknown tessellation mode {m!r} (expected one of: {', '.join(known)})"
            )
    records = compare(scene, modes=modes, size=size, keep=diff_path is not None)
    if diff_path is not None:
        for rec, path in zip(records, _diff_paths(Path(diff_path), modes), strict=True):
            write_difference_image(
                path, rec["raster"], rec["reference"], exposure_ev=metric_exposure(scene)
            )
    plain = [{k: v for k, v in r.items() if k not in ("raster", "reference")} for r in records]
    if as_json:
        text = json.dumps([{k: _json_value(v) for k, v in r.items()} for r in plain], indent=2)
    else:
        text = format_table(plain)
    sys.stdout.write(text + "\n")
    return 0
