"""Rewrites the settings table in README.md from sims_core.settings (names, defaults,
units, ranges, meanings), between the settings:begin and settings:end markers.

    .venv/bin/python scripts/settings_table.py
"""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core.settings import THESIS, describe  # noqa: E402

BEGIN, END = "<!-- settings:begin -->", "<!-- settings:end -->"


def table() -> str:
    esc = lambda t: str(t).replace("|", "\\|")  # noqa: E731
    rows = ["| name | default | unit | range | meaning | thesis |", "|---|---|---|---|---|---|"]
    for name, default, unit, rng, doc, ref in describe():
        d = f"`{default}`" if default != "" else "(none)"
        if name in THESIS:          # SIMS's own default: the thesis's value beside it
            d += f" (thesis: `{THESIS[name]}`)"
        rows.append(f"| `{name}` | {d} | {esc(unit)} | {esc(rng)} | {esc(doc)} | {ref} |")
    return "\n".join(rows)


def main():
    path = os.path.join(ROOT, "README.md")
    text = open(path, encoding="utf-8").read()
    a, b = text.index(BEGIN) + len(BEGIN), text.index(END)
    text = text[:a] + "\n" + table() + "\n" + text[b:]
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


if __name__ == "__main__":
    main()
