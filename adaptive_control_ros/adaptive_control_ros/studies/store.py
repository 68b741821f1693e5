"""A study's directory: the spec it runs and one JSON line per finished trial.

``DIR/trials.jsonl`` is written (and flushed) as each trial finishes, so that an interrupted
study keeps what it finished and ``--resume`` runs only the rest; ``DIR/spec.yaml`` is the spec
text, which a resumed study must equal.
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
            for line in self.path.read_text().splitlines():
                if line.strip():
                    try:
                        record = json.loads(line)
                    except json.JSONDecodeError:
                        continue  # a line cut by a kill: that trial runs again
                    self.records[str(record["trial"])] = record
        self._file = self.path.open("a")

    def add(self, record: dict) -> None:
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                 for k, v in record.items() if k != "log"}
        self.records[str(record["trial"])] = clean
        self._file.write(json.dumps(clean) + "\n")
        self._file.flush()

    def __contains__(self, trial) -> bool:
        return str(trial) in self.records

    def close(self) -> None:
        self._file.close()
