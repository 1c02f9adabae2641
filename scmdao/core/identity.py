"""The identity of a case, as recorded with its runs (no OpenMDAO import: cheap to load)."""

import hashlib
import json
from dataclasses import asdict


def case_hash(case):
    """
    The sha256 of a case's content (everything but its source path), as recorded with its runs.

    Parameters
    ----------
    case : Case
        The case.

    Returns
    -------
    str
        64 hex digits.
    """
    data = asdict(case)
    data.pop('source', None)
    text = json.dumps(data, sort_keys=True, default=repr, separators=(',', ':'))
    return hashlib.sha256(text.encode()).hexdigest()
