"""The index page of the nightly runs: the history of nights as one HTML page."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from recoil_uq._version import __version__
from recoil_uq.report.page import Cell, Table, environment, number_cell
from recoil_uq.study import store

__all__ = ["render_index"]


def render_index(history: Mapping[str, Any]) -> str:
    """HTML of the nightly index page for a history of nights (:mod:`recoil_uq.nightly`)."""
    nights = sorted(history.get("nights", []), key=lambda n: n.get("date", ""), reverse=True)
    headline_keys: dict[tuple[str, str], str] = {}
    for night in nights:
        for study, record in night.get("studies", {}).items():
            for key, figure in record.get("figures", {}).items():
                if figure.get("headline"):
                    headline_keys.setdefault((study, key), figure.get("label", key))
    columns = [f"{study}: {label}" for (study, _), label in headline_keys.items()]
    drifted = {
        (night["date"], flag.get("study"), flag.get("figure"))
        for night in nights
        for flag in night.get("drift", [])
    }
    rows = []
    for night in nights:
        row = [Cell(night["date"], sort=night["date"], cls="nowrap")]
        flags = night.get("drift", [])
        row.append(
            Cell(
                f"{len(flags)} flag{'s' if len(flags) != 1 else ''}" if flags else "none",
                sort=str(len(flags)),
                cls="bad" if flags else "ok",
            )
        )
        for study, key in headline_keys:
            record = night.get("studies", {}).get(study, {})
            figure = record.get("figures", {}).get(key)
            cls = "bad" if (night["date"], study, key) in drifted else ""
            if figure is None:
                row.append(Cell("–", sort="", cls="na"))
            elif isinstance(figure.get("value"), list):
                row.append(Cell(" > ".join(figure["value"][:3]), cls=cls))
            else:
                cell = number_cell(figure.get("value"), 4, figure.get("unit", ""))
                row.append(Cell(cell.text, cell.sort, f"num {cls}".strip()))
        rows.append(tuple(row))
    overview = Table(
        "Key figures per night (a red cell moved beyond its tolerance)",
        ("night", "drift", *columns),
        tuple(rows),
        id="key-figures",
    )
    env = environment()
    return env.get_template("index.html.j2").render(
        title="recoil_uq nightly runs",
        nights=nights,
        overview=overview,
        version=__version__,
        created=store.utc_timestamp(),
        latest=nights[0] if nights else None,
    )
