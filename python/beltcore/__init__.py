"""beltcore: timing belt drive dynamics and noise.

Describe a drive in TOML (or take a built-in layout), check its layout, simulate it,
predict the sound power its spans radiate and write the HTML report.

    import beltcore
    config = beltcore.load_config("paper-layout-3")
    report = beltcore.check_layout(config)
    print(report["meshing_frequency_hz"], [s["tension_n"] for s in report["spans"]])
    run = beltcore.run(config, field_plane=True)    # layout, simulation, summary, sound
    print(run.sound.total_linear_db, run.summary["peak_tooth_load_n"])
    beltcore.write_report(run, "report.html", beltcore.advise(run))

This module is the package's face: it hands on names from the modules below it, and no
module of the package imports it (docs/architecture.md).
"""

from typing import TYPE_CHECKING, Any

from beltcore._core import build_info
from beltcore.config import builtin_layouts, load_config, parse_config, resolve_spec
from beltcore.errors import ConfigError
from beltcore.layout import check_layout, format_report
from beltcore.simulation import load_result, simulate, summarize
from beltcore.version import __version__

if TYPE_CHECKING:
    from beltcore import acoustics
    from beltcore.advice import advise
    from beltcore.belt_radiation import sound_power
    from beltcore.pipeline import Run, run, run_of_result
    from beltcore.report import write_report

# Imported on first use: they pull in scipy.signal and matplotlib, seconds of start-up
# that every command would otherwise pay (and a Ctrl-C in them would be a traceback).
_LAZY = {
    "acoustics": ("beltcore.acoustics", None),
    "advise": ("beltcore.advice", "advise"),
    "Run": ("beltcore.pipeline", "Run"),
    "run": ("beltcore.pipeline", "run"),
    "run_of_result": ("beltcore.pipeline", "run_of_result"),
    "sound_power": ("beltcore.belt_radiation", "sound_power"),
    "write_report": ("beltcore.report", "write_report"),
}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'beltcore' has no attribute {name!r}")
    import importlib

    module_name, attribute = _LAZY[name]
    module = importlib.import_module(module_name)
    value = module if attribute is None else getattr(module, attribute)
    globals()[name] = value
    return value


__all__ = [
    "ConfigError",
    "Run",
    "__version__",
    "acoustics",
    "advise",
    "build_info",
    "builtin_layouts",
    "check_layout",
    "format_report",
    "load_config",
    "load_result",
    "parse_config",
    "resolve_spec",
    "run",
    "run_of_result",
    "simulate",
    "sound_power",
    "summarize",
    "write_report",
]
