"""Bad input to the camera model is a KinechainError naming the input and the fix: never a
raw numpy/Python exception (ValueError, TypeError, OverflowError), never a silent number
(a complex number's real part, a parsed string, True as 1.0), never a hang."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from kinechain.camera import undistort
from kinechain.camera.calibration import MAX_IMAGE_SIZE_PX, MAX_INTRINSIC_PX
from kinechain.camera.camera_results import rays_to_points
from kinechain.camera.cameras import CameraIntrinsics
from kinechain.camera.lens_brown_conrady import BrownConrady
from kinechain.camera.lens_equidistant import Equidistant
from kinechain.camera.pixels import MAX_BORDER_POINTS
from kinechain.camera.undistort import undistort_rows
from kinechain.cli import main
from kinechain.errors import SensorError, ShapeError

BIG = 10**400  # an int beyond float64
K = np.array([[600.0, 0.0, 320.0], [0.0, 600.0, 240.0], [0.0, 0.0, 1.0]])
PLUMB = (-0.28, 0.07, 8e-4, -5e-4, -0.005)


def says(error: type[Exception], fragment: str, f, *args, **kwargs) -> None:
    """``f(*args, **kwargs)`` raises ``error`` whose message holds ``fragment`` verbatim
    (the fragments docs/errors.md quotes)."""
    with pytest.raises(error) as info:
        f(*args, **kwargs)
    assert fragment in str(info.value), str(info.value)


def pinhole(**over) -> CameraIntrinsics:
    kw = {"fx": 600, "fy": 600, "cx": 320, "cy": 240, "width": 640, "height": 480}
    kw.update(over)
    return CameraIntrinsics(**kw)


def lens_camera() -> CameraIntrinsics:
    return CameraIntrinsics(600.0, 630.0, 331.7, 252.3, 640, 480, "plumb_bob", PLUMB)


# ------------------------------------------------------------------ intrinsics
@pytest.mark.parametrize("field", ["fx", "fy", "cx", "cy", "skew"])
@pytest.mark.parametrize(
    "value",
    [600 + 5j, np.complex128(600 + 5j), True, np.bool_(True), "600", None, [600.0], object()],
    ids=["complex", "np.complex128", "True", "np.True_", "str", "None", "list", "object"],
)
def test_intrinsics_must_be_real_numbers(field, value):
    with pytest.raises(
        SensorError, match=rf"camera intrinsics: {field} = .* must be one real number, not "
    ):
        pinhole(**{field: value})
    fragment = "camera intrinsics: fx = (600+5j) must be one real number, not a complex number"
    says(SensorError, fragment, pinhole, fx=600 + 5j)


@pytest.mark.parametrize("field", ["fx", "fy", "cx", "cy", "skew"])
def test_intrinsics_beyond_float64_or_the_bound_are_refused(field):
    with pytest.raises(
        SensorError,
        match=rf"camera intrinsics: {field} = 1000.* must be one real number, not an int beyond",
    ):
        pinhole(**{field: BIG})
    with pytest.raises(SensorError, match=rf"{field} = 1e\+300 .*MAX_INTRINSIC_PX = 1e\+12"):
        pinhole(**{field: 1e300})
    assert getattr(pinhole(**{field: MAX_INTRINSIC_PX}), field) == MAX_INTRINSIC_PX


def test_focal_lengths_below_the_bound_are_refused():
    fragment = "camera intrinsics: fx = 1e-300 must be from MIN_FOCAL_PX = 1e-06 to "
    says(SensorError, fragment + "MAX_INTRINSIC_PX = 1e+12 [px] in magnitude", pinhole, fx=1e-300)
    assert pinhole(fx=1, fy=1, cx=0, cy=0).fx == 1.0  # a normalised camera


@pytest.mark.parametrize("field", ["width", "height"])
@pytest.mark.parametrize(
    "value", [BIG, 1e308, MAX_IMAGE_SIZE_PX + 1], ids=["10**400", "1e308", "bound+1"]
)
def test_image_size_is_bounded(field, value):
    with pytest.raises(SensorError, match=rf"image {field} = .* MAX_IMAGE_SIZE_PX = 1000000"):
        pinhole(**{field: value})
    fragment = "camera intrinsics: image width = 1e+308 is beyond MAX_IMAGE_SIZE_PX = 1000000 [px]"
    says(SensorError, fragment, pinhole, width=1e308)


@pytest.mark.parametrize(
    "value",
    [True, "640", None, 640.5, 0, -1, 640 + 0j],
    ids=["True", "str", "None", "640.5", "0", "-1", "complex"],
)
def test_image_size_must_be_a_positive_integer(value):
    with pytest.raises(SensorError, match="must be positive integers"):
        pinhole(width=value)
    assert pinhole(width=np.int64(640), height=480.0).width == 640


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (np.array([0.1 + 1j, 0, 0, 0, 0]), "which holds a complex number"),
        (("0.1", 0, 0, 0, 0), "which holds a string; give real ints or floats"),
        ((True, 0, 0, 0, 0), "which holds True/False"),
        (np.zeros(5, bool), "which holds True/False"),
        ((BIG, 0, 0, 0, 0), "which holds an int beyond float64"),
        (([0.1], 0, 0, 0, 0), "which holds nested lists of unequal length"),
        ((None, 0, 0, 0, 0), "which holds None"),
        ("abcde", "which holds a string"),
    ],
    ids=["complex", "str", "bool", "bool-array", "10**400", "ragged", "None-inside", "a-str"],
)
def test_distortion_must_be_real_numbers(value, match):
    with pytest.raises(
        SensorError, match=r"camera intrinsics: distortion must be a list of numbers"
    ):
        pinhole(distortion=value)
    with pytest.raises(SensorError, match=match):
        pinhole(distortion=value)
    fragment = (
        "camera intrinsics: distortion must be a list of numbers, got ('0.1', 0, 0, 0, 0), "
        "which holds a string; give real ints or floats (a string is never parsed as a number)"
    )
    says(SensorError, fragment, pinhole, distortion=("0.1", 0, 0, 0, 0))


def test_distortion_beyond_the_bound_is_refused():
    fragment = "camera intrinsics: distortion: distortion coefficients must be at most "
    fragment += "MAX_MAGNITUDE = 1e+100 in magnitude"
    says(SensorError, fragment, pinhole, distortion=(1e308, 0, 0, 0, 0))


@pytest.mark.parametrize("model", [["plumb_bob"], None, 3, np.array(["plumb_bob"])])
def test_distortion_model_must_be_a_name(model):
    with pytest.raises(SensorError, match="unknown distortion model"):
        pinhole(distortion_model=model)
    with pytest.raises(SensorError, match="unknown distortion model"):
        CameraIntrinsics.from_opencv(K, None, 640, 480, model=model)
    fragment = "camera intrinsics: distortion_model: unknown distortion model ['plumb_bob']"
    says(SensorError, fragment, pinhole, distortion_model=["plumb_bob"])


@pytest.mark.parametrize("field", ["rectification", "projection"])
def test_rectification_and_projection_must_be_real_numbers(field):
    n = 9 if field == "rectification" else 12
    eye = np.eye(3).ravel() if n == 9 else np.hstack([K, np.zeros((3, 1))]).ravel()
    for bad in (eye + 0j, tuple(str(v) for v in eye), tuple(bool(v) for v in eye)):
        with pytest.raises(SensorError, match=rf"camera intrinsics: {field} must be a list"):
            pinhole(**{field: bad})
    with pytest.raises(
        SensorError, match=rf"{field} must be a list of numbers.*which holds an int beyond float64"
    ):
        pinhole(**{field: (BIG,) + tuple(eye[1:])})
    fragment = "camera intrinsics: rectification must be a list of numbers, got ('1.0', "
    says(SensorError, fragment, pinhole, rectification=tuple(str(v) for v in np.eye(3).flat))


def test_projection_entries_are_bounded():
    P = np.hstack([K, [[1e300], [0], [0]]]).ravel()
    fragment = "camera intrinsics: projection: entries must be at most MAX_INTRINSIC_PX = "
    says(SensorError, fragment + "1e+12 in magnitude", pinhole, projection=P)


# ------------------------------------------------------------------ OpenCV
@pytest.mark.parametrize(
    ("Kbad", "match"),
    [
        (K + 1j, "which holds a complex number"),
        (K.astype(bool), "which holds True/False"),
        (K.astype(str), "which holds a string"),
        ([[True, 0, 320], [0, 600, 240], [0, 0, 1]], "which holds True/False"),
        ([[BIG, 0, 320], [0, 600, 240], [0, 0, 1]], "which holds an int beyond float64"),
        ([[600, 0], [0, 600, 240], [0, 0, 1]], "which holds nested lists of unequal length"),
    ],
    ids=["complex", "bool", "str", "bool-inside", "10**400", "ragged"],
)
def test_from_opencv_refuses_a_K_that_is_not_real_numbers(Kbad, match):
    with pytest.raises(SensorError, match=rf"from_opencv: K must be a list of numbers.*{match}"):
        CameraIntrinsics.from_opencv(Kbad, np.zeros(5), 640, 480)
    fragment = "from_opencv: K must be a list of numbers, got [[True, 0, 320], [0, 600, 240], "
    fragment += "[0, 0, 1]], which holds True/False"
    Kbool = [[True, 0, 320], [0, 600, 240], [0, 0, 1]]
    says(SensorError, fragment, CameraIntrinsics.from_opencv, Kbool, None, 640, 480)


@pytest.mark.parametrize(
    "Dbad",
    [np.array([0.1 + 1j, 0, 0, 0, 0]), ("0.1", 0, 0, 0, 0), (True, 0, 0, 0, 0), (BIG, 0, 0, 0, 0)],
    ids=["complex", "str", "bool", "10**400"],
)
def test_from_opencv_refuses_a_D_that_is_not_real_numbers(Dbad):
    with pytest.raises(SensorError, match="from_opencv: D must be a list of numbers"):
        CameraIntrinsics.from_opencv(K, Dbad, 640, 480)
    fragment = "from_opencv: D must be a list of numbers, got ('0.1', 0, 0, 0, 0), which holds a "
    says(
        SensorError,
        fragment + "string",
        CameraIntrinsics.from_opencv,
        K,
        ("0.1", 0, 0, 0, 0),
        640,
        480,
    )


def test_from_opencv_refuses_an_image_size_beyond_the_bound():
    with pytest.raises(SensorError, match=r"image width = 1000.* MAX_IMAGE_SIZE_PX"):
        CameraIntrinsics.from_opencv(K, None, BIG, 480)


# ------------------------------------------------------------------ camera_info
def _message(**over):
    msg = {
        "width": 640,
        "height": 480,
        "distortion_model": "plumb_bob",
        "d": [0.0] * 5,
        "k": [600.0, 0.0, 320.0, 0.0, 600.0, 240.0, 0.0, 0.0, 1.0],
    }
    msg.update(over)
    return msg


@pytest.mark.parametrize(
    ("over", "match"),
    [
        ({"k": ["600", 0, 320, 0, 600, 240, 0, 0, 1]}, r'field "k" must be a list of numbers'),
        ({"k": [BIG, 0, 320, 0, 600, 240, 0, 0, 1]}, r'field "k" must be a list of numbers'),
        ({"d": [True, 0, 0, 0, 0]}, r'field "d" must be a list of numbers.*True/False'),
        ({"width": BIG}, r"image width = 1000.* at most MAX_IMAGE_SIZE_PX = 1000000"),
        ({"height": True}, r"image height = True must be a non-negative integer"),
        ({"binning_x": BIG}, r'field "binning_x" = 1000.* at most MAX_IMAGE_SIZE_PX'),
        ({"roi": {"x_offset": BIG}}, r'field "roi.x_offset" = 1000.* at most MAX_IMAGE_SIZE_PX'),
        ({"roi": "all"}, r'field "roi" = .all. must be a mapping'),
        ({"distortion_model": ["plumb_bob"]}, r'field "distortion_model": unknown distortion'),
    ],
)
def test_camera_info_numbers_must_be_real_and_bounded(over, match):
    with pytest.raises(SensorError, match=match):
        CameraIntrinsics.from_camera_info(_message(**over))
    fragment = 'camera_info: field "k" must be a list of numbers, got '
    fragment += "['600', 0, 320, 0, 600, 240, 0, 0, 1], which holds a string"
    k = ["600", 0, 320, 0, 600, 240, 0, 0, 1]
    says(SensorError, fragment, CameraIntrinsics.from_camera_info, _message(k=k))
    fragment = 'camera_info: field "binning_x" = 1000000001 must be a non-negative integer of '
    fragment += "at most MAX_IMAGE_SIZE_PX = 1000000 [px]"
    says(SensorError, fragment, CameraIntrinsics.from_camera_info, _message(binning_x=10**9 + 1))
    fragment = "camera_info: field \"roi\" = 'all' must be a mapping (or a RegionOfInterest) of "
    says(SensorError, fragment, CameraIntrinsics.from_camera_info, _message(roi="all"))


YAML = """\
image_width: {width}
image_height: 480
camera_matrix:
  rows: 3
  cols: 3
  data: [{fx}, 0, 320, 0, 600, 240, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
"""


@pytest.mark.parametrize(
    ("width", "fx", "match"),
    [
        (640, "1" * 400, 'field "camera_matrix.data" must be a list of numbers, got .*1111'),
        ("1" * 400, 600, "image width = 1111.* at most MAX_IMAGE_SIZE_PX"),
        (640, '"600"', 'field "camera_matrix.data" must be a list of numbers, got .*.600.'),
    ],
    ids=["400-digit-K", "400-digit-width", "string-in-K"],
)
def test_camera_info_file_with_bad_numbers_is_one_error_line(tmp_path, capsys, width, fx, match):
    pytest.importorskip("yaml")
    path = tmp_path / "cam.yaml"
    path.write_text(YAML.format(width=width, fx=fx))
    with pytest.raises(SensorError, match=match):
        CameraIntrinsics.from_camera_info(path)
    argv = ["project", "ur5_camera", "--sensor", "wrist_camera", "--point", "0,0,1"]
    assert main([*argv, "--camera-info", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "error:" in err
    if width == 640 and fx != 600:
        assert 'field "camera_matrix.data" must be a list of numbers, got [' in err


@pytest.mark.parametrize(
    "text",
    ["a: 2001-13-45\n", "a: !!float abc\n", "a: " + "[" * 2000 + "\n"],
    ids=["bad-date", "bad-float", "deep-nesting"],
)
def test_camera_info_yaml_the_parser_rejects_is_a_sensor_error(tmp_path, text):
    pytest.importorskip("yaml")
    path = tmp_path / "cam.yaml"
    path.write_text(text)
    with pytest.raises(SensorError, match=r"camera_info file .* is not valid YAML: \w"):
        CameraIntrinsics.from_camera_info(path)
    if text.startswith("a: 2001"):
        says(
            SensorError,
            "is not valid YAML: month must be in 1..12",
            CameraIntrinsics.from_camera_info,
            path,
        )


def test_camera_info_yaml_matrix_rows_and_cols_must_be_integers():
    good = {"rows": 1, "cols": 5, "data": [0.0] * 5}
    info = {"image_width": 640, "image_height": 480, "distortion_coefficients": good}
    info["camera_matrix"] = {"rows": "3", "cols": 3, "data": K.ravel().tolist()}
    fragment = "camera_info: field \"camera_matrix.rows\" = '3' must be an integer (the matrix's"
    says(SensorError, fragment, CameraIntrinsics.from_camera_info, info)
    info["camera_matrix"]["rows"] = 3
    info["distortion_coefficients"] = dict(good, rows=True)  # True == 1 is no row count
    with pytest.raises(SensorError, match=r'"distortion_coefficients.rows" = True must be an int'):
        CameraIntrinsics.from_camera_info(info)


def test_camera_info_path_the_file_system_refuses_is_a_sensor_error():
    with pytest.raises(SensorError, match="does not exist or is not a file"):
        CameraIntrinsics.from_camera_info("a" * 5000)  # ENAMETOOLONG


def test_numbers_from_K_are_shown_as_plain_floats():
    with pytest.raises(SensorError, match=r"camera intrinsics: fx = 1e\+300 must be from MIN_F"):
        CameraIntrinsics.from_opencv(np.diag([1e300, 600.0, 1.0]), None, 640, 480)


def test_to_camera_info_needs_a_str_name():
    says(
        SensorError,
        "to_camera_info: camera_name = None must be a str",
        pinhole().to_camera_info,
        None,
    )


# ------------------------------------------------------------------ pixels, points, depths
PIXEL_METHODS = ["undistort", "undistort_jacobian", "back_project", "back_project_report"]
PIXEL_METHODS += ["back_project_jacobian"]


def _call(cam, method, uv, depth=1.0):
    f = getattr(cam, method)
    return f(uv) if method.startswith("undistort") else f(uv, depth)


@pytest.mark.parametrize("method", PIXEL_METHODS)
@pytest.mark.parametrize(
    ("uv", "match"),
    [
        ([[1, 2], [3]], r"uv must be real numbers, got \[\[1, 2\], \[3\]\], which holds nested"),
        ([True, 240], r"pixel coordinates uv must be real numbers, .*which holds True/False"),
        ([[100, 100], [np.bool_(True), 240]], "which holds True/False"),
        (np.array([True, False]), "which holds True/False"),
        (["1", "2"], "pixel coordinates uv must be real numbers, .*which holds a string"),
        ([100 + 1j, 2], "pixel coordinates uv must be real numbers, .*which holds a complex"),
        ([BIG, 2], "pixel coordinates uv must be real numbers, .*which holds an int beyond"),
        (None, "pixel coordinates uv must be real numbers, got None, which holds None"),
    ],
    ids=["ragged", "bool", "np.bool-inside", "bool-array", "str", "complex", "10**400", "None"],
)
def test_pixels_must_be_real_numbers(method, uv, match):
    with pytest.raises(ShapeError, match=match):
        _call(lens_camera(), method, uv)
    fragment = "pixel coordinates uv must be real numbers, got [True, 240], which holds True/False"
    says(ShapeError, fragment, _call, lens_camera(), method, [True, 240])
    fragment = "pixel coordinates uv must be real numbers, got [[1, 2], [3]], which holds nested "
    says(
        ShapeError,
        fragment + "lists of unequal length",
        _call,
        lens_camera(),
        method,
        [[1, 2], [3]],
    )


@pytest.mark.parametrize("method", [m for m in PIXEL_METHODS if m.startswith("back")])
@pytest.mark.parametrize(
    ("depth", "match"),
    [
        ([[1.0], [2.0, 3.0]], "depth must be real numbers, .*which holds nested lists"),
        (True, "depth must be real numbers, got True, which holds True/False"),
        ([True, 1.0], "depth must be real numbers, .*which holds True/False"),
        ("1", "depth must be real numbers, got '1', which holds a string"),
        (1 + 1j, "depth must be real numbers, .*which holds a complex number"),
        (BIG, "depth must be real numbers, .*which holds an int beyond float64"),
        (1e308, r"depth = 1e\+308 is beyond MAX_MAGNITUDE = 1e\+100"),
    ],
    ids=["ragged", "True", "bool-inside", "str", "complex", "10**400", "1e308"],
)
def test_depths_must_be_real_and_bounded(method, depth, match):
    uv = [[100, 100], [200, 200]]
    with pytest.raises(ShapeError, match=match):
        _call(lens_camera(), method, uv, depth)
    fragment = "depth must be real numbers, got True, which holds True/False"
    says(ShapeError, fragment, _call, lens_camera(), method, uv, True)
    fragment = "depth = 1e+308 is beyond MAX_MAGNITUDE = 1e+100 along the optical z axis (row(s) "
    says(
        ShapeError,
        fragment + "[0, 1]); back-projected points would overflow",
        _call,
        lens_camera(),
        method,
        uv,
        1e308,
    )


@pytest.mark.parametrize("method", ["back_project", "back_project_report"])
@pytest.mark.parametrize("kind", [None, ["z"], 1, np.array(["z", "range"])])
def test_depth_kind_must_be_a_name(method, kind):
    with pytest.raises(SensorError, match='depth_kind must be "z" or "range"'):
        getattr(lens_camera(), method)([100, 100], 1.0, kind)
    fragment = 'depth_kind must be "z" or "range", got None'
    says(SensorError, fragment, getattr(lens_camera(), method), [100, 100], 1.0, None)


@pytest.mark.parametrize("method", ["project", "projectable", "visible", "project_jacobian"])
@pytest.mark.parametrize(
    ("points", "match"),
    [
        ([[1, 2, 3], [3]], "points must be real numbers, .*which holds nested lists"),
        ([True, 0, 1], "points must be real numbers, .*which holds True/False"),
        (np.array([True, False, True]), "points must be real numbers, .*which holds True/False"),
        (["1", "2", "3"], "points must be real numbers, .*which holds a string"),
        ([1 + 1j, 0, 1], "points must be real numbers, .*which holds a complex number"),
        ([BIG, 0, 1], "points must be real numbers, .*which holds an int beyond float64"),
        (None, "points must be real numbers, got None, which holds None"),
    ],
    ids=["ragged", "bool", "bool-array", "str", "complex", "10**400", "None"],
)
def test_points_must_be_real_numbers(method, points, match):
    with pytest.raises(ShapeError, match=match):
        getattr(lens_camera(), method)(points)
    fragment = "points must be real numbers, got [[1, 2, 3], [3]], which holds nested lists of "
    says(ShapeError, fragment + "unequal length", getattr(lens_camera(), method), [[1, 2, 3], [3]])


@pytest.mark.parametrize("cam", [pinhole(), lens_camera()], ids=["pinhole", "plumb_bob"])
def test_points_whose_pixel_overflows_are_not_projectable(cam):
    P = [[1e300, 1e300, 1e-300], [1e200, 0.0, 1.0], [0.1, 0.1, 1.0]]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warnings either
        uv = cam.project(P)
        ok = cam.projectable(P)
        J = cam.project_jacobian(P)
        vis = cam.visible(P)
    assert ok.tolist() == [False, False, True] and vis.tolist() == [False, False, True]
    assert np.isnan(uv[:2]).all() and np.isfinite(uv[2]).all()
    assert np.isnan(J[:2]).all() and np.isfinite(J[2]).all()


# ------------------------------------------------------------------ border
@pytest.mark.parametrize(
    ("n", "match"),
    [
        (10**9, r"n = 1000000000 pixels per edge: its 4 n points are more than MAX_BORDER"),
        (BIG, r"n = 1000.*characters\) pixels per edge: .*MAX_BORDER_POINTS = 1000000; ask"),
        (0, "n = 0 must be a positive integer"),
        (-3, "n = -3 must be a positive integer"),
        (2.0, "n = 2.0 must be a positive integer"),
        (True, "n = True must be a positive integer"),
        ("3", "n = '3' must be a positive integer"),
        (None, "n = None must be a positive integer"),
    ],
)
def test_border_count_is_a_bounded_positive_integer(n, match):
    with pytest.raises(SensorError, match=match):
        pinhole().border(1.0, n)
    fragment = "border: n = 1000000000 pixels per edge: its 4 n points are more than "
    fragment += "MAX_BORDER_POINTS = 1000000; ask for at most 250000 per edge"
    says(SensorError, fragment, pinhole().border, 1.0, 10**9)
    assert pinhole().border(1.0, MAX_BORDER_POINTS // 4).shape == (MAX_BORDER_POINTS, 3)


@pytest.mark.parametrize(
    ("depth", "match"),
    [
        ([1.0, 2.0], r"border: depth = \[1.0, 2.0\] must be one real number, not an array"),
        (True, r"border: depth = True must be one real number, not True/False"),
        (float("nan"), r"depth must be finite and > 0"),
        (1e308, r"beyond MAX_MAGNITUDE"),
    ],
)
def test_border_depth_is_one_positive_number(depth, match):
    with pytest.raises(ShapeError, match=match):
        pinhole().border(depth, 2)
    with pytest.raises(ShapeError, match=match):
        pinhole().frustum_corners(depth)
    fragment = "border: depth = [1.0, 2.0] must be one real number, not an array of shape (2,)"
    says(ShapeError, fragment, pinhole().border, [1.0, 2.0], 2)


# ------------------------------------------------------------------ lower-level helpers
@pytest.mark.parametrize(
    ("lens", "coefficients", "match"),
    [
        (BrownConrady, (0.1 + 1j, 0, 0, 0, 0), "which holds a complex number"),
        (BrownConrady, ("0.1", 0, 0, 0, 0), "which holds a string"),
        (BrownConrady, (True, 0, 0, 0, 0), "which holds True/False"),
        (BrownConrady, (BIG, 0, 0, 0, 0), "which holds an int beyond float64"),
        (BrownConrady, (np.nan, 0, 0, 0, 0), "must be finite"),
        (BrownConrady, (0.1,) * 9, "takes 4, 5 or 8 coefficients, got 9"),
        (Equidistant, (0.1,) * 5, "takes 4 coefficients, got 5"),
    ],
)
def test_lens_models_check_their_coefficients(lens, coefficients, match):
    with pytest.raises(SensorError, match=match):
        lens(coefficients)
    fragment = "BrownConrady takes 4, 5 or 8 coefficients, got 9 (none: the ideal pinhole)"
    says(SensorError, fragment, BrownConrady, (0.1,) * 9)
    assert BrownConrady(PLUMB).coefficients == PLUMB


def test_undistort_rows_and_rays_to_points_check_their_arrays():
    lens = BrownConrady(PLUMB)
    lin = np.array([600.0, 0.0, 600.0, 320.0, 240.0])
    with pytest.raises(ShapeError, match=r"pixels must have shape \(N, 2\)"):
        undistort_rows(lens, lin, [100.0, 100.0])
    with pytest.raises(ShapeError, match=r"lin .* must be 5 finite numbers"):
        undistort_rows(lens, [600.0, 0.0], np.zeros((1, 2)))
    with pytest.raises(SensorError, match="lens must be a LensModel"):
        undistort_rows("plumb_bob", lin, np.zeros((1, 2)))
    with pytest.raises(SensorError, match='depth_kind must be "z" or "range"'):
        rays_to_points(np.zeros((1, 2)), np.ones(1), "depth")
    with pytest.raises(ShapeError, match=r"rays_to_points: xy .* and z .* must have shapes"):
        rays_to_points(np.zeros((2, 2)), np.ones(3), "z")
    np.testing.assert_allclose(rays_to_points([[0.5, 0.0]], [2.0], "z"), [[1.0, 0.0, 2.0]])
    with pytest.raises(ShapeError, match=r"solve: u \(2,\) and v \(1,\) must be finite"):
        undistort.solve(lens, np.zeros(2), np.zeros(1), lin)
    with pytest.raises(ShapeError, match=r"solve: u, v must be real numbers, .*which holds a str"):
        undistort.solve(lens, ["1"], [2.0], lin)
