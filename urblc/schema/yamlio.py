"""Safe YAML loading that remembers the line of every mapping key and sequence item.

``load_yaml`` returns plain dicts/lists plus a ``LineMap`` from key paths to line numbers,
so that validation errors found later (by pydantic or by the compiler) can point at the
line a user must edit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from urblc.errors import SpecError

KeyPath = tuple[str | int, ...]


@dataclass
class LineMap:
    """Line numbers (1-based) of every key path seen while loading a YAML file."""

    path: Path
    lines: dict[KeyPath, int] = field(default_factory=dict)

    def line_of(self, loc: Sequence[str | int]) -> int | None:
        """Line of the deepest known prefix of ``loc``."""
        loc = tuple(loc)
        while loc:
            if loc in self.lines:
                return self.lines[loc]
            loc = loc[:-1]
        return self.lines.get((), None)

    def error(self, loc: Sequence[str | int], message: str) -> SpecError:
        """A ``SpecError`` pointing at ``loc`` in this file."""
        return SpecError(self.path, dotted(loc), message, self.line_of(loc))


def dotted(loc: Sequence[str | int]) -> str:
    """``('thrusters', 't1', 'axis', 0)`` -> ``thrusters.t1.axis[0]``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


class _LineLoader(yaml.SafeLoader):
    """SafeLoader that records node lines; rejects duplicate keys."""


_COLLECTION_TAGS = {"tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"}


def _construct_tree(
    loader: _LineLoader, node: yaml.Node, loc: KeyPath, lines: dict, active: frozenset = frozenset()
) -> Any:
    lines.setdefault(loc, node.start_mark.line + 1)
    if id(node) in active:
        raise SpecError(
            loader.name, dotted(loc), "a YAML alias refers to itself", node.start_mark.line + 1
        )
    if isinstance(node, yaml.MappingNode | yaml.SequenceNode):
        active = active | {id(node)}
    if isinstance(node, yaml.MappingNode | yaml.SequenceNode) and node.tag not in _COLLECTION_TAGS:
        raise SpecError(
            loader.name,
            None,
            f"invalid YAML: could not determine a constructor for the tag '{node.tag}'",
            node.start_mark.line + 1,
        )
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if not isinstance(key, str | int | float | bool):
                raise SpecError(
                    loader.name,
                    None,
                    "mapping keys must be plain names",
                    key_node.start_mark.line + 1,
                )
            skey = str(key)
            if skey in out:
                raise SpecError(
                    loader.name,
                    dotted((*loc, skey)),
                    "duplicate key",
                    key_node.start_mark.line + 1,
                )
            lines[(*loc, skey)] = key_node.start_mark.line + 1
            out[skey] = _construct_tree(loader, value_node, (*loc, skey), lines, active)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [
            _construct_tree(loader, item, (*loc, i), lines, active)
            for i, item in enumerate(node.value)
        ]
    return loader.construct_object(node, deep=True)


def load_yaml(path: Path) -> tuple[Any, LineMap]:
    """Load one YAML document safely; errors become one-line ``SpecError``s."""
    path = Path(path)
    text = read_text(path)
    lines: dict[KeyPath, int] = {}
    try:
        loader = _LineLoader(text)
    except yaml.reader.ReaderError as err:
        raise _reader_error(path, text, err) from None
    loader.name = str(path)
    try:
        node = loader.get_single_node()
        if node is None:
            raise SpecError(path, None, "the file is empty (no YAML content)")
        data = _construct_tree(loader, node, (), lines)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        problem_text = err.problem or ""
        if err.context_mark is not None and (
            "end of stream" in problem_text or "stream end" in problem_text
        ):
            mark = err.context_mark  # e.g. an unclosed quote or bracket: where it opens
        line = mark.line + 1 if mark is not None else None
        problem = err.problem or "invalid YAML"
        if err.context:
            problem = f"{err.context}, {problem}"
        raise SpecError(path, None, f"invalid YAML: {problem}", line) from None
    except yaml.reader.ReaderError as err:
        raise _reader_error(path, text, err) from None
    except yaml.YAMLError as err:
        detail = " ".join(str(err).split())
        raise SpecError(path, None, f"invalid YAML: {detail}") from None
    finally:
        loader.dispose()
    return data, LineMap(path, lines)


