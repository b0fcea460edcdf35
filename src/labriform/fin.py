"""The fin's own dynamics beyond eq 17: strip added mass, the full rigid-fin inertia and the
segmented flexible fin (DESIGN §7 items 2-4). Under construction (issue 10)."""

from __future__ import annotations

__all__: list[str] = []
