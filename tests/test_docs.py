"""The format reference in docs/ is generated from the schema and must be up to date."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_vehicle_format_reference_is_current():
    spec = importlib.util.spec_from_file_location("make_doc", ROOT / "tools" / "make_format_doc.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = module.DOC.read_text()
    assert module.render(text) == text, "run: python tools/make_format_doc.py"


def test_every_field_has_a_description_with_a_unit_or_a_meaning():
    from urblc.schema.reference import SECTIONS

    for _, model in SECTIONS:
        for name, field in model.model_fields.items():
            assert field.description, f"{model.__name__}.{name} has no description"
