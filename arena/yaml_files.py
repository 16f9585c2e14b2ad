"""Reading the project's YAML files (version files, realism profiles, ATACOM and training configs, schedules).

Every reader reports a missing file and a syntax error the same way, in one line that names what the file is.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


def read_yaml(path: str | Path, what: str, error: type[Exception] = ValueError) -> Any:
    """The YAML document at ``path`` (None for an empty file). ``error(...)`` is raised, naming ``what`` (e.g.
    "agent version") and the path, if the file cannot be read or is not valid YAML."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else "syntax error"
        raise error(f"malformed YAML in {what} {path}: {first}") from None
