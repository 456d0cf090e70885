"""Run files: load, validate against `schemas/run.schema.yaml`, fill defaults, resolve.

A run file that breaks the schema (unknown key, missing key, wrong type, impossible
value) raises `ConfigError`, whose message names each offending key, its value and what
is allowed; the CLI prints it and exits with code 2 before writing anything.

Every number must be finite: JSON Schema counts NaN and the infinities as numbers and
YAML writes them as ``.nan`` and ``.inf``, so the validator's ``number`` type is
redefined to exclude them (the message then says what range is allowed), and a walk over
the whole document (`non_finite`) refuses any that a schema left untyped. Constraints
between keys (a length against ``dp``, ``rho0`` against the density guards, ...) are
`_cross_checks`. `validate_document` applies the same validator to the campaign's
``config/config.yaml`` and plan rows (`workflow/rules/common.smk`).
"""
from __future__ import annotations

import copy
import functools
import json
import math
import numbers
from collections.abc import Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import yaml
from jsonschema import Draft202012Validator, validators

from .options import Numerics, Shifting
from .particles import Phase, PhaseTable


class ConfigError(ValueError):
    """The run file is not valid; ``problems`` lists one message per offending key."""

    def __init__(self, source: str, problems: list[str], what: str = "run file"):
        self.source = source
        self.problems = problems
        super().__init__(f"{source}: invalid {what}\n"
                         + "\n".join(f"  - {p}" for p in problems))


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


def _finite_number(checker, instance) -> bool:
    """JSON Schema's ``number`` less NaN and the infinities (which the standard admits)."""
    return (isinstance(instance, numbers.Real) and not isinstance(instance, bool)
            and math.isfinite(instance))


def _finite_integer(checker, instance) -> bool:
    """JSON Schema's ``integer`` (a float with an integral value counts), also numpy's."""
    if not _finite_number(checker, instance):
        return False
    return isinstance(instance, numbers.Integral) or float(instance).is_integer()


_Validator = _with_defaults(validators.extend(
    Draft202012Validator,
    type_checker=Draft202012Validator.TYPE_CHECKER.redefine_many(
        {"number": _finite_number, "integer": _finite_integer})))


@functools.cache
def _run_schema() -> dict:
    # parsed once per process: the campaign validates every plan row's run file at once
    return yaml.safe_load(resources.files("sph").joinpath("schemas/run.schema.yaml").read_text())


def load_schema() -> dict:
    """The run-file JSON schema (a dict; a fresh copy the caller may change)."""
    return copy.deepcopy(_run_schema())


