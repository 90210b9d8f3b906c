"""Read and validate an experiment file, turning every problem into one ConfigError line."""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError

from ..errors import ConfigError
from .experiment import Experiment, experiment_model


def _loc(loc) -> str:
    parts = []
    prev = None
    for p in loc:
        if isinstance(p, int):
            parts.append(f"[{p}]")
        else:
            # pydantic puts the discriminator tag of a union member in the location, right
            # after the union field ("vehicle", "road"); elsewhere a name like "step" is a key
            if prev in ("vehicle", "road") and p in _tags():
                prev = p
                continue
            parts.append(("." if parts else "") + str(p))
        prev = p
    return "".join(parts)


def _tags() -> set[str]:
    """Discriminator tags of the unions (registered vehicle types, road profiles)."""
    from ..physics.road import PROFILES
    from ..vehicles import VEHICLES

    return set(VEHICLES) | set(PROFILES) | {"csv"}


def _message(err: dict) -> str:
    kind = err.get("type", "")
    ctx = err.get("ctx") or {}
    if kind in ("extra_forbidden", "unexpected_keyword_argument"):
        return "unknown key"
    if kind == "missing":
        return "required value missing"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=",
              "less_than": "<", "less_than_equal": "<="}[kind]
        bound = next(iter(ctx.values())) if ctx else "?"
        return f"must be {op} {bound}, got {err.get('input')!r}"
    if kind == "union_tag_invalid":
        return f"unknown type {ctx.get('tag')!r}; allowed: {ctx.get('expected_tags')}"
    if kind == "literal_error":
        return f"got {err.get('input')!r}; allowed: {ctx.get('expected')}"
    msg = err.get("msg", "invalid value")
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    return f"{msg} (got {err.get('input')!r})" if kind.endswith("_type") else msg


def describe_error(exc: ValidationError) -> tuple[str, str]:
    """``(dotted key, message)`` of the first error of a pydantic ValidationError."""
    err = exc.errors()[0]
    return _loc(err["loc"]), _message(err)


def validate_experiment(data, source: str = "<experiment>") -> Experiment:
    """Validate a mapping as an :class:`Experiment`; raise :class:`ConfigError` on the first
    problem, naming ``source`` and the dotted key."""
    if not isinstance(data, dict):
        raise ConfigError("top level must be a mapping of sections", source)
    try:
        # base_dir: files an experiment names (a road profile CSV) are relative to it
        exp = experiment_model().model_validate(
            data, context={"base_dir": str(Path(source).parent)})
    except ValidationError as exc:
        where, msg = describe_error(exc)
        raise ConfigError(msg, source, where or None) from None
    exp = exp.model_copy(update={"source": source})
    if exp.name is None:
        exp = exp.model_copy(update={"name": Path(source).stem})
    from ..scenario import check_sections

    check_sections(exp)  # the sections against each other (raises ConfigError)
    return exp


def load_experiment(path) -> Experiment:
    """Load and validate the experiment file at ``path``.

    Raises
    ------
    ConfigError
        File missing or unreadable, malformed YAML, unknown key, wrong type, missing or
        non-physical value: the message names the file and the key.
    """
    p = Path(path)
    src = str(path)
    if not p.is_file():
        raise ConfigError("experiment file not found", src)
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else None
        problem = getattr(exc, "problem", None) or "malformed YAML"
        raise ConfigError(f"malformed YAML: {problem}", src, where) from None
    except OSError as exc:
        raise ConfigError(f"cannot read file: {exc.strerror}", src) from None
    return validate_experiment(data if data is not None else {}, src)
