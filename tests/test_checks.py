"""The input converters of :mod:`kinechain.checks`: what is a real number, a whole number, a
flag, a path; every refusal in the caller's error class naming the caller's argument; inputs
never written."""

from __future__ import annotations

import math
import os
import pathlib
import re
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kinechain.checks import (
    MAX_STAMP_S,
    bounded_float,
    file_kind,
    first_bool,
    flag,
    has_name,
    holds_bool,
    lookup,
    name_list,
    not_real,
    output_file,
    path_text,
    real_array,
    real_floats,
    real_scalar,
    shown,
    stamp_scalar,
    stamps_array,
    whole_number,
)
from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import (
    ConfigurationError,
    FrameNotFoundError,
    OutputPathError,
    SensorError,
    ShapeError,
    TimestampError,
)

BIG = 10**400  # a Python int beyond float64


class Custom(Exception):
    """An error class of a caller: every converter raises the class it is given."""


reals = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
)


@given(st.lists(reals, max_size=8))
def test_lists_of_ints_and_floats_are_their_float64_values(values):
    got = real_floats(values, "x")
    assert got.dtype == np.float64 and got.shape == (len(values),)
    for g, v in zip(got.tolist(), values):
        assert (math.isnan(g) and math.isnan(v)) or g == float(v)


@given(st.lists(reals, min_size=1, max_size=6), st.integers(0, 5))
def test_a_boolean_anywhere_in_a_list_is_refused(values, at):
    bad = list(values)
    bad.insert(at % (len(bad) + 1), True)
    with pytest.raises(Custom, match="^x must be real numbers, not True/False$"):
        real_floats(bad, "x", Custom)
    with pytest.raises(Custom, match="True/False"):
        real_floats([bad, list(bad)], "x", Custom)  # nested one level down
    assert not_real(bad) == "True/False"


@given(st.complex_numbers(allow_nan=False))
def test_complex_numbers_are_refused_even_with_a_zero_imaginary_part(z):
    for value in (z, [z, 1.0], np.complex128(z), np.array([z])):
        with pytest.raises(ShapeError, match=r"z must be real numbers \(int or float\), got dtype"):
            real_floats(value, "z")
    assert not_real([z]) == "a complex number"


@given(st.text(max_size=10))
def test_strings_are_never_parsed(text):
    for value in (text, [text], np.array([text])):
        with pytest.raises(SensorError, match="must be real numbers"):
            real_floats(value, "s", SensorError)


@given(st.one_of(st.integers(), st.floats()), st.sampled_from([np.float32, np.float64, np.int8]))
def test_numpy_scalar_types_are_one_real_number(x, kind):
    try:
        with np.errstate(over="ignore"):
            value = kind(x)
    except (OverflowError, ValueError):
        return
    got = real_scalar(value, "v")
    assert type(got) is float
    assert (math.isnan(got) and math.isnan(float(value))) or got == float(value)


def test_hand_cases_of_what_is_not_a_real_number():
    cases = [
        (None, "got dtype object", "None"),
        ([1, None], "got dtype object", "None"),
        (BIG, "got dtype object", "an int beyond float64"),
        ([1.0, BIG], "got dtype object", "an int beyond float64"),
        ([[1, 2], [3]], ": setting an array", "nested lists of unequal"),
        (np.array([1, "a"], dtype=object), "got dtype object", "a str"),
        (Fraction(1, 3), "got dtype object", "a Fraction"),
        (Decimal("0.5"), "got dtype object", "a Decimal"),
        (np.array([True, False]), "got dtype bool", "True/False"),
        (np.bool_(True), "got dtype bool", "True/False"),
        (b"1", "got dtype |S1", "a string"),
    ]
    for value, fragment, why in cases:
        with pytest.raises(ConfigurationError, match=f"^q must be real numbers.*{fragment}"):
            real_floats(value, "q", ConfigurationError)
        assert not_real(value).startswith(why), (value, not_real(value))


def test_nan_and_inf_pass_the_real_check_and_stop_at_the_bounded_one():
    assert np.isnan(real_floats([np.nan], "x")[0]) and real_floats([np.inf], "x")[0] == np.inf
    for bad in (math.nan, math.inf, -math.inf, np.float32("inf")):
        with pytest.raises(ConfigurationError, match="^angle must be a finite number, got"):
            bounded_float(bad, "angle")


def test_max_magnitude_is_the_default_bound_and_is_inclusive():
    assert bounded_float(MAX_MAGNITUDE, "x") == MAX_MAGNITUDE
    assert bounded_float(-MAX_MAGNITUDE, "x") == -MAX_MAGNITUDE
    with pytest.raises(
        ConfigurationError, match=r"^x = 1e\+101 is out of range: give \|x\| <= 1e\+100$"
    ):
        bounded_float(1e101, "x")
    with pytest.raises(ConfigurationError, match=r"out of range: give \|x\| <= 1e\+100"):
        bounded_float(BIG, "x")  # an int beyond float64: out of range, not an OverflowError
    with pytest.raises(Custom, match=r"^a = 361 is out of range: give \|a\| <= 360 deg$"):
        bounded_float(361, "a", 360.0, " deg", Custom)


