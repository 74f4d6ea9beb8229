"""CLI: ``towedwheel params export FILE|NAME --format json|ssv --out DIR``: a parameter
file (TOML, SI) or a bundled set by its name as start values for an FMU importer,
written to DIR/STEM.json or DIR/STEM.ssv (STEM: ``--name``, else the file's stem);
``towedwheel params list``: the bundled sets, with their title and source.

- ``json``: {FMU variable name: value}, e.g. for fmpy's ``simulate_fmu(start_values=...)``;
- ``ssv``: an SSP 1.0 parameter-values file (one ``ssv:ParameterSet``), for SSP tools
  (the same writer as the SSP archive's parameter bindings, ``towedwheel.ssv``).

``--fmu TowedWheel`` (default; also TowedWheelNative, the same variables) maps the
towing speed v to the start value of the input v_hitch_x (``params.fmu_start_values``);
``--fmu TyreModels`` gives the tyre FMU's parameters (v its nominal rolling speed).
"""

from __future__ import annotations

import json
from argparse import Namespace
from pathlib import Path
from typing import Any

from . import resources
from .cli_common import OutputFolder, ParamsFile
from .params import ParameterError, fmu_start_values, load_params, params_meta

__all__ = ["register", "export_values"]

FMUS = ("TowedWheel", "TowedWheelNative", "TyreModels")

#: the longest --name, in bytes (UTF-8): the file name STEM.json within 255 bytes
MAX_NAME_BYTES = 200


def export_values(path: str | Path, fmu: str = "TowedWheel",
                  psidot0: float | None = None) -> dict[str, float]:
    """The start values of ``fmu`` from the parameter file ``path``."""
    if fmu == "TyreModels":
        from .tyres.fmu_adapter import TYRE_WHEEL_FIELDS
        if psidot0 is not None:
            raise ParameterError("--psidot0 is a start value of the towed-wheel FMUs; the "
                                 "TyreModels FMU has no caster")
        p = load_params(path)
        return {name: float(getattr(p, name)) for name in TYRE_WHEEL_FIELDS}
    if fmu not in FMUS:
        raise ParameterError(f"--fmu '{fmu}' is not valid: one of {', '.join(FMUS)}")
    return fmu_start_values(path, psidot0=psidot0)


def register(sub: Any) -> None:
    p = sub.add_parser("params", help="parameter files: the bundled sets (list), start "
                       "values for FMU importers (export)",
                       description="Parameter files (TOML, SI units): the bundled sets, "
                                   "and any set as FMU start values.")
    psub = p.add_subparsers(dest="params_command", metavar="CMD")
    psub.required = True
    ls = psub.add_parser("list", help="the bundled parameter sets (their names work "
                         "wherever a parameter file does: --params NAME)",
                         description="List the parameter sets shipped with the package: "
                                     "name, title and source; the name stands for the "
                                     "file in every --params and in 'params export'.")
    ls.set_defaults(func=cmd_list)
    e = psub.add_parser("export", help="write a parameter file as FMU start values (JSON) "
                        "or SSP parameter values (.ssv)",
                        description="Write the start values of an FMU from a parameter "
                                    "file: JSON ({variable: value}) or an SSP 1.0 .ssv file.")
    e.add_argument("file", metavar="FILE|NAME", action=ParamsFile,
                   help="parameter file (TOML, SI units) or a bundled set by its name, e.g. "
                        "table2_rig ('towedwheel params list')")
    e.add_argument("--format", choices=("json", "ssv"), required=True,
                   help="json: {FMU variable: value} (fmpy start_values); ssv: an SSP 1.0 "
                        "parameter set")
    e.add_argument("--out", required=True, metavar="DIR", action=OutputFolder,
                   help="output folder: writes DIR/STEM.json or DIR/STEM.ssv (STEM: --name, "
                        "else the parameter file's stem)")
    e.add_argument("--fmu", choices=FMUS, default="TowedWheel",
                   help="the FMU whose variables to write (default TowedWheel; "
                        "TowedWheelNative has the same variables)")
    e.add_argument("--psidot0", type=float, default=None, metavar="RAD_S",
                   help="also write the initial caster rate (the FMUs' default is -2 rad/s, "
                        "the kick of Fig. 5; 0 starts from rest)")
    e.add_argument("--name", default=None,
                   help="the STEM of the file written, and the name of the "
                        "ssv:ParameterSet (default: the parameter file's stem)")
    e.set_defaults(func=cmd_export)


def cmd_list(args: Namespace) -> int:
    sets = resources.bundled_params()
    width = max(len(name) for name in sets)
    for name, path in sets.items():
        meta = params_meta(path)
        print(f"{name:{width}s}  {meta.get('title', '')}")
        if meta.get("source"):
            print(f"{'':{width}s}  source: {meta['source']}")
    print(f"({len(sets)} sets in {resources.params_dir()}; give one as --params NAME)")
    return 0


def cmd_export(args: Namespace) -> int:
    stem = Path(args.file).stem if args.name is None else args.name
    # a file's stem: not empty ('' once fell back to the file's stem silently), no folder,
    # printable, short enough for the file system's 255 bytes (300 characters were an
    # OSError traceback)
    if (not stem or Path(stem).name != stem or stem in (".", "..")
            or not stem.isprintable() or len(stem.encode()) > MAX_NAME_BYTES):
        raise ParameterError(f"--name {args.name!r} is not valid: a file's stem, without "
                             f"a folder, printable, 1 to {MAX_NAME_BYTES} bytes")
    values = export_values(args.file, args.fmu, args.psidot0)
    out = resources.output_file(Path(args.out) / f"{stem}.{args.format}", "--out")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    if args.format == "json":
        out.write_text(json.dumps(values, indent=1) + "\n")
    else:
        from .ssv import write_ssv
        write_ssv(out, values, stem)
    print(f"wrote {len(values)} start values of {args.fmu} to {out}")
    return 0
