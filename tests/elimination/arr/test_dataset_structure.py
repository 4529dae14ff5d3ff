"""The data loader checks the table's structure before its values, and names foreign CSV dialects.

A missing, duplicate or unknown column is reported even when a bad cell comes first in the file;
semicolon- and tab-separated tables get a message that says so and how to re-save them; a UTF-8
byte-order mark (Excel's "CSV UTF-8") is legitimate UTF-8 and is read as such.
"""
from __future__ import annotations

import numpy as np
import pytest

from rpinn.elimination.arr import DataError, load_data

SIG = dict(inputs=["U"], outputs=["y1", "y2"], system="friction_drive")


def rows(n=12, sep=",", decimal="."):
    out = []
    for i in range(n):
        t = i * 0.1
        cells = [f"{t:.1f}", f"{1.0 + (t > 0.5):.1f}", f"{2 * t:.2f}", f"{3 * t:.2f}"]
        out.append(sep.join(c.replace(".", decimal) for c in cells))
    return out


def write(tmp_path, text, name="d.csv", encoding="utf-8"):
    p = tmp_path / name
    p.write_bytes(text.encode(encoding))
    return str(p)


def failure(path, **sig):
    with pytest.raises(DataError) as info:
        load_data(path, **(sig or SIG))
    msg = str(info.value)
    assert "\n" not in msg and path in msg
    return msg


@pytest.mark.parametrize("header, named", [
    ("t,U,y1", "missing column y2"),              # a model signal absent
    ("t,U,y1,y2,y3", "unexpected column y3"),     # a column the model does not know
])
def test_a_column_problem_is_named_before_a_bad_cell_further_down(tmp_path, header, named):
    body = rows()
    width = len(header.split(","))
    body = [",".join(r.split(",")[:width] + ["0"] * (width - 4)) for r in body]
    body[7] = ",".join(["0.7", "nan"] + ["1"] * (width - 2))     # a NaN on line 9
    msg = failure(write(tmp_path, "\n".join([header, *body]) + "\n"))
    assert named in msg and "finite" not in msg


def test_a_missing_column_is_named_before_a_ragged_row(tmp_path):
    body = rows()
    body[3] = "0.3,1.0"
    msg = failure(write(tmp_path, "\n".join(["t,U,y1,z", *body]) + "\n"))
    assert "missing column y2" in msg and "cells" not in msg


def test_a_missing_column_in_npz_is_named_before_a_nan(tmp_path):
    p = tmp_path / "d.npz"
    t = np.linspace(0, 1, 20)
    y1 = t.copy()
    y1[5] = np.nan
    np.savez(p, t=t, U=np.ones(20), y1=y1)
    msg = failure(str(p))
    assert "missing column y2" in msg


def test_a_duplicate_column_is_named_before_a_bad_cell(tmp_path):
    body = rows()
    body[2] = "0.2,abc,0.4,0.6"
    msg = failure(write(tmp_path, "\n".join(["t,U,y1,y1", *body]) + "\n"))
    assert "'y1' appears twice" in msg


@pytest.mark.parametrize("decimal", [".", ","])
def test_a_semicolon_separated_table_is_named(tmp_path, decimal):
    text = "\n".join(["t;U;y1;y2", *rows(sep=";", decimal=decimal)]) + "\n"
    msg = failure(write(tmp_path, text))
    assert "separated by semicolons" in msg and "comma" in msg and "line 1" in msg


def test_a_tab_separated_table_is_named(tmp_path):
    msg = failure(write(tmp_path, "\n".join(["t\tU\ty1\ty2", *rows(sep="\t")]) + "\n"))
    assert "separated by tabs" in msg


def test_a_utf8_byte_order_mark_is_read(tmp_path):
    plain = write(tmp_path, "\n".join(["t,U,y1,y2", *rows()]) + "\n", name="plain.csv")
    bom = write(tmp_path, "\ufeff" + "\n".join(["t,U,y1,y2", *rows()]) + "\n", name="bom.csv")
    a, b = load_data(plain, **SIG), load_data(bom, **SIG)
    assert np.array_equal(a.t, b.t) and np.array_equal(a.outputs["y2"], b.outputs["y2"])


def test_utf16_is_named(tmp_path):
    msg = failure(write(tmp_path, "\n".join(["t,U,y1,y2", *rows()]) + "\n", encoding="utf-16"))
    assert "UTF-16" in msg and "UTF-8" in msg


def test_bytes_that_are_not_utf8_are_one_line(tmp_path):
    p = tmp_path / "d.csv"
    p.write_bytes(b"t,U,y1,y2\n0,1,\xe9,2\n")
    msg = failure(str(p))
    assert "not UTF-8" in msg
