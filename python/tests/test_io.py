"""jl.io against files written the way OpenSim and lab exports write them (both header
versions, degrees and radians, Windows line endings, extra columns), round trips of the
writers bit for bit, and the errors for broken files naming the line."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from jointload import io

# An OpenSim 3 inverse-kinematics file as its writer lays it out (header version 1).
V1 = """Coordinates
version=1
nRows=3
nColumns=4
inDegrees=yes

Units are S.I. units (second, meters, Newtons, ...)
Angles are in degrees.

endheader
time\tpelvis_tx\thip_flexion_r\tknee_angle_r
0.00000000\t  0.51230000\t 10.00000000\t -5.00000000
0.01000000\t  0.52230000\t 11.50000000\t -6.25000000
0.02000000\t  0.53230000\t 13.00000000\t -7.50000000
"""

# OpenSim 4's writer (version 3): key=value lines and component paths as labels.
V3 = """DataRate=100.000000
DataType=double
version=3
OpenSimVersion=4.5-2024-01-10
inDegrees=no
endheader
time\t/jointset/hip_r/hip_flexion_r/value\t/jointset/knee_r/knee_angle_r/value
0\t0.1745329\t-0.0872665
0.01\t0.2007129\t-0.1090831
"""


def column(table, name: str) -> np.ndarray:
    return np.asarray(table[name], dtype=np.float64)


def test_reads_a_version_1_file_in_degrees(tmp_path) -> None:
    p = tmp_path / "ik.mot"
    p.write_text(V1)
    t = io.read_sto(p)
    assert list(t.keys() if isinstance(t, dict) else t.columns) == ["time", "pelvis_tx", "hip_flexion_r", "knee_angle_r"]
    assert t.attrs["in_degrees"] is True and t.attrs["version"] == "1" and t.attrs["name"] == "Coordinates"
    np.testing.assert_array_equal(column(t, "time"), [0.0, 0.01, 0.02])
    np.testing.assert_array_equal(column(t, "knee_angle_r"), [-5.0, -6.25, -7.5])


def test_reads_a_version_3_file_with_windows_line_endings(tmp_path) -> None:
    p = tmp_path / "ik.sto"
    p.write_bytes(V3.replace("\n", "\r\n").encode())
    t = io.read_sto(p)
    assert t.attrs["in_degrees"] is False and t.attrs["version"] == "3"
    assert t.attrs["header"]["OpenSimVersion"] == "4.5-2024-01-10"
    np.testing.assert_array_equal(column(t, "/jointset/knee_r/knee_angle_r/value"), [-0.0872665, -0.1090831])


@pytest.mark.parametrize("version", [1, 3])
@pytest.mark.parametrize("degrees", [False, True])
def test_round_trips_bit_for_bit(tmp_path, version: int, degrees: bool) -> None:
    rng = np.random.default_rng(version + 2 * degrees)
    table = {"time": np.arange(7) * 0.01, "a": rng.standard_normal(7), "b_extra": rng.standard_normal(7) * 1e-300}
    p = tmp_path / "x.sto"
    io.write_sto(p, table, in_degrees=degrees, version=version, header={"units": "N m"})
    back = io.read_sto(p)
    assert back.attrs["in_degrees"] is degrees and back.attrs["header"]["units"] == "N m"
    for k, v in table.items():
        np.testing.assert_array_equal(column(back, k), v)
    # And a file read, written and read again is the same table.
    q = tmp_path / "y.sto"
    io.write_sto(q, back, version=version)
    for k in table:
        np.testing.assert_array_equal(column(io.read_sto(q), k), column(back, k))
    c = tmp_path / "x.csv"
    io.write_csv(c, table)
    for k, v in table.items():
        np.testing.assert_array_equal(column(io.read_csv(c), k), v)


def test_without_pandas_a_mapping_of_arrays(tmp_path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)
    p = tmp_path / "ik.mot"
    p.write_text(V1)
    t = io.read_sto(p)
    assert isinstance(t, io.Columns) and t.attrs["in_degrees"] is True
    np.testing.assert_array_equal(t["hip_flexion_r"], [10.0, 11.5, 13.0])


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s[: s.rindex("\t")] + "\n", r"line 14: expected 4 values, found 3 \(a truncated line\?\)"),
        (lambda s: s.replace("0.01000000", "0.00000000"), r"line 13: expected increasing time, found 0.0 after 0.0"),
        (lambda s: s.replace(" 11.50000000", " eleven"), r"line 13: expected a number in column 'hip_flexion_r', found 'eleven'"),
        (lambda s: s.replace("endheader\n", ""), "expected an OpenSim storage header ending in 'endheader'"),
        (lambda s: s.replace("nRows=3", "nRows=4"), "the header says nRows=4, found 3 rows"),
        (lambda s: s.replace("time\t", "t\t"), r"line 11: expected column labels starting with 'time'"),
    ],
)
def test_broken_files_are_errors_naming_the_line(tmp_path, edit, message: str) -> None:
    p = tmp_path / "bad.mot"
    p.write_text(edit(V1))
    with pytest.raises(ValueError, match=message):
        io.read_sto(p)


def test_writers_check_the_table(tmp_path) -> None:
    with pytest.raises(ValueError, match="expected 'time' as the first column"):
        io.write_sto(tmp_path / "x.sto", {"a": [1.0], "time": [0.0]})
    with pytest.raises(ValueError, match="expected 1-D columns of one length"):
        io.write_csv(tmp_path / "x.csv", {"time": [0.0, 1.0], "a": [1.0]})
    with pytest.raises(ValueError, match="version: expected 1 or 3"):
        io.write_sto(tmp_path / "x.sto", {"time": [0.0]}, version=2)


def test_trailing_separators_and_padding_are_not_values(tmp_path) -> None:
    p = tmp_path / "x.mot"
    p.write_text("name\nversion=1\nendheader\ntime\ta\t\n 0.0 \t 1.5\t\n0.01\t2.5\t\n")
    t = io.read_sto(p)
    assert list(t.keys() if isinstance(t, dict) else t.columns) == ["time", "a"]
    np.testing.assert_array_equal(column(t, "a"), [1.5, 2.5])
    c = tmp_path / "x.csv"
    c.write_text("Time,a,\n0,1,\n1,2,\n")
    np.testing.assert_array_equal(column(io.read_csv(c), "a"), [1.0, 2.0])
    io.write_csv(tmp_path / "y.csv", io.read_csv(c))  # a "Time" label written back


def test_repeated_labels_are_errors(tmp_path) -> None:
    p = tmp_path / "x.mot"
    p.write_text("endheader\ntime\ta\ta\n0\t1\t2\n")
    with pytest.raises(ValueError, match="line 2: expected unique column labels, found 'a' twice"):
        io.read_sto(p)
