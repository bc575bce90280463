"""Writing run results: CSV time series and JSON documents."""
import csv
import json
import math
from pathlib import Path

from hfuzzy_nav.core.errors import HfuzzyError


def _clean(value):
    """JSON has no NaN: write null instead."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def write_json(path, data, compact=False):
    """`data` as JSON (NaN and inf as null); compact: on one line, for files of many rows."""
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        text = (json.dumps(_clean(data), separators=(',', ':')) if compact
                else json.dumps(_clean(data), indent=2))
        Path(path).write_text(text + '\n')
    except OSError as exc:
        raise HfuzzyError(f'{path}: cannot write: {exc.strerror}') from None


def write_text(path, text):
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(text)
    except OSError as exc:
        raise HfuzzyError(f'{path}: cannot write: {exc.strerror}') from None


def write_csv(path, columns, rows):
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        with open(path, 'w', newline='') as fh:
            writer = csv.writer(fh)
            writer.writerow(columns)
            for row in rows:
                writer.writerow([f'{v:.9g}' for v in row])
    except OSError as exc:
        raise HfuzzyError(f'{path}: cannot write: {exc.strerror}') from None
