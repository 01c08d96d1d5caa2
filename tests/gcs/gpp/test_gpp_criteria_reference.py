"""The cost function is unchanged by the speed-ups: criteria of a fixed set of candidates equal
the reference computed before them (tests/gcs/gpp/make_gpp_criteria_ref.py) to 1e-6.

One deliberate change since: c_o tests each sample over the altitudes of its half segments
(`gcs.gpp.problem.z_span`, issue 21: the MIL flies the chords between the samples), so a
candidate may count more colliding samples than the reference, never fewer; its c_o and total
grow by exactly those samples' cost and every other criterion is the reference's."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("make_gpp_criteria_ref",
                                               HERE / "make_gpp_criteria_ref.py")
assert _spec is not None and _spec.loader is not None
ref = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ref)
DATA = np.load(HERE / "data" / "gpp_criteria_ref.npz")


@pytest.mark.parametrize("name", list(ref.variants()))
def test_criteria_equal_the_reference(name: str) -> None:
    p = ref.problem_of(ref.variants()[name])
    X = DATA[f"{name}/X"]
    c = p.evaluate(X)
    extra = c.n_collisions - DATA[f"{name}/n_collisions"]
    assert np.all(extra >= 0) and np.count_nonzero(extra) <= 0.02 * len(X)
    cost = p.scaling["obstacle"] * extra
    shift = {"obstacle": cost, "total": p.weights["obstacle"] * cost, "n_collisions": extra}
    for f in ref.FIELDS:
        want = DATA[f"{name}/{f}"] + shift.get(f, 0)
        got = np.asarray(getattr(c, f))
        if f == "n_collisions":
            assert np.array_equal(got, want), f
        else:
            np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6, err_msg=f)
    # one candidate at a time gives the same as the batch
    one = p.evaluate(X[3:4])
    assert one.total[0] == pytest.approx(c.total[3], rel=1e-12)
