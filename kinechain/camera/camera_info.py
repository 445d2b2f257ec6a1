"""ROS ``CameraInfo`` and OpenCV calibration I/O: camera_info YAML files (the
camera_calibration_parsers format), their parsed dicts, ``sensor_msgs/CameraInfo`` messages
(REP-104 binning and ROI), and OpenCV's ``K`` and ``D``, as the keyword arguments of
:class:`~kinechain.camera.cameras.CameraIntrinsics` (this module does not import it)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from kinechain.camera.calibration import (
    MAX_IMAGE_SIZE_PX,
    camera_matrix,
    check_projection,
    check_rotation,
    known_model,
    numbers,
)
from kinechain.camera.lens_models import DISTORTION_MODELS
from kinechain.checks import shown
from kinechain.errors import MissingDependencyError, SensorError, optional_import

__all__ = ["camera_info_fields", "opencv_fields", "camera_info_dict", "MAX_CAMERA_INFO_BYTES"]

_YAML_KEYS = {
    "K": "camera_matrix",
    "D": "distortion_coefficients",
    "R": "rectification_matrix",
    "P": "projection_matrix",
}
_YAML_SHAPES = {"K": (3, 3), "R": (3, 3), "P": (3, 4)}
#: Largest rows or cols of a calibration YAML matrix read (D has at most 14 coefficients).
_MAX_MATRIX_SIDE = 64
#: Largest camera_info YAML file read [bytes]. A real one, comments included, is under
#: 10 kB (examples/wrist_camera.yaml: 0.9 kB); parsing is linear in the text, so this bounds
#: the work (YAML aliases, whose expansion is not, are refused).
MAX_CAMERA_INFO_BYTES = 64 * 1024


def _loader(yaml: Any, src: Path) -> type:
    """PyYAML's SafeLoader refusing aliases (``*name``, ``<<: *name``): a few lines of them
    stand for billions of values ("billion laughs"), and no camera_info uses them."""

    class NoAliasLoader(yaml.SafeLoader):  # type: ignore[misc, name-defined]
        def compose_node(self, parent: Any, index: Any) -> Any:
            if self.check_event(yaml.AliasEvent):
                event = self.peek_event()
                raise SensorError(
                    f"camera_info file {src} uses the YAML alias *{event.anchor} (line "
                    f"{event.start_mark.line + 1}): aliases are refused, since a few of them "
                    "can stand for billions of values; write the values out"
                )
            return super().compose_node(parent, index)

    return NoAliasLoader


def _read_text(p: Path) -> str:
    """The file's text, at most MAX_CAMERA_INFO_BYTES (checked before and while reading)."""
    try:
        with p.open("rb") as f:
            size = os.fstat(f.fileno()).st_size
            data = f.read(MAX_CAMERA_INFO_BYTES + 1) if size <= MAX_CAMERA_INFO_BYTES else b""
    except OSError as exc:
        raise SensorError(f"camera_info file {p} cannot be read: {exc.strerror or exc}") from None
    if size > MAX_CAMERA_INFO_BYTES or len(data) > MAX_CAMERA_INFO_BYTES:
        raise SensorError(
            f"camera_info file {p} is {max(size, len(data))} bytes, more than the "
            f"MAX_CAMERA_INFO_BYTES = {MAX_CAMERA_INFO_BYTES} bytes read (a camera_info file "
            "is under 10 kB): is it the right file?"
        )
    return data.decode("utf-8", errors="replace")


def _read_yaml(path: str | os.PathLike) -> dict[str, Any]:
    try:
        yaml = optional_import("yaml", f"reading camera_info file {path}")
    except MissingDependencyError as exc:
        raise MissingDependencyError(f"{exc}; or pass the parsed dict") from None
    p = Path(path)
    try:
        is_file = p.is_file()
    except (OSError, ValueError):  # a name too long for the file system, ...
        is_file = False
    if not is_file:
        raise SensorError(f"camera_info file {p} does not exist or is not a file")
    text = _read_text(p)
    if text.lstrip().startswith("%YAML:1.0"):
        raise SensorError(
            f"camera_info file {p} is an OpenCV FileStorage file, not ROS camera_info YAML; "
            "read it with cv2.FileStorage and use CameraIntrinsics.from_opencv(K, D, ...)"
        )
    try:
        data = yaml.load(text, Loader=_loader(yaml, p))  # a SafeLoader without aliases
    except SensorError:
        raise  # an alias, refused
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SensorError(f"camera_info file {p} is not valid YAML{where}: {problem}") from None
    except (ValueError, TypeError, OverflowError, RecursionError) as exc:
        # PyYAML's constructors raise these for a bad !!float, date, ... or deep nesting
        problem = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise SensorError(f"camera_info file {p} is not valid YAML: {problem}") from None
    if not isinstance(data, dict):
        raise SensorError(f"camera_info file {p} must hold a mapping, got {type(data).__name__}")
    return data


