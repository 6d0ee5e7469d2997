"""Write the generated field reference into docs/vehicle-format.md (between the markers)."""

from pathlib import Path

from urblc.schema.reference import reference

DOC = Path(__file__).resolve().parents[1] / "docs" / "vehicle-format.md"
BEGIN = "<!-- BEGIN GENERATED: tools/make_format_doc.py -->"
END = "<!-- END GENERATED -->"


def render(text: str) -> str:
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n\n{reference()}\n{END}{tail}"


if __name__ == "__main__":
    DOC.write_text(render(DOC.read_text()))
    print(f"wrote {DOC}")
