"""beltcore: timing belt drive dynamics and noise.

Describe a drive in TOML (or take a built-in layout), check its layout, simulate it,
predict the sound power its spans radiate and write the HTML report.

    import beltcore
    config = beltcore.load_config("paper-layout-3")
    report = beltcore.check_layout(config)
    print(report["meshing_frequency_hz"], [s["tension_n"] for s in report["spans"]])
    result = beltcore.simulate(config)
    power = beltcore.sound_power(result)
    beltcore.write_report(result, "report.html", config=config, sound=power)
"""

from typing import TYPE_CHECKING, Any

from beltcore._core import build_info
from beltcore.config import builtin_layouts, load_config, parse_config, resolve_spec
from beltcore.errors import ConfigError
from beltcore.layout import check_layout, format_report
from beltcore.simulation import load_result, simulate, summarize

if TYPE_CHECKING:
    from beltcore import acoustics
    from beltcore.belt_radiation import sound_power
    from beltcore.report import write_report

# Imported on first use: they pull in scipy.signal and matplotlib, seconds of start-up
# that every command would otherwise pay (and a Ctrl-C in them would be a traceback).
_LAZY = {
    "acoustics": ("beltcore.acoustics", None),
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


__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "__version__",
    "acoustics",
    "build_info",
    "builtin_layouts",
    "check_layout",
    "format_report",
    "load_config",
    "load_result",
    "parse_config",
    "resolve_spec",
    "simulate",
    "sound_power",
    "summarize",
    "write_report",
]
