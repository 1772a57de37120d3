"""The scenario file's optional ``background`` section: SUMO's own traffic around the host, as named
densities of SUMO flows (:mod:`hmp.sumo.background_traffic` holds the data types; docs/scenario.md the format)::

    background:
      warmup_s: 40.0              # SUMO runs the flows this long before each episode starts
      spawn_clearance_m: 30.0     # background vehicles this close to a bridge vehicle's start are removed
      vtypes:                     # SUMO vehicle types; every field but the model is optional
        car: {car_follow_model: Krauss, sigma: 0.5, speed_factor: 1.0, speed_dev: 0.1, max_speed_mps: 12.0}
      densities:                  # `none` (no flows) is always there: the paper's scenario, the default
        light:
          - {route: [N2C, C2S], vtype: car, vehs_per_hour: 150}
          - {route: [E2C, C2W], vtype: car, probability_per_s: 0.02}

A flow has a route of connected edges, a vtype and exactly one rate: ``vehs_per_hour`` (Poisson arrivals
of that mean) or ``probability_per_s``; optional ``depart_lane`` (default ``best``) and
``depart_speed`` (default ``max``), SUMO's own values. A vtype's ``max_speed_mps`` (SUMO's ``maxSpeed``)
defaults to the host's top speed, so no background vehicle leaves the observation box unless the file
widens it (the env derives the box from these). Errors name the file and the field.
"""

from __future__ import annotations

from typing import Any

from hmp.sumo.background_traffic import CAR_FOLLOW_MODELS, NO_BACKGROUND, BackgroundSpec, Flow, VType

DEFAULT_DENSITY = "none"  # the paper's scenario: no background traffic
_VTYPE_NUMBERS = {"accel_mps2": (0.01, None), "decel_mps2": (0.01, None), "sigma": (0.0, 1.0),
                  "tau_s": (0.01, None), "min_gap_m": (0.0, None), "speed_factor": (0.01, None),
                  "speed_dev": (0.0, None), "max_speed_mps": (0.01, None)}


def parse_background(r, raw: Any) -> dict[str, BackgroundSpec]:
    """Densities by name from the ``background`` section (``r``: the scenario file's reader); ``none``
    is always among them. ``raw`` None (no section): only ``none``."""
    if raw is None:
        return {DEFAULT_DENSITY: NO_BACKGROUND}
    top = r.mapping(raw, "background", {"densities"}, {"warmup_s", "spawn_clearance_m", "vtypes"})
    warmup = r.number(top.get("warmup_s", 40.0), "background.warmup_s", 0.0)
    clearance = r.number(top.get("spawn_clearance_m", 30.0), "background.spawn_clearance_m", 0.0)
    vtypes_raw = top.get("vtypes") or {}
    if not isinstance(vtypes_raw, dict):
        raise r.fail("background.vtypes", "expected a mapping of vtype name -> settings")
    vtypes = {str(k): _vtype(r, str(k), v) for k, v in vtypes_raw.items()}
    dens_raw = top["densities"]
    if not isinstance(dens_raw, dict):
        raise r.fail("background.densities", "expected a mapping of density name -> list of flows")
    out = {DEFAULT_DENSITY: NO_BACKGROUND}
    for name, flows_raw in dens_raw.items():
        f = f"background.densities.{name}"
        if flows_raw is None:
            flows_raw = []
        if not isinstance(flows_raw, list):
            raise r.fail(f, "expected a list of flows")
        if str(name) == DEFAULT_DENSITY and flows_raw:
            raise r.fail(f, "`none` is the scenario without background traffic; it takes no flows")
        flows = tuple(_flow(r, f"{f}[{i}]", fl, vtypes) for i, fl in enumerate(flows_raw))
        used = {fl.vtype for fl in flows}
        out[str(name)] = BackgroundSpec(str(name), tuple(v for k, v in vtypes.items() if k in used), flows, warmup,
                                        clearance) if flows else BackgroundSpec(str(name))
    return out


def _vtype(r, name: str, raw: Any) -> VType:
    f = f"background.vtypes.{name}"
    m = r.mapping(raw if raw is not None else {}, f, set(), {"car_follow_model", *_VTYPE_NUMBERS})
    model = m.get("car_follow_model", "Krauss")
    if model not in CAR_FOLLOW_MODELS:
        raise r.fail(f"{f}.car_follow_model", f"{model!r}: choose one of {list(CAR_FOLLOW_MODELS)}")
    nums = {k: r.number(m[k], f"{f}.{k}", *_VTYPE_NUMBERS[k]) for k in _VTYPE_NUMBERS if k in m}
    return VType(id=name, car_follow_model=model, **nums)


def _flow(r, f: str, raw: Any, vtypes: dict[str, VType]) -> Flow:
    m = r.mapping(raw, f, {"route", "vtype"}, {"vehs_per_hour", "probability_per_s", "depart_lane", "depart_speed"})
    route = m["route"]
    if not isinstance(route, list) or not route or not all(isinstance(e, str) for e in route):
        raise r.fail(f"{f}.route", f"expected a non-empty list of edge ids, got {route!r}")
    if m["vtype"] not in vtypes:
        raise r.fail(f"{f}.vtype", f"unknown vtype {m['vtype']!r}; background.vtypes has {sorted(vtypes)}")
    rates = [k for k in ("vehs_per_hour", "probability_per_s") if k in m]
    if len(rates) != 1:
        raise r.fail(f, "give exactly one rate: vehs_per_hour or probability_per_s")
    hi = 1.0 if rates[0] == "probability_per_s" else None
    rate = r.number(m[rates[0]], f"{f}.{rates[0]}", 0.0, hi)
    extra = {}
    for k in ("depart_lane", "depart_speed"):
        if k in m:
            if not isinstance(m[k], (str, int, float)) or isinstance(m[k], bool):
                raise r.fail(f"{f}.{k}", f"expected a SUMO value (e.g. best, max, 0), got {m[k]!r}")
            extra[k] = str(m[k])
    return Flow(route=tuple(route), vtype=str(m["vtype"]), **{rates[0]: rate}, **extra)


def background_edge_fields(densities: dict[str, BackgroundSpec]) -> list[tuple[str, tuple[str, ...]]]:
    """Every (field, route) of the densities' flows, for checking against the network."""
    return [(f"background.densities.{name}[{i}].route", fl.route)
            for name, spec in densities.items() for i, fl in enumerate(spec.flows)]


__all__ = ["DEFAULT_DENSITY", "background_edge_fields", "parse_background"]
