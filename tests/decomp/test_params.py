"""SolveParams from FIELD=VALUE strings: each field's type, None where it is allowed."""

from __future__ import annotations

import pytest

from decomp.params import SolveParams, parse_params
from instances import InputError


def test_each_kind_of_field_is_parsed_by_its_type() -> None:
    p = parse_params(["bp_time_limit=300", "bp_node_limit=7", "concurrent=false",
                      "lns_pairs=yes", "lns_stall=none", "integer_relay=exact",
                      "heuristic_labels=None"])
    assert p.bp_time_limit == 300.0 and isinstance(p.bp_time_limit, float)
    assert p.bp_node_limit == 7 and isinstance(p.bp_node_limit, int)
    assert p.concurrent is False and p.lns_pairs is True
    assert p.lns_stall is None and p.heuristic_labels is None
    assert p.integer_relay == "exact"
    # the other fields keep the base's values
    base = SolveParams(beta=0.25)
    assert parse_params([], base) == base
    assert parse_params(["dive=false"], base) == SolveParams(beta=0.25, dive=False)


@pytest.mark.parametrize(("item", "field", "reason"), [
    ("nope=1", "param nope", "not an option of SolveParams"),
    ("beta", "param", "expected FIELD=VALUE, got 'beta'"),
    ("beta=none", "param beta", "cannot be None (it is a float)"),
    ("beta=abc", "param beta", "expected a number, got 'abc'"),
    ("max_dive_steps=2.5", "param max_dive_steps", "expected an integer, got '2.5'"),
    ("branching=maybe", "param branching", "expected true or false, got 'maybe'"),
    ("beta=1", "param", "beta must be in [0, 1), got 1.0"),
    ("lp_share=nan", "param", "lp_share must be a number, not nan"),
    ("integer_stall_share=0", "param", "integer_stall_share must be > 0 or None"),
])
def test_bad_items_name_the_field_and_the_reason(item: str, field: str, reason: str) -> None:
    with pytest.raises(InputError) as exc:
        parse_params([item])
    assert exc.value.field == field and exc.value.reason.startswith(reason)
