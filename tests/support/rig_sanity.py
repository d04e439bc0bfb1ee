"""The sanity values of model-spec-rig R8.2-R8.3 as printed, shared by the oracle's tests
(tests/model/test_rig_reference.py) and the product's (tests/model/test_rig.py): the rows'
options, the printed table, the lock rows and the verdicts, and :func:`printed`, a number to
half a unit of its last printed digit."""

from __future__ import annotations

import pytest

ARS = dict(anti_recoil=True)
LOCK = dict(anti_recoil=True, ars_end_state="lock")
ISOLATE = dict(anti_recoil=True, ars_end_state="isolate")
NO_MUD = dict(mud_friction_sign=0.0, frontal_force_sign=0.0)
MN = 1e6


def printed(value: str, scale: float = 1.0):
    """pytest.approx of a printed spec number to half a unit of its last digit.
    ``scale`` converts the printed unit to SI (1e6 for MN)."""
    decimals = len(value.split(".")[1]) if "." in value else 0
    return pytest.approx(float(value) * scale, abs=0.5 * 10.0**-decimals * scale * 1.000001)


def printed_e(value: str):
    """A number printed as %.4g (possibly with an exponent), to half a unit of its last
    significant digit."""
    mantissa, _, exponent = value.partition("e")
    return printed(mantissa, 10.0 ** int(exponent or 0))


#: The R8.2 rows (base case: 3000 m, 1400 kg/m^3, phase 0, A 4.42 m at pi/10, 3 in, ramp 1 s,
#: "up", linear, dry, 30 s = recoil window).
ROWS = {
    "ARS off": dict(),
    "none d=-1": dict(ARS, ars_delay=-1.0),
    "none d=+0": dict(ARS),
    "none d=+2": dict(ARS, ars_delay=2.0),
    "isolate d=+0": dict(ISOLATE),
    "isolate d=+1": dict(ISOLATE, ars_delay=1.0),
    "lock d=-1": dict(LOCK, ars_delay=-1.0),
    "lock d=+0": dict(LOCK),
    "lock d=+1": dict(LOCK, ars_delay=1.0),
    "lock d=+2": dict(LOCK, ars_delay=2.0),
    "none, 1 unit out": dict(ARS, units_lost_at_eds=1),
    "lock, 1 unit out": dict(LOCK, units_lost_at_eds=1),
    "lock, phase 90": dict(LOCK, phase_deg=90.0),
}
NOTE = "stroke limit reached before the end state"
# fmt: off
#: variant: (xp max [0, t_w], (xp max [0, dur]), t_w, t_end-state, xp at it, xp_set, a_p,
#: (a_p undamped), near res., top-out v, @ t, v_LMRP_rig, min c_rig, c_set, a_c,
#: max unit F [MN], min F_rig [MN], T_eff min [MN], @ depth, reached, note, failed (rig))
TABLE = {
    "ARS off":          ("8.000", "13.849", "2.44", None, None, "8.838", "0.812", "0.812", False, "5.686", "2.44", "8.628", "13.554", "10.869", "5.332", "2.6881", "9.9509", "0.2666", 3000, False, NOTE, "top_out,lmrp_velocity,settled_stroke"),  # noqa: E501
    "none d=-1":        ("8.000", "8.425", "23.37", None, None, "8.838", "0.802", "0.812", False, "0.204", "23.37", "4.471", "3.650", "10.869", "5.314", "2.6880", "7.6387", "0.2973", 3000, False, NOTE, "settled_stroke"),  # noqa: E501
    "none d=+0":        ("8.000", "8.425", "23.37", None, None, "8.838", "0.802", "0.812", False, "0.204", "23.37", "4.473", "3.649", "10.869", "5.314", "2.6881", "7.6468", "0.2946", 3000, False, NOTE, "settled_stroke"),  # noqa: E501
    "none d=+2":        ("8.000", "9.059", "2.74", None, None, "8.838", "0.802", "0.812", False, "1.772", "2.74", "8.628", "15.022", "10.869", "5.314", "2.6881", "2.3112", "-0.1407", 3000, False, NOTE, "top_out,effective_tension,lmrp_velocity,settled_stroke"),  # noqa: E501
    "isolate d=+0":     ("3.093", "3.093", "30.00", "1.000", "0.057", "3.041", "0.246", "0.246", False, None, None, "4.473", "-0.128", "5.072", "4.756", "2.6881", "7.4497", "0.2878", 3000, True, "", "clearance,settled_clearance"),  # noqa: E501
    "isolate d=+1":     ("5.316", "5.316", "30.00", "2.000", "3.478", "5.300", "0.246", "0.246", False, None, None, "6.663", "1.825", "7.331", "4.756", "2.6881", "4.3166", "-0.8258", 2000, True, "", "effective_tension,lmrp_velocity"),  # noqa: E501
    "lock d=-1":        ("7.895", "7.895", "30.00", "10.670", "7.895", "7.895", "0.000", "0.000", False, None, None, "4.471", "5.233", "9.926", "4.505", "2.6880", "7.6387", "0.2973", 3000, True, "", ""),  # noqa: E501
    "lock d=+0":        ("7.898", "7.898", "30.00", "10.642", "7.898", "7.898", "0.000", "0.000", False, None, None, "4.473", "5.237", "9.929", "4.505", "2.6881", "7.6468", "0.2946", 3000, True, "", ""),  # noqa: E501
    "lock d=+1":        ("5.134", "5.134", "30.00", "3.650", "5.134", "5.134", "0.000", "0.000", False, None, None, "6.663", "2.248", "7.165", "4.505", "2.6881", "4.4641", "-0.8258", 2000, True, "", "effective_tension,lmrp_velocity"),  # noqa: E501
    "lock d=+2":        ("8.000", "9.059", "2.74", None, None, "8.838", "0.802", "0.812", False, "1.772", "2.74", "8.628", "15.022", "10.869", "5.314", "2.6881", "2.3112", "-0.1407", 3000, False, NOTE, "top_out,effective_tension,lmrp_velocity,settled_stroke"),  # noqa: E501
    "none, 1 unit out": ("5.777", "5.777", "30.00", None, None, "6.269", "0.991", "1.012", False, None, None, "4.083", "0.547", "8.301", "5.499", "2.7900", "7.7729", "0.3509", 3000, True, "", "clearance"),  # noqa: E501
    "lock, 1 unit out": ("5.376", "5.376", "30.00", "9.795", "5.376", "5.376", "0.000", "0.000", False, None, None, "4.083", "2.788", "7.407", "4.505", "2.7900", "7.7729", "0.3509", 3000, True, "", ""),  # noqa: E501
    "lock, phase 90":   ("8.000", "8.423", "18.53", None, None, "8.838", "0.802", "0.812", False, "0.231", "18.53", "5.911", "3.725", "10.869", "5.314", "3.0639", "3.4805", "-2.1362", 2000, False, NOTE, "effective_tension,lmrp_velocity,settled_stroke"),  # noqa: E501
}
#: lock rows: ARS energy over [0, t_w] [MJ], lock_slips, x_L last, band [MN], margin [MN]
LOCK_ROWS = {
    "lock d=-1":        ("29.947", 0, "7.895", "8.8424", "9.8403", "8.8424"),
    "lock d=+0":        ("29.938", 0, "7.898", "8.8424", "9.8403", "8.8424"),
    "lock d=+1":        ("21.899", 0, "5.134", "8.8424", "9.8403", "8.8424"),
    "lock d=+2":        ("9.804", 0, None, None, None, None),
    "lock, 1 unit out": ("15.390", 0, "5.376", "8.8424", "9.8403", "6.0065"),
    "lock, phase 90":   ("58.333", 0, None, None, None, None),
}
# fmt: on