def camera_info_fields(info: Any) -> dict[str, Any]:
    """Keyword arguments of :class:`CameraIntrinsics` for a camera_info in any form."""
    if isinstance(info, (str, os.PathLike)):
        data, src = _read_yaml(info), f"camera_info file {info}"
    elif isinstance(info, Mapping):
        data, src = dict(info), "camera_info"
    else:
        names = ("width", "height", "distortion_model", "d", "k", "r", "p", "D", "K", "R", "P")
        names += ("binning_x", "binning_y", "roi")
        data = {n: getattr(info, n) for n in names if hasattr(info, n)}
        src = f"camera_info {type(info).__name__}"
    if "camera_matrix" in data:
        f = _from_calibration_yaml(data, src)
    elif "k" in data or "K" in data:
        f = _from_message(data, src)
    else:
        raise SensorError(
            f"{src} has neither camera_matrix (calibration YAML) nor k (sensor_msgs/CameraInfo); "
            f"keys: {sorted(map(str, data))}"
        )
    return _apply_binning_roi(f, src)


def _field(data: Mapping[str, Any], key: str, src: str) -> Any:
    if key not in data:
        raise SensorError(f'{src}: missing field "{key}"')
    return data[key]


def _model(data: Mapping[str, Any]) -> Any:
    """The distortion model named by ``data`` (checked later); absent or "": plumb_bob."""
    m = data.get("distortion_model")
    return "plumb_bob" if m is None or (isinstance(m, str) and not m) else m


def _from_calibration_yaml(data: Mapping[str, Any], src: str) -> dict[str, Any]:
    f: dict[str, Any] = {
        "width": _field(data, "image_width", src),
        "height": _field(data, "image_height", src),
        "model": _model(data),
        "binning": (1, 1),
        "roi": None,
    }
    for m, key in _YAML_KEYS.items():
        if m in ("R", "P") and key not in data:
            f[m] = None
            continue
        entry = _field(data, key, src)
        if not isinstance(entry, Mapping) or not {"rows", "cols", "data"} <= set(entry):
            raise SensorError(f'{src}: field "{key}" must be a mapping of rows, cols and data')
        rows, cols = (_dim(entry[k], f'{src}: field "{key}.{k}"') for k in ("rows", "cols"))
        vals = numbers(entry["data"], f'{src}: field "{key}.data"')
        want = _YAML_SHAPES.get(m, (1, len(vals)))
        if m == "D" and rows == len(vals) and cols == 1:
            want = (len(vals), 1)
        if (rows, cols) != want or vals.size != rows * cols:
            raise SensorError(
                f'{src}: field "{key}" is {rows}x{cols} with {vals.size} numbers; '
                f"expected {want[0]}x{want[1]} with {want[0] * want[1]}"
            )
        f[m] = vals
    f["names"] = dict(_YAML_KEYS)
    return f


def _from_message(data: Mapping[str, Any], src: str) -> dict[str, Any]:
    def get(name: str) -> Any:
        for key in (name, name.upper()):
            if key in data:
                return data[key]
        return None

    f: dict[str, Any] = {
        "width": _field(data, "width", src),
        "height": _field(data, "height", src),
        "model": _model(data),
        "names": {m: m.lower() for m in "KDRP"},
    }
    for m in "KDRP":
        v = get(m.lower())
        f[m] = None if v is None else numbers(v, f'{src}: field "{m.lower()}"')
    if f["K"] is None:
        raise SensorError(f'{src}: missing field "k"')
    f["binning"] = tuple(
        _count(data.get(b, 0), f'{src}: field "{b}"') for b in ("binning_x", "binning_y")
    )
    roi = data.get("roi")
    if roi is not None and not isinstance(roi, Mapping) and not hasattr(roi, "x_offset"):
        raise SensorError(
            f'{src}: field "roi" = {shown(roi)} must be a mapping (or a RegionOfInterest) of '
            "x_offset, y_offset, width, height"
        )
    if roi is not None:
        keys = ("x_offset", "y_offset", "width", "height")
        get_roi = roi.get if isinstance(roi, Mapping) else lambda k, d=0: getattr(roi, k, d)
        f["roi"] = tuple(_count(get_roi(k, 0), f'{src}: field "roi.{k}"') for k in keys)
    else:
        f["roi"] = None
    return f


def _dim(v: Any, where: str) -> int:
    """A matrix's rows or cols: a small non-negative int (checked against the data later)."""
    if (
        isinstance(v, (bool, np.bool_))
        or not isinstance(v, (int, np.integer))
        or not 0 <= v <= _MAX_MATRIX_SIDE
    ):
        raise SensorError(f"{where} = {shown(v)} must be an integer (the matrix's rows or cols)")
    return int(v)


def _count(v: Any, where: str) -> int:
    """A size, offset or binning factor [px]: an int from 0 to MAX_IMAGE_SIZE_PX."""
    bad = isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer))
    if bad or not 0 <= v <= MAX_IMAGE_SIZE_PX:
        raise SensorError(
            f"{where} = {shown(v)} must be a non-negative integer of at most "
            f"MAX_IMAGE_SIZE_PX = {MAX_IMAGE_SIZE_PX} [px]"
        )
    return int(v)