@given(st.floats(-1e6, 1e6) | st.integers(-(10**6), 10**6))
def test_bounded_float_returns_the_value_itself(x):
    got = bounded_float(x, "x", 1e6)
    assert type(got) is float and got == x


def test_bounded_float_refuses_what_is_not_one_number():
    for bad, shown_text in ((None, "None"), ("0.5", "'0.5'"), (True, "True"), (1j, "1j")):
        with pytest.raises(ConfigurationError, match="must be a number"):
            bounded_float(bad, "t")
        with pytest.raises(ConfigurationError) as info:
            bounded_float(bad, "t")
        assert str(info.value) == f"t must be a number (an int or a float), got {shown_text}"
    with pytest.raises(ConfigurationError, match=r"t must be one number, got shape \(2,\)"):
        bounded_float([1.0, 2.0], "t")


def test_read_only_inputs_are_never_written_and_results_are_new_arrays():
    a = np.arange(6.0).reshape(2, 3)
    a.flags.writeable = False
    out = real_floats(a, "a")
    assert out is not a and not np.shares_memory(out, a) and out.flags.writeable
    out[:] = -1.0
    assert a.tolist() == [[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]]
    ints = np.arange(3, dtype=np.int32)
    ints.flags.writeable = False
    assert real_floats(ints, "i").tolist() == [0.0, 1.0, 2.0] and ints.dtype == np.int32


def test_holds_bool():
    assert holds_bool(True) and holds_bool(np.bool_(False)) and holds_bool([0.0, [1, (True,)]])
    assert holds_bool(np.zeros(2, dtype=bool))
    assert not holds_bool([0, 1, 2.5]) and not holds_bool(np.arange(3)) and not holds_bool(1)


@given(st.integers(0, 2**64 - 1))
def test_whole_numbers_in_range_are_ints(n):
    assert whole_number(n, "seed", 0, 2**64 - 1) == n
    assert whole_number(np.uint64(n), "seed", 0, 2**64 - 1) == n


def test_whole_number_refusals_name_the_range_and_the_bound():
    with pytest.raises(
        ConfigurationError,
        match=r"^seed must be a whole number from 0 to 2\*\*64 - 1 \(MAX_SEED\), got 3.0 \(write 3\)$",
    ):
        whole_number(3.0, "seed", 0, 2**64 - 1, "MAX_SEED")
    for bad in (True, np.bool_(False), "3", None, 2.5, Fraction(3, 1)):
        with pytest.raises(Custom, match="^n must be a whole number from 1 to 10, got"):
            whole_number(bad, "n", 1, 10, error=Custom)
    with pytest.raises(ConfigurationError, match="^n = 11 is out of range: give a whole number"):
        whole_number(11, "n", 1, 10)
    with pytest.raises(ConfigurationError, match=r"\(2001 characters\) is out of range"):
        whole_number(10**2000, "n", 1, 10)  # the message shows a cut number


def test_flags_are_true_or_false_only():
    assert flag(True, "f") is True and flag(np.bool_(False), "f") is False
    for bad in (1, 0, "yes", None, [True]):
        with pytest.raises(ConfigurationError, match="^f must be True or False, got"):
            flag(bad, "f")


def test_path_text(tmp_path):
    assert path_text(tmp_path, OSError, "") == str(tmp_path)
    assert path_text("a.urdf", OSError, "") == "a.urdf"

    class BytesPath(os.PathLike):
        def __fspath__(self):
            return b"a.urdf"

    for bad, kind in (
        (None, "NoneType"),
        (b"a.urdf", "bytes"),
        (3, "int"),
        (BytesPath(), "BytesPath"),
    ):
        with pytest.raises(Custom) as info:
            path_text(bad, Custom, "f must be a path, got {type}: {value}")
        assert str(info.value) == f"f must be a path, got {kind}: {shown(bad)}"


def test_output_file(tmp_path):
    assert output_file(tmp_path / "p.png", "plot", "p.png") == pathlib.Path(tmp_path / "p.png")
    with pytest.raises(OutputPathError, match="is a directory; give a file path such as"):
        output_file(tmp_path, "plot", "p.png")
    with pytest.raises(OutputPathError, match="does not exist; create it"):
        output_file(tmp_path / "missing" / "p.png", "plot", "p.png")
    with pytest.raises(OutputPathError, match="^plot: path must be a file path"):
        output_file(None, "plot", "p.png")
    assert not (tmp_path / "p.png").exists()  # nothing written


def test_shown_cuts_long_values_and_keeps_short_ones():
    assert shown("abc") == "'abc'" and shown([1, 2]) == "[1, 2]"
    assert shown(np.array([[1, 2], [3, 4]])) == "array([[1, 2], [3, 4]])"  # one line
    text = shown(10**100)
    assert text == f"{'1' + '0' * 44}...{'0' * 10} (101 characters)"
    assert shown(10**100, 40) == f"{'1' + '0' * 24}...{'0' * 10} (101 characters)"


