"""The layering is written once, in docs/internals/layers.md; its table must give every room the rank
tests/unit/test_layers.py enforces on the source."""

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_docs_layer_table_is_the_tests_ranks():
    spec = importlib.util.spec_from_file_location("layers_rank", ROOT / "tests" / "unit" / "test_layers.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = (ROOT / "docs" / "internals" / "layers.md").read_text()
    table = text[text.index("<!-- layers:begin -->") : text.index("<!-- layers:end -->")]
    rows = re.findall(r"^\| `([^`]+)` \| ([0-9.]+) \|", table, re.M)
    docs = {room: float(rank) for room, rank in rows}
    assert docs == {room: float(rank) for room, rank in module.RANK.items()}


def test_every_room_of_the_package_is_in_the_table():
    text = (ROOT / "docs" / "internals" / "layers.md").read_text()
    listed = set(re.findall(r"^\| `([^`]+)` \|", text, re.M))
    package = ROOT / "casadi_pm"
    rooms = {p.stem for p in package.glob("*.py")} | {p.name for p in package.iterdir() if (p / "__init__.py").exists()}
    assert rooms <= listed, sorted(rooms - listed)
