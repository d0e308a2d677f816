"""Counts in words, for every message SIMS writes."""
from __future__ import annotations


def plural(n: int, word: str) -> str:
    """'1 photo', '9 photos'."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"
