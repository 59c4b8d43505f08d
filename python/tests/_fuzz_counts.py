"""The counts the fuzz tests keep (``scripts/fuzz.sh`` sets ``FUZZ_COUNTS_FILE``)."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping


def write_counts(test: str, counts: Mapping[str, int]) -> None:
    """Appends ``counts`` as one JSON line ``{"test": test, ...}`` to ``$FUZZ_COUNTS_FILE``, if
    it is set."""
    path = os.environ.get("FUZZ_COUNTS_FILE")
    if path:
        with open(path, "a", encoding="utf-8") as f:
            f.write(json.dumps({"test": test, **counts}) + "\n")