def non_finite(obj, path: tuple = ()) -> Iterator[tuple[str, float]]:
    """``(dotted key, value)`` of every NaN or infinite number in a parsed document."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from non_finite(v, (*path, k))
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            yield from non_finite(v, (*path, i))
    elif isinstance(obj, numbers.Real) and not isinstance(obj, bool) and not math.isfinite(obj):
        yield ".".join(str(p) for p in path) or "(top level)", obj


def _num(v) -> str:
    """A bound as the schema means it: ``1e+08`` rather than ``100000000.0``."""
    return f"{v:g}" if isinstance(v, float) else str(v)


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
        names = [t] if isinstance(t, str) else t
        parts.append(" or ".join(f"finite {n}" if n in ("number", "integer") else n
                                 for n in names))
    bounds = [f"{sym} {_num(schema[key])}" for key, sym in (
        ("exclusiveMinimum", ">"), ("minimum", ">="), ("exclusiveMaximum", "<"),
        ("maximum", "<=")) if key in schema]
    if bounds:
        parts.append(" and ".join(bounds))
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


def _schema_problems(instance, schema: dict, where: tuple = ()) -> list[str]:
    """One message per schema error; ``where``: the keys above ``instance``."""
    errors = sorted(_Validator(schema).iter_errors(instance), key=lambda e: list(e.absolute_path))
    for e in errors:
        e.path.extendleft(reversed(where))
    # one 'required' error per missing key, each describing them all: keep one
    return list(dict.fromkeys(_describe(e) for e in errors))


def _non_finite_problems(instance) -> list[str]:
    return [f"key '{k}': value {v!r} is not allowed; allowed: a finite number"
            for k, v in non_finite(instance)]


def validate_document(instance, schema: dict, source: str, what: str = "document") -> dict:
    """Validate ``instance`` against ``schema`` with the run files' rules (finite numbers,
    defaults filled in, every offending key named); returns a resolved copy.

    The campaign's config and plan rows go through here (`workflow/rules/common.smk`):
    Snakemake's own ``validate`` admits NaN and infinities and stops at the first error.
    Raises `ConfigError` (its message starts ``{source}: invalid {what}``)."""
    if not isinstance(instance, dict):
        raise ConfigError(source, [f"the {what} must be a mapping, got "
                                   f"{type(instance).__name__}"], what)
    doc = copy.deepcopy(instance)
    problems = _schema_problems(doc, schema) or _non_finite_problems(doc)
    if problems:
        raise ConfigError(source, problems, what)
    return doc


def validate_plan_rows(rows: list[dict], schema: dict, source: str) -> list[dict]:
    """`validate_document` for each row of a plan table (``rows``: one dict per row, as
    ``DataFrame.to_dict("records")`` gives them); every problem names its row (counted
    from 1, the header and comments not counted) and ``run_id``. An empty cell reads as
    NaN, which is refused like ``nan`` and ``inf``. Returns the resolved rows."""
    out, problems = [], []
    for i, row in enumerate(rows, start=1):
        try:
            out.append(validate_document(row, schema, source, "plan row"))
        except ConfigError as exc:
            problems += [f"row {i} (run_id {row.get('run_id')!r}): {p}" for p in exc.problems]
    if problems:
        raise ConfigError(source, problems, "plan")
    return out


def validate(raw: dict, source: str = "run file") -> dict:
    """Validate ``raw`` and return a resolved copy with every default filled in."""
    if not isinstance(raw, dict):
        raise ConfigError(source, [f"the run file must be a mapping, got {type(raw).__name__}"])
    cfg = copy.deepcopy(raw)
    schema = _run_schema()     # read only: the validator copies each default it fills in
    problems = _schema_problems(cfg, schema)
    scene = cfg.get("scene")
    if not problems and isinstance(scene, dict):
        problems = _schema_problems(scene, schema["$defs"][scene["type"]], ("scene",))
    if not problems:
        # whatever a schema leaves untyped: no number anywhere may be NaN or infinite
        problems = _non_finite_problems(cfg)
    if not problems:
        problems += _cross_checks(cfg)
    if problems:
        raise ConfigError(source, problems)
    return cfg


# Scene keys that are lengths laid out on the particle lattice: each must span at least
# one spacing (else the lattice rounds it to nothing) and at most MAX_SPACINGS (beyond
# that the lattice's index arithmetic overflows long before memory runs out).
SCENE_LENGTHS = {
    "still_tank": ("width", "depth", "tank_height"),
    "channel": ("length", "gap"),
    "layer": ("length", "depth"),
    "dambreak": ("column_width", "column_height", "tank_length", "tank_height"),
    "flume": ("x_gate", "reservoir_length", "back_wall_height", "bed_length", "runout_length"),
}
PERIODIC_SCENES = ("channel", "layer")
MAX_SPACINGS = 1.0e8
# frames.nc holds every frame of a run: about 30 bytes per fluid particle and frame
MAX_FRAMES = 100_000


def _scene_checks(s: dict, num: dict, phases: list, slope_deg: float) -> list[str]:
    """The scene's lengths against ``dp`` and against each other (`_cross_checks`)."""
    out = []
    dp = num["dp"]
    for key in SCENE_LENGTHS[s["type"]]:
        if key not in s:
            continue
        v = abs(s[key])
        if v < dp:
            out.append(f"key 'scene.{key}': {s[key]} m is less than one particle spacing "
                       f"(numerics.dp = {dp} m); allowed: "
                       f"{f'|{key}|' if s[key] < 0 else key} >= dp")
        elif not v / dp <= MAX_SPACINGS:
            out.append(f"key 'scene.{key}': {s[key]} m is {v / dp:.3g} particle spacings "
                       f"(numerics.dp = {dp} m); allowed: at most {MAX_SPACINGS:g} spacings")
    if out:
        return out
    if s["type"] in PERIODIC_SCENES:
        # the neighbour search's minimum image needs three cells across the period
        cells = 3.0 * (2.0 + num["neighbour_skin"]) * num["h_over_dp"] * dp
        if s["length"] < cells:
            out.append(f"key 'scene.length': {s['length']} m is shorter than three neighbour "
                       f"cells of a periodic scene (3 (2 + neighbour_skin) h = {cells:.4g} m); "
                       f"allowed: length >= {cells:.4g}")
    if s["type"] == "still_tank" and s.get("tank_height", math.inf) < s["depth"]:
        out.append(f"key 'scene.tank_height': {s['tank_height']} m is below the fluid's "
                   f"depth {s['depth']} m; allowed: tank_height >= depth")
    if s["type"] == "dambreak":
        if s["column_width"] > s["tank_length"] or s["column_height"] > s["tank_height"]:
            out.append("key 'scene': the column must fit in the tank "
                       "(column_width <= tank_length, column_height <= tank_height)")
    if s["type"] == "channel" and num["c0"] != "auto" and abs(s["plate_velocity"]) >= num["c0"]:
        out.append(f"key 'scene.plate_velocity': {s['plate_velocity']} m/s is not below the "
                   f"speed of sound numerics.c0 = {num['c0']} m/s; allowed: |plate_velocity| "
                   "< c0 (a weakly compressible flow needs Mach << 1)")
    if s["type"] == "flume":
        out += _flume_checks(s, dp, phases, slope_deg)
    return out


