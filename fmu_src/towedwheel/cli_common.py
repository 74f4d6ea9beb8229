"""Argument helpers shared by the CLI commands (help texts from the parameter metadata)."""

from __future__ import annotations

import argparse

from .params import (DimensionlessParams, TowedWheelParams, apply_overrides, describe_fields,
                     load_params, to_dimensionless)

__all__ = ["add_params_args", "add_dimensionless_args", "params_from_args",
           "point_from_args", "fields_help"]


def fields_help(cls) -> str:
    return "; ".join(f"{d['name']} [{d['unit']}] {d['range']}" for d in describe_fields(cls))


def add_params_args(p: argparse.ArgumentParser, required: bool = False) -> None:
    p.add_argument("--params", metavar="FILE", required=required,
                   help="parameter file (TOML, SI units), e.g. "
                        "scenarios/params/table1_point_M.toml")
    p.add_argument("--set", metavar="NAME=VALUE", action="append", default=[],
                   help="override a parameter in SI units (repeatable). Parameters: "
                        + fields_help(TowedWheelParams))


def add_dimensionless_args(p: argparse.ArgumentParser) -> None:
    for d in describe_fields(DimensionlessParams):
        p.add_argument(f"--{d['name']}", type=float, default=None,
                       help=f"{d['description']}, range {d['range']} "
                            f"(default {d['default']:g}, point M)")


def params_from_args(args) -> TowedWheelParams:
    base = load_params(args.params) if args.params else TowedWheelParams()
    return apply_overrides(base, args.set) if args.set else base


def point_from_args(args) -> tuple[DimensionlessParams, TowedWheelParams | None]:
    """The dimensionless point, and the dimensional one when --params/--set was given."""
    given = {d["name"]: getattr(args, d["name"]) for d in describe_fields(DimensionlessParams)
             if getattr(args, d["name"], None) is not None}
    if getattr(args, "params", None) or getattr(args, "set", None):
        if given:
            from .params import ParameterError
            raise ParameterError(
                "give either --params/--set (dimensional) or --V/--L/--Sigma/--zeta/--B "
                "(dimensionless), not both")
        p = params_from_args(args)
        return to_dimensionless(p), p
    from .params import params_from_mapping
    return params_from_mapping(given, DimensionlessParams, source="the command line",
                               require_units=False), None
