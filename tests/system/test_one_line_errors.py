"""Bad input found in review that used to end in a traceback: each is now one line naming the
field, and the command line exits 2 (issue 9: no traceback for bad input)."""

from __future__ import annotations

import numpy as np
import pytest

from recoil_uq.cli import main
from recoil_uq.errors import StudyError
from recoil_uq.model.options import OptionError, SolverOptions
from recoil_uq.study.parser import parse_study
from recoil_uq.study.plan import build_design


@pytest.mark.parametrize(
    "options, option, words",
    [
        ({"rao": {"sdof": {"period": 10.0}}}, "rao", "unexpected keyword"),
        (
            {"rao": {"frequency_rad_s": ["x"], "amplitude": [1.0], "phase_rad": [0.0]}},
            "rao",
            "could not convert",
        ),
        (
            {"wave_spectrum": {"frequency": ["a"], "density": [1.0]}},
            "wave_spectrum",
            "could not convert",
        ),
        ({"wave_spectrum": np.array([1.0, 2.0])}, "wave_spectrum", "allowed"),
    ],
)
def test_tables_the_builders_refuse_are_option_errors(options, option, words):
    with pytest.raises(OptionError, match=words) as error:
        SolverOptions(**options)
    assert error.value.option == option


def test_study_file_rao_table_error_names_the_key():
    text = (
        '[study]\nname = "s"\nseed = 1\n[solver]\nheave = "irregular"\n'
        'rao = { sdof = { period = 10.0 } }\n[design]\nkind = "sea_state_grid"\n'
        "significant_wave_height = [1]\npeak_period = [10]\nrealisations = 2\n"
    )
    with pytest.raises(StudyError, match=r"solver\.rao = .*unexpected keyword"):
        parse_study(text)


def test_what_only_the_design_shows_is_a_study_error():
    text = (
        '[study]\nname = "g"\n[design]\nkind = "grid"\n[factors]\nheave_amplitude = '
        "{ values = [8.0, 9.0], max_velocity = 4.0, max_acceleration = 2.8, "
        "max_amplitude = 7.0 }\n"
    )
    with pytest.raises(StudyError, match="<string>: every grid cell lies outside the heave"):
        build_design(parse_study(text))


def test_bounded_range_reach_uses_the_fixed_frequency():
    text = (
        '[study]\nname = "b"\nseed = 1\n[design]\nkind = "sobol"\nn = 8\n[factors]\n'
        "heave_amplitude = { low = 3.0, high = 5.0, max_velocity = 0.5 }\nphase_deg = {}\n"
        "[fixed]\nheave_frequency = 0.6\n"
    )
    with pytest.raises(StudyError, match="falls below low = 3 m at heave_frequency 0.6 rad/s"):
        parse_study(text)
    with pytest.raises(StudyError, match=r"factors\.heave_frequency\.high = \"abc\""):
        parse_study(
            text.replace("[fixed]\nheave_frequency = 0.6\n", "").replace(
                "phase_deg = {}", 'heave_frequency = { high = "abc" }'
            )
        )


def test_margin_scale_keys_are_acceptance_checks():
    text = (
        '[study]\nname = "s"\n[solver]\nformulation = "force_balance"\nanti_recoil = true\n'
        '[design]\nkind = "settings"\n[design.settings]\ntop_tension_ratio = [1.0, 1.1]\n'
        "[design.uncertainty]\nphases = 4\n[analysis]\nmargin_scale = { clearence = 1.0 }\n"
    )
    with pytest.raises(
        StudyError,
        match=r"analysis\.margin_scale\.clearence.*did you mean "
        r"'clearance'",
    ):
        parse_study(text)


def _refused(argv, capsys, words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("recoil-uq: error: ") and err.count("\n") == 1 and words in err, err


def test_command_line_refusals(tmp_path, capsys):
    _refused(
        ["simulate", "--png", str(tmp_path / "missing" / "x.png")],
        capsys,
        "its folder does not exist",
    )
    not_a_dir = tmp_path / "file"
    not_a_dir.write_text("")
    _refused(["nightly", "--out", str(not_a_dir)], capsys, "is not a directory")
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe")
    config = tmp_path / "nightly.toml"
    config.write_text(f'[nightly]\ndescription = "x"\n[[studies]]\nname = "bad"\nfile = "{bad}"\n')
    _refused(
        ["nightly", "--config", str(config), "--out", str(tmp_path / "out")],
        capsys,
        "not a UTF-8 text file",
    )