def _flume_checks(s: dict, dp: float, phases: list, slope_deg: float) -> list[str]:
    """What `sph.scenes.flume.layout` needs of the flume's keys, on the lattice."""
    from .scenes.flume import DEFAULTS
    p = {**DEFAULTS, **s}
    out = []
    if slope_deg < 0.0:
        # the builder fills the reservoir up to its depth at the gate, the deepest point
        # only on a downhill channel: uphill it would silently lose surge material
        out.append(f"key 'gravity.slope_deg': {slope_deg} deg; a flume runs downhill: "
                   "allowed: 0 <= slope_deg < 90 for a 'flume' scene")
    lr = round(p["reservoir_length"] / dp) * dp
    tan = math.tan(math.radians(slope_deg))
    d_back = p["reservoir_area"] / lr - 0.5 * lr * tan
    if not d_back > 0.0:
        out.append(f"key 'scene.reservoir_area': {p['reservoir_area']} m2 does not reach the "
                   f"back wall at slope {slope_deg} deg (depth there {d_back:.4g} m); allowed: "
                   "reservoir_area > reservoir_length^2 tan(slope) / 2")
    elif "back_wall_height" in s and s["back_wall_height"] < d_back:
        out.append(f"key 'scene.back_wall_height': {s['back_wall_height']} m is below the "
                   f"reservoir's depth at the back wall ({d_back:.4g} m from "
                   f"scene.reservoir_area = {p['reservoir_area']} m2 over reservoir_length "
                   f"= {p['reservoir_length']} m); allowed: back_wall_height >= "
                   f"{d_back:.4g}")
    if not p["bed_depth"] / dp <= MAX_SPACINGS:
        out.append(f"key 'scene.bed_depth': {p['bed_depth']} m is {p['bed_depth'] / dp:.3g} "
                   f"particle spacings; allowed: at most {MAX_SPACINGS:g} spacings")
    elif round(p["bed_depth"] / dp) > 0 and len(phases) < 2:
        out.append(f"key 'scene.bed_depth': {p['bed_depth']} m needs a second phase (the "
                   "bed material) in 'phases'; allowed: 0, or a phases list of two")
    return out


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
        if not num["rho_min"] < ph["rho0"] < num["rho_max"]:
            # a rest density outside the guards stops the run at t = 0 ("density out of
            # range"): say so now, with the keys to change
            out.append(f"key 'phases.{i}.rho0': {ph['rho0']} kg/m3 is outside the density "
                       f"guards numerics.rho_min = {num['rho_min']}, rho_max = "
                       f"{num['rho_max']}; allowed: rho_min < rho0 < rho_max")
    sh = num["shifting"]
    if sh["spread"] and not (sh["enabled"] and sh["consistent"]):
        # spread acts on the consistent density change only: without it the key would
        # do nothing, silently
        out.append("key 'numerics.shifting.spread': true spreads the consistent density "
                   "change, which this run does not have; allowed: spread with "
                   "numerics.shifting.enabled and consistent true, or spread false")
    s = cfg["scene"]
    if num["c0"] == "auto" and s["type"] == "channel" and "expected_velocity" not in num:
        out.append("key 'numerics.c0': auto has no velocity estimate for a 'channel' scene; "
                   "allowed: a number, or auto with numerics.expected_velocity")
    out += _scene_checks(s, num, cfg["phases"], cfg["gravity"]["slope_deg"])
    t = cfg["time"]
    if t["segment_start"] > t["t_end"]:
        out.append(f"key 'time.segment_start': {t['segment_start']} is after "
                   f"time.t_end = {t['t_end']}")
    frames = t["t_end"] / t["output_interval"]
    if frames > MAX_FRAMES:
        out.append(f"key 'time.output_interval': {t['output_interval']} s gives {frames:.3g} "
                   f"frames over time.t_end = {t['t_end']} s; allowed: at most {MAX_FRAMES} "
                   f"frames (output_interval >= t_end / {MAX_FRAMES})")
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