def _apply_binning_roi(f: dict[str, Any], src: str) -> dict[str, Any]:
    names = f["names"]
    K = camera_matrix(f["K"], f'{src}: field "{names["K"]}"')
    d = f["D"] if f["D"] is not None else np.zeros(0)
    model = f["model"]
    known_model(model, f'{src}: field "distortion_model"')
    if d.size not in (0, len(DISTORTION_MODELS[model])):
        n = len(DISTORTION_MODELS[model])
        raise SensorError(
            f'{src}: field "{names["D"]}" has {d.size} coefficients; {model} takes {n} '
            f"({', '.join(DISTORTION_MODELS[model])})"
        )
    width = _count(f["width"], f"{src}: image width")
    height = _count(f["height"], f"{src}: image height")
    R = None if f["R"] is None or not f["R"].any() else f["R"]
    P = None if f["P"] is None or not f["P"].any() else f["P"]
    for m, a, n in (("R", R, 9), ("P", P, 12)):
        if a is not None and a.size != n:
            raise SensorError(f'{src}: field "{names[m]}" must hold {n} numbers, got {a.size}')
    if R is not None:
        check_rotation(R, f'{src}: field "{names["R"]}"')
    if P is not None:
        check_projection(P, K, d, R, f'{src}: field "{names["P"]}"')
    bx, by = (max(b, 1) for b in f.get("binning", (1, 1)))
    x0, y0, w, h = f.get("roi") or (0, 0, 0, 0)
    if (x0, y0, w, h) == (0, 0, 0, 0):
        w, h = width, height
    if w == 0 or h == 0 or x0 + w > width or y0 + h > height:
        raise SensorError(
            f"{src}: roi (x_offset {x0}, y_offset {y0}, width {w}, height {h}) does not fit "
            f"the calibrated {width}x{height} image (REP-104: the ROI is in full-resolution pixels)"
        )
    if w // bx == 0 or h // by == 0:
        raise SensorError(f"{src}: binning {bx}x{by} leaves no pixel of the {w}x{h} region")
    K = K.copy()
    K[0, 2] -= x0
    K[1, 2] -= y0
    K[0] /= bx
    K[1] /= by
    if P is not None:
        P = P.reshape(3, 4).copy()
        P[0, 2] -= x0
        P[1, 2] -= y0
        P[0] /= bx
        P[1] /= by
    return {
        "fx": float(K[0, 0]),
        "fy": float(K[1, 1]),
        "cx": float(K[0, 2]),
        "cy": float(K[1, 2]),
        "width": w // bx,
        "height": h // by,
        "distortion_model": model,
        "distortion": tuple(d.tolist()),
        "skew": float(K[0, 1]),
        "rectification": None if R is None else tuple(R.tolist()),
        "projection": None if P is None else tuple(P.ravel().tolist()),
    }


def opencv_fields(K: Any, D: Any, width: int, height: int, model: str) -> dict[str, Any]:
    """Keyword arguments of ``CameraIntrinsics`` for OpenCV's ``K`` (3, 3) and ``D``; see
    :meth:`~kinechain.camera.cameras.CameraIntrinsics.from_opencv`."""
    src = "from_opencv"
    known_model(model, f"{src}: model")
    Km = camera_matrix(numbers(K, f"{src}: K"), f"{src}: K")
    d = numbers(D, f"{src}: D")
    if model == "plumb_bob" and d.size == 4:
        d = np.append(d, 0.0)
    names = DISTORTION_MODELS[model]
    if d.size not in (0, len(names)):
        other = [m for m, c in DISTORTION_MODELS.items() if len(c) == d.size and m != model]
        hint = f" (for {d.size}, model={other[0]!r})" if other else ""
        raise SensorError(
            f"{src}: D has {d.size} coefficients; model {model!r} takes {len(names)} "
            f"({', '.join(names)}){hint}"
        )
    return {
        "fx": float(Km[0, 0]),
        "fy": float(Km[1, 1]),
        "cx": float(Km[0, 2]),
        "cy": float(Km[1, 2]),
        "width": width,
        "height": height,
        "distortion_model": model,
        "distortion": tuple(d.tolist()),
        "skew": float(Km[0, 1]),
    }


def camera_info_dict(cam: Any, camera_name: str = "camera") -> dict[str, Any]:
    """``cam`` (a ``CameraIntrinsics``) as the dict of a ROS calibration YAML file; see
    :meth:`~kinechain.camera.cameras.CameraIntrinsics.to_camera_info`."""

    def mat(a: np.ndarray) -> dict[str, Any]:
        a = np.atleast_2d(a)
        return {"rows": a.shape[0], "cols": a.shape[1], "data": [float(v) for v in a.flat]}

    if not isinstance(camera_name, str):
        raise SensorError(
            f"to_camera_info: camera_name = {shown(camera_name)} must be a str (the "
            "camera_name field of the YAML file)"
        )

    return {
        "image_width": cam.width,
        "image_height": cam.height,
        "camera_name": camera_name,
        "camera_matrix": mat(cam.K),
        "distortion_model": cam.distortion_model,
        "distortion_coefficients": mat(cam.D),
        "rectification_matrix": mat(cam.R),
        "projection_matrix": mat(cam.P),
    }