def _reader_error(path: Path, text: str, err: yaml.reader.ReaderError) -> SpecError:
    line = text[: err.position].count("\n") + 1
    char = err.character if isinstance(err.character, str) else chr(err.character)
    return SpecError(path, None, f"invalid YAML: control character {char!r} is not allowed", line)


def read_text(path: Path) -> str:
    """A UTF-8 text file; a bad byte is reported with its line and offset."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise SpecError(path, None, "file not found") from None
    except OSError as err:
        raise SpecError(path, None, f"cannot read file ({err.strerror or err})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise SpecError(
            path,
            None,
            f"not UTF-8 text: byte 0x{raw[err.start]:02x} at offset {err.start} cannot be decoded",
            line,
        ) from None


def clean_loc(data: Any, loc: Sequence[str | int]) -> KeyPath:
    """Drop pydantic's internal parts (union branch names) from an error location."""
    out: list[str | int] = []
    cur = data
    for i, part in enumerate(loc):
        if isinstance(cur, dict) and part in cur:
            cur = cur[part]
            out.append(part)
        elif isinstance(cur, list) and isinstance(part, int) and 0 <= part < len(cur):
            cur = cur[part]
            out.append(part)
        elif isinstance(cur, dict) and isinstance(part, str) and i == len(loc) - 1:
            out.append(part)  # a missing or unknown key
    return tuple(out)


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def validate(
    model: type[BaseModel],
    data: Any,
    lines: LineMap,
    loc: KeyPath = (),
    more_keys: dict[KeyPath, list[str]] | None = None,
) -> Any:
    """Validate ``data`` with a pydantic model; the first error becomes a ``SpecError``.

    ``more_keys``: keys that other schemas own at a location (force models' keys in
    ``water``, say), listed with the valid keys when an unknown one is met there.
    """
    try:
        return model.model_validate(data)
    except ValidationError as err:
        first = err.errors(include_url=False)[0]
        eloc = (*loc, *clean_loc(data, first["loc"]))
        kind = first["type"]
        if kind == "extra_forbidden":
            parent = model
            for part in first["loc"][:-1]:
                parent = _field_model(parent, part) or parent
            names = set(parent.model_fields) if parent is not None else set()
            names.update((more_keys or {}).get(tuple(eloc[:-1]), ()))
            valid = ", ".join(sorted(names))
            msg = f"unknown key; valid keys here are: {valid}"
        elif kind == "missing":
            msg = "required key is missing"
        elif kind == "model_type" or kind == "dict_type":
            msg = f"expected a mapping, got {_describe(first.get('input'))}"
        else:
            detail = first["msg"]
            if detail.startswith("Value error, "):
                detail = detail[len("Value error, ") :]
            given = first.get("input")
            # a check across an entry's fields says what is wrong; no need to echo the entry
            msg = detail if isinstance(given, dict) else f"{detail} (got {_describe(given)})"
        raise lines.error(eloc, msg) from None


def _field_model(model: type[BaseModel] | None, part: str | int) -> type[BaseModel] | None:
    """The sub-model a field of ``model`` holds (for listing its valid keys)."""
    if model is None or isinstance(part, int) or part not in model.model_fields:
        return None
    ann = model.model_fields[part].annotation
    for candidate in (ann, *getattr(ann, "__args__", ())):
        if isinstance(candidate, type) and issubclass(candidate, BaseModel):
            return candidate
        for inner in getattr(candidate, "__args__", ()):
            if isinstance(inner, type) and issubclass(inner, BaseModel):
                return inner
    return None
