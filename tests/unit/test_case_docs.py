"""docs/cases.md shows the fields the case models have (its tables are generated)."""

from pathlib import Path

from sphframe_plugins.scenes.case import docs
from sphframe_plugins.scenes.case.models import PART_MODELS

PAGE = Path(__file__).resolve().parents[2] / "docs" / "cases.md"


def test_the_page_has_the_generated_tables():
    text = PAGE.read_text()
    assert docs.replace_block(text, docs.tables()) == text, (
        "docs/cases.md differs from the models: run "
        "python -m sphframe_plugins.scenes.case.docs --write docs/cases.md"
    )


def test_every_part_kind_and_field_is_in_the_tables():
    out = docs.tables()
    for model in PART_MODELS:
        assert f"### `{model.model_fields['kind'].default}`" in out
        for name in model.model_fields:
            if name != "kind":
                assert f"| `{name}` |" in out
