"""A study's directory: the spec it runs and one JSON line per finished case and trial.

``DIR/trials.jsonl`` is written (and flushed) as each case finishes, so that an interrupted
study keeps what it finished and ``--resume`` runs only the rest; ``DIR/spec.yaml`` is the spec
text, which a resumed study must equal. A line is a sweep's point, a tune's trial (reduced
over its conditions) or a tune's case (``"kind": "case"``: one trial at one condition); the
key of a record is its trial, with ``@condition`` for a case.
"""
from __future__ import annotations

import json
import math
from pathlib import Path


class StoreError(RuntimeError):
    """A directory that holds another study, or a resume without one."""


class Store:
    @staticmethod
    def check(out: Path, spec_text: str, resume: bool) -> None:
        """StoreError unless ``out`` can take this study (new, or the same one resumed)."""
        out = Path(out)
        spec_path = out / "spec.yaml"
        if resume:
            if not spec_path.is_file():
                raise StoreError(f"--resume: {out} holds no study (no spec.yaml)")
            if spec_path.read_text() != spec_text:
                raise StoreError(f"--resume: {spec_path} differs from the spec given (and "
                                 "--trials); resume with the same or choose another --out")
        elif spec_path.exists() or (out / "trials.jsonl").exists():
            raise StoreError(f"{out} holds a study already: --resume it or choose another --out")

    def __init__(self, out: Path, spec_text: str, resume: bool):
        self.out = Path(out)
        self.path = self.out / "trials.jsonl"
        spec_path = self.out / "spec.yaml"
        self.check(self.out, spec_text, resume)
        self.out.mkdir(parents=True, exist_ok=True)
        spec_path.write_text(spec_text)
        self.records: dict[str, dict] = {}
        if self.path.is_file():
            text = self.path.read_text()
            whole = text[: text.rfind("\n") + 1]
            if whole != text:  # a last line cut by a kill: that case runs again
                with self.path.open("r+") as f:
                    f.truncate(len(whole.encode()))
            for line in whole.splitlines():
                if line.strip():
                    record = json.loads(line)
                    self.records[self.key(record)] = record
        self._file = self.path.open("a")

    @staticmethod
    def key(record: dict) -> str:
        trial = str(record["trial"])
        return f"{trial}@{record['condition']}" if record.get("kind") == "case" else trial

    def get(self, record: dict):
        """The stored record of ``record``'s key, or None."""
        return self.records.get(self.key(record))

    def add(self, record: dict) -> None:
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                 for k, v in record.items() if k != "log"}
        self.records[self.key(clean)] = clean
        self._file.write(json.dumps(clean) + "\n")
        self._file.flush()

    def trials(self) -> dict:
        """The records that are not a tune's cases, by key."""
        return {k: r for k, r in self.records.items() if r.get("kind") != "case"}

    def __contains__(self, trial) -> bool:
        return str(trial) in self.records

    def close(self) -> None:
        self._file.close()
