"""Run files: load, validate against `schemas/run.schema.yaml`, fill defaults, resolve.

A run file that breaks the schema (unknown key, missing key, wrong type, impossible
value) raises `ConfigError`, whose message names each offending key, its value and what
is allowed; the CLI prints it and exits with code 2 before writing anything.
"""
from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import yaml
from jsonschema import Draft202012Validator, validators

from .options import Numerics, Shifting
from .particles import Phase, PhaseTable


class ConfigError(ValueError):
    """The run file is not valid; ``problems`` lists one message per offending key."""

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = problems
        super().__init__(f"{source}: invalid run file\n" + "\n".join(f"  - {p}" for p in problems))


def _with_defaults(cls):
    """A validator class that fills in ``default`` values as it validates (jsonschema FAQ)."""
    validate_properties = cls.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for key, sub in properties.items():
                if isinstance(sub, dict) and "default" in sub:
                    instance.setdefault(key, copy.deepcopy(sub["default"]))
        yield from validate_properties(validator, properties, instance, schema)

    return validators.extend(cls, {"properties": set_defaults})


_Validator = _with_defaults(Draft202012Validator)


def load_schema() -> dict:
    """The run-file JSON schema (a dict)."""
    text = resources.files("sph").joinpath("schemas/run.schema.yaml").read_text()
    return yaml.safe_load(text)


def _allowed(schema: dict) -> str:
    """A short human description of what a sub-schema allows."""
    if "enum" in schema:
        return "one of " + ", ".join(repr(v) for v in schema["enum"])
    if "const" in schema:
        return repr(schema["const"])
    if "oneOf" in schema:
        return " or ".join(_allowed(s) for s in schema["oneOf"])
    parts = []
    t = schema.get("type")
    if t:
        parts.append(t if isinstance(t, str) else " or ".join(t))
    for key, sym in (("exclusiveMinimum", ">"), ("minimum", ">="),
                     ("exclusiveMaximum", "<"), ("maximum", "<=")):
        if key in schema:
            parts.append(f"{sym} {schema[key]}")
    if schema.get("type") == "object" and "properties" in schema:
        parts.append("keys: " + ", ".join(schema["properties"]))
    return " ".join(parts) or "see the schema"


def _describe(err) -> str:
    path = ".".join(str(p) for p in err.absolute_path) or "(top level)"
    if err.validator == "additionalProperties":
        extra = sorted(set(err.instance) - set(err.schema.get("properties", {})))
        allowed = ", ".join(err.schema.get("properties", {}))
        where = "" if path == "(top level)" else f" in '{path}'"
        return f"unknown key(s) {', '.join(repr(e) for e in extra)}{where}; allowed: {allowed}"
    if err.validator == "required":
        missing = [k for k in err.validator_value if k not in err.instance]
        where = "" if path == "(top level)" else f" in '{path}'"
        return (f"missing key(s) {', '.join(repr(m) for m in missing)}{where} "
                f"({'; '.join(_allowed(err.schema['properties'][m]) for m in missing)})")
    return f"key '{path}': value {err.instance!r} is not allowed; allowed: {_allowed(err.schema)}"


def validate(raw: dict, source: str = "run file") -> dict:
    """Validate ``raw`` and return a resolved copy with every default filled in."""
    if not isinstance(raw, dict):
        raise ConfigError(source, [f"the run file must be a mapping, got {type(raw).__name__}"])
    cfg = copy.deepcopy(raw)
    schema = load_schema()
    errors = sorted(_Validator(schema).iter_errors(cfg), key=lambda e: list(e.absolute_path))
    problems = [_describe(e) for e in errors]
    scene = cfg.get("scene")
    if not problems and isinstance(scene, dict):
        sub = dict(schema["$defs"][scene["type"]])
        errs = _Validator(sub).iter_errors(scene)
        for e in sorted(errs, key=lambda e: list(e.absolute_path)):
            e.path.appendleft("scene")
            problems.append(_describe(e))
    if not problems:
        problems += _cross_checks(cfg)
    if problems:
        raise ConfigError(source, problems)
    return cfg


def _cross_checks(cfg: dict) -> list[str]:
    """Constraints between keys that a JSON schema cannot express."""
    out = []
    num = cfg["numerics"]
    if num["rho_min"] >= num["rho_max"]:
        out.append(f"key 'numerics.rho_min': {num['rho_min']} must be below "
                   f"numerics.rho_max = {num['rho_max']}")
    for i, ph in enumerate(cfg["phases"]):
        if ph["n"] == 1 and ph["tau_y"] == 0 and ph["mu_reg"] < ph["k"]:
            out.append(f"key 'phases.{i}.mu_reg': {ph['mu_reg']} caps a Newtonian "
                       f"viscosity k = {ph['k']}; allowed: mu_reg >= k")
    s = cfg["scene"]
    if num["c0"] == "auto" and s["type"] == "channel" and "expected_velocity" not in num:
        out.append("key 'numerics.c0': auto has no velocity estimate for a 'channel' scene; "
                   "allowed: a number, or auto with numerics.expected_velocity")
    if s["type"] == "dambreak":
        if s["column_width"] > s["tank_length"] or s["column_height"] > s["tank_height"]:
            out.append("key 'scene': the column must fit in the tank "
                       "(column_width <= tank_length, column_height <= tank_height)")
    t = cfg["time"]
    if t["segment_start"] > t["t_end"]:
        out.append(f"key 'time.segment_start': {t['segment_start']} is after "
                   f"time.t_end = {t['t_end']}")
    return out


def _read_yaml(path: Path, source: str):
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(source, [f"not valid YAML: {exc}"]) from None
    except OSError as exc:
        raise ConfigError(source, [f"cannot read {path}: {exc.strerror}"]) from None


def merge(base: dict, over: dict) -> dict:
    """Deep merge of mappings: ``over`` wins; lists and scalars are replaced whole."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) \
            else copy.deepcopy(v)
    return out


def load(path: str | Path) -> dict:
    """Read and validate a YAML run file; returns the resolved configuration.

    A top-level ``preset: FILE`` (a path relative to the run file) is read first and
    the run file merged over it (`merge`); the resolved configuration keeps the
    preset's path under ``preset`` and its values in place."""
    path = Path(path)
    raw = _read_yaml(path, str(path))
    if isinstance(raw, dict) and "preset" in raw:
        preset_path = (path.parent / str(raw["preset"])).resolve()
        preset = _read_yaml(preset_path, f"{path}: preset")
        if not isinstance(preset, dict) or "preset" in preset:
            raise ConfigError(str(path), [f"key 'preset': {raw['preset']!r} must name a "
                                          "mapping of run-file keys (no nested preset)"])
        raw = merge(preset, raw)
        raw["preset"] = str(raw["preset"])
    return validate(raw, str(path))


@dataclass(frozen=True)
class Run:
    """A resolved run: the configuration dict and the objects built from it."""

    config: dict
    phases: PhaseTable
    numerics: Numerics

    @classmethod
    def from_config(cls, cfg: dict) -> Run:
        phases = PhaseTable([Phase(**p) for p in cfg["phases"]])
        n = dict(cfg["numerics"])
        n["shifting"] = Shifting(**n["shifting"])
        # c0: auto is resolved from the scene (`sph.soundspeed.resolve`); NaN until then
        n["c0"] = math.nan if n["c0"] == "auto" else float(n["c0"])
        n.update(g=cfg["gravity"]["g"], slope_deg=cfg["gravity"]["slope_deg"])
        return cls(cfg, phases, Numerics(**n))

    def to_json(self) -> str:
        return json.dumps(self.config, sort_keys=True)
