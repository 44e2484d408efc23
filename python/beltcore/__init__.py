"""beltcore: timing belt drive dynamics and noise.

Describe a drive in TOML (or take a built-in layout), check its layout, and, as the
engine grows, simulate it and predict the sound power its spans radiate.

    import beltcore
    config = beltcore.load_config("paper-layout-3")
    report = beltcore.check_layout(config)
    print(report["meshing_frequency_hz"], [s["tension_n"] for s in report["spans"]])
"""

from beltcore import acoustics
from beltcore._core import build_info
from beltcore.config import builtin_layouts, load_config, parse_config, resolve_spec
from beltcore.errors import ConfigError
from beltcore.layout import check_layout, format_report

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
    "parse_config",
    "resolve_spec",
]
