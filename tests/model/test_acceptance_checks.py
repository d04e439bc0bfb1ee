"""The acceptance checks as one table of records (model-spec-engineering E8).

Each record names its value output, margin sign, limit option and meaning; the outputs of a
check, the solver's limits, the settings analysis and the report read the table, and
docs/engineering.md §3 is held to it here.
"""

import re
from pathlib import Path

import numpy as np
import pytest

from recoil_uq.model.metrics import ACCEPTANCE_CHECKS, CHECKS, METRICS, AcceptanceCheck
from recoil_uq.model.options import OPTION_RULES
from recoil_uq.model.physics.acceptance import acceptance
from recoil_uq.model.solver import simulate

DOCS = Path(__file__).resolve().parents[2] / "docs" / "engineering.md"
RECORDS = list(ACCEPTANCE_CHECKS.values())


def test_checks_maps_each_name_to_its_value_output_in_table_order():
    assert CHECKS == {check.name: check.value for check in RECORDS}
    assert list(ACCEPTANCE_CHECKS) == [check.name for check in RECORDS]
    assert list(CHECKS) == [  # the order of failed_checks (E8)
        "clearance",
        "stroke_up",
        "stroke_down",
        "max_tension",
        "min_tension",
        "effective_tension",
        "connected_tension",
        "lmrp_velocity",
    ]


@pytest.mark.parametrize("check", RECORDS, ids=lambda c: c.name)
def test_a_record_names_an_output_an_option_and_its_outputs_exist(check):
    assert check.value in METRICS and check.margin_sign in (1.0, -1.0)
    assert check.limit_option in OPTION_RULES
    assert check.limit_output is None or METRICS[check.limit_output].unit == check.unit
    assert (check.limit_end is not None) == (OPTION_RULES[check.limit_option].kind == "limits")
    assert check.meaning and check.meaning[0].islower() and not check.meaning.endswith(".")
    for output in ("limit", "margin"):
        assert METRICS[f"{output}_{check.name}"].unit == METRICS[check.value].unit
    assert METRICS[f"pass_{check.name}"].kind == "flag"


def test_the_limits_of_a_run_come_from_the_records_options():
    ds = simulate(
        {"phase_deg": [0.0, 90.0]},
        formulation="force_balance",
        duration=1.0,
        clearance_margin=0.5,
        stroke_limits=(-6.0, 7.0),
        effective_tension_limit=1e5,
        dynamic_tension_limit=2e7,
    )
    limits = {k: ds[f"limit_{k}"].values.tolist() for k in CHECKS}
    assert limits == {
        "clearance": [0.5, 0.5],
        "stroke_up": [7.0, 7.0],
        "stroke_down": [-6.0, -6.0],
        "max_tension": [2e7, 2e7],
        "min_tension": [0.0, 0.0],  # the fallback of tensioner_force_limit
        "effective_tension": [1e5, 1e5],
        "connected_tension": [1e5, 1e5],
        "lmrp_velocity": [5.0, 5.0],  # the fallback of lmrp_velocity_limit
    }
    for check in RECORDS:
        margin = check.margin_sign * (ds[check.value] - ds[f"limit_{check.name}"])
        np.testing.assert_array_equal(ds[f"margin_{check.name}"], margin)


def test_a_second_table_is_another_set_of_records():
    table = {
        "hot": AcceptanceCheck("hot", "max_heave", -1.0, "clearance_margin", "not too hot"),
        "cold": AcceptanceCheck("cold", "max_clearance", 1.0, "clearance_margin", "nor cold"),
    }
    out = acceptance(
        {"max_heave": np.array([1.0, 3.0]), "max_clearance": np.array([2.0, 0.0])},
        {"hot": 2.0, "cold": 1.0},
        checks=table,
    )
    assert out["failed_checks"].tolist() == ["", "hot,cold"]
    assert out["margin_hot"].tolist() == [1.0, -1.0] and out["safe"].tolist() == [True, False]


def _docs_rows() -> list[list[str]]:
    """The rows of the table of docs/engineering.md §3 "The checks (E8)"."""
    text = DOCS.read_text(encoding="utf-8")
    section = text[text.index("## 3. The checks (E8)") :]
    section = section[: section.index("\n## ", 1)]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    return [[cell.strip() for cell in row.strip("|").split("|")] for row in rows]


def test_the_docs_table_of_checks_follows_the_records():
    """Every documented check agrees with its record, in table order (a check added to the
    table needs no row there, but a row must not disagree)."""
    rows = _docs_rows()
    names = [re.findall(r"`(\w+)`", row[0])[0] for row in rows]
    assert names == [name for name in CHECKS if name in names] and len(names) == 8
    for row, check in zip(rows, (ACCEPTANCE_CHECKS[name] for name in names)):
        assert re.findall(r"`(\w+)`", row[1])[0] == check.value, check.name
        limit = re.findall(r"`(\w+)`", row[2])[0]
        expected = ("s_down", "s_up")[check.limit_end] if check.limit_end is not None else None
        assert limit == (expected or check.limit_option), check.name
        margin = "value − limit" if check.margin_sign > 0 else "limit − value"
        assert row[3] == margin, check.name
