"""The identified-LIP file (written by `python -m sim3d.identify`, read here): plain JSON, no MuJoCo needed.

A file holds, besides the fit's report (read by people, not by this code), the key `lip_params`: the fields of
`lipctl.params.LipParams` (`LipParams.to_dict`), and `robot`, `format`. `read_lip_file` checks them and returns the
parameters with what a policy's metadata records about where they came from (`lip_source`): the file's name and
the SHA-256 of its bytes, so that a table can be traced to the exact identification it was trained on.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

from lipctl.params import LipParams

LIP_FILE_FORMAT = "biped-feet identified LIP, version 1"
# where the identification files the shipped *_identified tables were trained on live, one <robot>.json each
# (tools/train_all.py's default --lip-params-dir; the controller can read a robot's identified pivot span there)
SHIPPED_LIP_DIR = Path(__file__).resolve().parent / "policies" / "identified_lip"
PAPER_SOURCE = "paper"  # a policy's lip_source when it was trained on the paper's LIP (lipctl.params presets)


class LipFileError(ValueError):
    """An identified-LIP file that cannot be used; the message starts with the file name."""


@dataclass(frozen=True)
class IdentifiedLip:
    params: LipParams
    robot: str
    path: Path
    sha256: str  # of the file's bytes

    @property
    def source(self) -> str:
        """What a policy trained on it records as its lip_source: 'identified <file name> sha256:<hex>'."""
        return f"identified {self.path.name} sha256:{self.sha256}"


def shipped_lip_path(robot: str) -> Path:
    """The shipped identification file of a robot (it may not exist yet)."""
    return SHIPPED_LIP_DIR / f"{robot}.json"


def read_lip_file(path: str | os.PathLike, robot: str | None = None) -> IdentifiedLip:
    """Read and check an identified-LIP file; `robot`, if given, must be the file's. LipFileError naming the file."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise LipFileError(f"{path}: cannot read ({e.strerror or e})") from None
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise LipFileError(f"{path}: not JSON ({e})") from None
    if not isinstance(doc, dict) or doc.get("format") != LIP_FILE_FORMAT:
        raise LipFileError(f"{path}: not an identified-LIP file (format must be {LIP_FILE_FORMAT!r}; "
                           "write one with python -m sim3d.identify)")
    if not isinstance(doc.get("lip_params"), dict) or not isinstance(doc.get("robot"), str):
        raise LipFileError(f"{path}: missing 'lip_params' or 'robot'")
    try:
        params = LipParams.from_dict(doc["lip_params"])
    except (TypeError, ValueError) as e:
        raise LipFileError(f"{path}: bad lip_params ({e})") from None
    if robot is not None and doc["robot"] != robot:
        raise LipFileError(f"{path}: identified on robot {doc['robot']!r}, asked for {robot!r}")
    return IdentifiedLip(params, doc["robot"], path, hashlib.sha256(raw).hexdigest())