def test_file_kind_names_what_is_not_a_regular_file(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert file_kind(os.stat(fifo).st_mode) == "a FIFO (named pipe)"
    assert file_kind(os.stat(tmp_path).st_mode) == "a directory"
    assert file_kind(os.stat("/dev/null").st_mode) == "a character device"
    assert file_kind(0o170000).startswith("a special file (mode ")  # no known file type


def test_name_list_takes_a_sequence_of_names_never_one_string():
    assert name_list(["a", "b"], "frames") == ("a", "b") and name_list(iter("ab"), "f") == (
        "a",
        "b",
    )
    with pytest.raises(ConfigurationError) as info:
        name_list("tool", "frames")
    assert (
        str(info.value)
        == "frames must be a sequence of names, got the string 'tool'; pass ['tool']"
    )
    with pytest.raises(Custom, match="^cols must be a sequence of names, got int 3$"):
        name_list(3, "cols", error=Custom)
    with pytest.raises(ConfigurationError, match=r"pass \['x', 'y', 'z'\]$"):
        name_list(b"xyz", "point_columns", "['x', 'y', 'z']")


def test_lookup_finds_a_name_or_suggests_the_nearest():
    table = {"panda_hand": 1, "panda_link8": 2}
    assert lookup(table, "panda_hand", FrameNotFoundError, "panda", table) == 1
    with pytest.raises(FrameNotFoundError, match='did you mean "panda_hand"') as info:
        lookup(table, "panda_hnd", FrameNotFoundError, "panda", table)
    assert info.value.name == "panda_hnd" and info.value.choices == ("panda_hand", "panda_link8")
    with pytest.raises(FrameNotFoundError, match='^Link "\\[1\\]" is not a link of panda'):
        lookup(table, [1], FrameNotFoundError, "panda", table, "link")  # unhashable: not found
    assert has_name(table, "panda_hand") and not has_name(table, "x") and not has_name(table, [1])


def test_real_array_returns_a_real_ndarray_itself_and_names_what_is_wanted():
    a = np.arange(3.0)
    a.flags.writeable = False
    assert real_array(a, "a") is a and not a.flags.writeable
    assert real_array([1, 2], "a").dtype.kind == "i"  # not converted
    want = "shape (N, 7) in joint_names order"
    with pytest.raises(ConfigurationError) as info:
        real_array(np.zeros(2, complex), "panda: Q", ConfigurationError, want)
    assert str(info.value) == (
        f"panda: Q must be real numbers (int or float), {want}; got complex numbers "
        "(dtype complex128); pass values.real if the imaginary parts are zero"
    )
    for value, kind in ((np.zeros(2, bool), "booleans"), (np.array(["a"]), "strings")):
        with pytest.raises(ConfigurationError, match=re.escape(f"{want}; got {kind} (dtype")):
            real_array(value, "Q", ConfigurationError, want)
    with pytest.raises(
        ConfigurationError, match="^" + re.escape(f"Q must be numbers, {want}: setting an")
    ):
        real_array([[1, 2], [3]], "Q", ConfigurationError, want)


def test_masked_arrays_are_refused_their_masked_entries_have_no_value():
    m = np.ma.masked_array([1.0, 2.0], mask=[False, True])
    for check in (real_array, real_floats, real_scalar):
        with pytest.raises(ShapeError, match="^p is a masked array; masked entries have no"):
            check(m, "p")
    with pytest.raises(ShapeError, match=r"^Q is a masked array \(shape \(N, 2\)\); masked"):
        real_array(m, "Q", ShapeError, "shape (N, 2)")


def test_first_bool_names_the_entry_and_nested_bools_can_be_left_to_the_caller():
    assert first_bool([[0.0, 1.0], [2.0, True]]) == (3, True)
    assert first_bool([0.5, np.bool_(False)]) == (1, np.bool_(False))
    assert first_bool([[0, 1], [2, 3]]) is None and first_bool(np.zeros(2, bool)) is None
    assert real_array([[0.0, True]], "Q", nested_bools=False).tolist() == [[0.0, 1.0]]
    with pytest.raises(ShapeError, match="^Q must be real numbers, not True/False$"):
        real_array([[0.0, True]], "Q")


@given(st.floats(-MAX_STAMP_S, MAX_STAMP_S) | st.integers(-(10**10), 10**10))
def test_stamps_within_the_bound_are_their_seconds(t):
    assert stamp_scalar(t) == float(t) and stamps_array([t]).tolist() == [float(t)]


def test_stamps_that_are_not_finite_seconds_are_refused():
    for bad in (True, "1.5", 1j, None):
        with pytest.raises(TimestampError, match="a stamp must be a real number of seconds"):
            stamp_scalar(bad)
    with pytest.raises(TimestampError, match="stamp nan is not finite"):
        stamp_scalar(float("nan"))
    for bad in (2e10, 10**400):
        with pytest.raises(TimestampError, match="is beyond MAX_STAMP_S = 1e\\+10 s"):
            stamp_scalar(bad)
    with pytest.raises(TimestampError, match=r"row\(s\) \[1\] are nan"):
        stamps_array([0.0, float("nan")])
    with pytest.raises(TimestampError, match="not True/False"):
        stamps_array([0.0, True])
