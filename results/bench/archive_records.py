"""The records of a sweep archive in any of its forms (orchestrator/src/archive/files.rs): the
folder of `sweep report` (index.jsonl and gzipped parts, each checked by its SHA-256), or a JSON
Lines file, plain or gzipped (`sweep export`). Shared by the bench scripts that read the grid's
results without a database.
"""
import gzip
import hashlib
import json
import os


def _lines(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    return data.decode("utf-8").splitlines()


def records(path="results/paper/archive"):
    """Yields every record (a dict); part records are replaced by the job records they name."""
    folder = path if os.path.isdir(path) else os.path.dirname(path) or "."
    index = os.path.join(path, "index.jsonl") if os.path.isdir(path) else path
    for line in _lines(index):
        if not line.strip():
            continue
        o = json.loads(line)
        if o["record"] != "part":
            yield o
            continue
        text = gzip.decompress(open(os.path.join(folder, o["file"]), "rb").read()).decode("utf-8")
        assert hashlib.sha256(text.encode("utf-8")).hexdigest() == o["sha256"], o["file"]
        for part_line in text.splitlines():
            if part_line.strip():
                yield json.loads(part_line)
