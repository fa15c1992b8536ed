"""The extras say what they install: pyproject, vqtam._extras, the message, the README table."""

import re
import tomllib
from pathlib import Path

import pytest

from vqtam import _extras

ROOT = Path(__file__).resolve().parents[1]


def _pyproject_names(extra: str) -> set[str]:
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    out = set()
    for req in extras[extra]:
        name = re.split(r"[<>=!\[ ]", req, maxsplit=1)[0].strip().lower()
        if name == "vqtam":
            out |= _pyproject_names(req[req.index("[") + 1 : req.index("]")])
        else:
            out.add(name)
    return out


@pytest.mark.parametrize("extra", sorted(_extras.EXTRAS))
def test_extras_list_every_package_pyproject_installs(extra):
    listed = {dist.lower() for _, dist in _extras.packages(extra)}
    assert listed == _pyproject_names(extra)


@pytest.mark.parametrize("extra", sorted(_extras.EXTRAS))
def test_readme_table_names_every_package_of_each_extra(extra):
    text = (ROOT / "README.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith(f"| `{extra}` |"))
    brings = row.split("|")[2].lower()
    own = {dist.lower() for _, dist in _extras.EXTRAS[extra]}
    missing = {d for d in own if d.split("-")[0] not in brings}
    assert not missing, (extra, missing)


def test_missing_extra_message_lists_what_the_extra_brings(monkeypatch):
    monkeypatch.setattr(_extras, "_installed", lambda module: module != "mujoco")
    with pytest.raises(_extras.MissingExtra) as info:
        _extras.require("robot", "vqtam reproduce")
    message = str(info.value)
    assert "(mujoco not installed;" in message
    for _, dist in _extras.packages("robot"):
        assert dist in message
    assert message.endswith("pip install 'vqtam[robot]'")
