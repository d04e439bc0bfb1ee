"""The acceptance checks as one table of records (model-spec-engineering E8).

Each record names its value output, margin sign, limit option and meaning; the outputs of a
check, the solver's limits, the settings analysis and the report read the table, and
docs/engineering.md §3 is held to it here.
"""

import re
from pathlib import Path

import numpy as np
import pytest

from recoil_uq.model.metrics import (
    ACCEPTANCE_CHECKS,
    CHECKS,
    METRICS,
    RIG_CHECKS,
    AcceptanceCheck,
)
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
        criteria="engineering",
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


def test_the_rig_tables_limits_come_from_its_records_options():
    ds = simulate(
        {"phase_deg": [0.0, 90.0]},
        formulation="force_balance",
        duration=1.0,
        clearance_margin=0.5,
        stroke_limits=(-6.0, 7.0),
        telescopic_joint_stroke=(-5.0, 9.0),  # the tighter of the two governs (R1.3)
        effective_tension_limit=1e5,
        dynamic_tension_limit=2.4e7,
        top_out_speed_limit=0.8,
    )
    assert ds.attrs["criteria"] == "rig"
    assert "limit_stroke_up" not in ds and "limit_max_tension" not in ds
    skip = ("tension_setting", "settled_lock")
    limits = {k: ds[f"limit_{k}"].values.tolist() for k in RIG_CHECKS if k not in skip}
    assert limits == {
        "clearance": [0.5, 0.5],
        "top_out": [0.8, 0.8],
        "stroke_down": [-5.0, -5.0],
        "max_unit_tension": [4e6, 4e6],  # the rating per unit: 2.4e7 N over 6 units
        "min_tension": [0.0, 0.0],
        "effective_tension": [1e5, 1e5],
        "connected_tension": [1e5, 1e5],
        "lmrp_velocity": [5.0, 5.0],
        "settled_stroke": [7.0, 7.0],  # nearer the upper limit: x_up − settled_stroke_margin
        "settled_clearance": [0.5, 0.5],
    }
    # settled_lock does not apply without a lock: no limit, no margin, passing
    assert np.isnan(ds.limit_settled_lock).all() and ds.pass_settled_lock.all()
    # the setting sits at T_min, the band's lower edge: margin 0, passing
    np.testing.assert_array_equal(ds.limit_tension_setting, ds.minimum_tension)
    assert (ds.margin_tension_setting.values == 0.0).all() and ds.pass_tension_setting.all()
    for name, check in RIG_CHECKS.items():
        if check.margin_sign:  # one-sided: margin = sign · (value − limit)
            margin = check.margin_sign * (ds[check.value] - ds[f"limit_{name}"])
            np.testing.assert_array_equal(ds[f"margin_{name}"], margin)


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


def _docs_rows(heading: str) -> list[list[str]]:
    """The rows of the first table after ``heading`` in docs/engineering.md."""
    text = DOCS.read_text(encoding="utf-8")
    section = text[text.index(heading) :]
    section = section[: section.index("\n#", 1)]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    return [[cell.strip() for cell in row.strip("|").split("|")] for row in rows]


MARGINS = {1.0: "value − limit", -1.0: "limit − value"}


def test_the_docs_table_of_checks_follows_the_records():
    """Every documented check agrees with its record, in table order (a check added to the
    table needs no row there, but a row must not disagree)."""
    rows = _docs_rows("## 3. The checks (E8)")
    names = [re.findall(r"`(\w+)`", row[0])[0] for row in rows]
    assert names == [name for name in CHECKS if name in names] and len(names) == 8
    for row, check in zip(rows, (ACCEPTANCE_CHECKS[name] for name in names)):
        assert re.findall(r"`(\w+)`", row[1])[0] == check.value, check.name
        limit = re.findall(r"`(\w+)`", row[2])[0]
        expected = ("s_down", "s_up")[check.limit_end] if check.limit_end is not None else None
        assert limit == (expected or check.limit_option), check.name
        assert row[3] == MARGINS[check.margin_sign], check.name


def test_the_docs_table_of_the_rig_checks_follows_its_records():
    rows = _docs_rows("### 7.3 Two windows")
    assert [re.findall(r"`(\w+)`", row[0])[0] for row in rows] == list(RIG_CHECKS)
    for row, check in zip(rows, RIG_CHECKS.values()):
        assert re.findall(r"`(\w+)`", row[1])[0] == check.value, check.name
        if check.name != "tension_setting":  # its limit is an output, two-sided
            assert re.findall(r"`(\w+)`", row[2])[0] == check.limit_option, check.name
        margin = MARGINS.get(check.margin_sign, "distance inside")
        assert row[3].startswith(margin), check.name
