"""Checks shared by the CLI tests: a bad input is refused in one line and touches nothing."""

from __future__ import annotations

from pathlib import Path

from recoil_uq.cli import main


def snapshot(directory: Path) -> dict[str, tuple[bytes, int, int]]:
    """Content, mtime and inode of every file below ``directory``: equal means untouched."""
    return {
        str(p.relative_to(directory)): (p.read_bytes(), p.stat().st_mtime_ns, p.stat().st_ino)
        for p in sorted(directory.rglob("*"))
        if p.is_file()
    }


def assert_refused(argv: list[str], out: Path, capsys, *expected: str) -> str:
    """``recoil-uq argv`` exits 2 with one error line holding every ``expected`` text, and
    leaves ``out`` as it was (or not created). Returns the error line."""
    before = snapshot(out) if out.exists() else None
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("recoil-uq: error: ") and err.count("\n") == 1, err
    for text in expected:
        assert text in err, (text, err)
    if before is None:
        assert not out.exists(), "bad input created the output directory"
    else:
        assert snapshot(out) == before, "bad input touched the output directory"
    return err