# fmt: off
VERDICTS = {  # failed check: (value, margin) as printed in R8.2's block C
    "ARS off":          {"top_out": ("5.686", "-5.186"), "lmrp_velocity": ("8.628", "-3.628"), "settled_stroke": None},  # noqa: E501
    "none d=-1":        {"settled_stroke": None},
    "none d=+0":        {"settled_stroke": None},
    "none d=+2":        {"top_out": ("1.772", "-1.272"), "effective_tension": ("-1.407e+05", "-1.407e+05"), "lmrp_velocity": ("8.628", "-3.628"), "settled_stroke": None},  # noqa: E501
    "isolate d=+0":     {"clearance": ("-0.128", "-1.128"), "settled_clearance": ("0.3167", "-0.6833")},  # noqa: E501
    "isolate d=+1":     {"effective_tension": ("-8.258e+05", "-8.258e+05"), "lmrp_velocity": ("6.663", "-1.663")},  # noqa: E501
    "lock d=-1":        {},
    "lock d=+0":        {},
    "lock d=+1":        {"effective_tension": ("-8.258e+05", "-8.258e+05"), "lmrp_velocity": ("6.663", "-1.663")},  # noqa: E501
    "lock d=+2":        {"top_out": ("1.772", "-1.272"), "effective_tension": ("-1.407e+05", "-1.407e+05"), "lmrp_velocity": ("8.628", "-3.628"), "settled_stroke": None},  # noqa: E501
    "none, 1 unit out": {"clearance": ("0.5466", "-0.4534")},
    "lock, 1 unit out": {},
    "lock, phase 90":   {"effective_tension": ("-2.136e+06", "-2.136e+06"), "lmrp_velocity": ("5.911", "-0.9105"), "settled_stroke": None},  # noqa: E501
}
# fmt: on
