"""`beltcore init`: a commented starter configuration a new user edits into their drive.

The starter is a complete, valid drive (a test loads, checks and simulates it): a 22-tooth
crank driving a 48-tooth cam over a 116-tooth belt, with a plain idler on the belt back
that sets the preload on a slide. Its simulation settings are short (half a revolution
settled, half recorded at 400 r/min), so the first run takes seconds; the comments say
what to raise for a real study.
"""

from __future__ import annotations

from pathlib import Path

from beltcore.errors import ConfigError
from beltcore.files import check_output_folder, write_text_atomically

STARTER_TOML = """\
# A beltcore drive: edit the numbers, then
#   beltcore check {name}        # layout: belt path, span tensions and modes
#   beltcore run {name} -o out   # simulate; add --report for report.html
# Every key carries its unit in its name (mm, n, rpm, hz, nm). The full list of keys
# with their defaults: docs/config-reference.md.

[belt]
teeth = 116                    # belt length = teeth x pitch
pitch_mm = 9.525               # the paper's belt (Table 1)
width_mm = 25.0
# mass_per_length_kg_per_m = 0.12
# cord_stiffness_n = 4.0e5       # EA, N per unit strain
# bending_stiffness_nmm_per_deg = 17.3

# Pulleys in the order the belt runs over them (counter-clockwise over the tooth side).
[[pulley]]
name = "crank"
teeth = 22                     # toothed: pitch diameter = teeth x pitch / pi
center_mm = [0.0, 0.0]
drive = {{ speed_rpm = 400.0 }}  # exactly one pulley is driven at a set speed

[[pulley]]
name = "cam"
teeth = 48
center_mm = [0.0, 380.0]
load = {{ torque_nm = 5.0 }}     # mean load torque on this shaft

[[pulley]]
name = "idler"
diameter_mm = 60.0             # plain pulley, runs on the belt back
center_mm = [-46.0, 190.0]
slide_direction = [-1.0, 0.0]  # it moves along x to set the preload
slide_travel_mm = 40.0

# At 250 N the span cam -> idler rings at the meshing frequency (beltcore check warns);
# the report's design advice gives the preload that moves it away.
[preload]
tension_n = 250.0              # static installation tension
adjust = "idler"               # the pulley moved to reach it

[simulation]
settle_revolutions = 0.5       # crank revolutions discarded (raise to 2 for a study)
record_revolutions = 0.5       # crank revolutions recorded (2 for a study)
sample_rate_hz = 20000.0

[acoustics]
meshing_harmonics = 1          # analyse the meshing frequency (and harmonics up to this)
# rigid_plane = true           # a steel plate beneath the drive
"""


def starter_toml(name: str) -> str:
    """The starter configuration's text; ``name`` appears in its usage comments."""
    return STARTER_TOML.format(name=name)


def write_starter(path: str | Path, *, force: bool = False) -> Path:
    """Writes the starter configuration to ``path`` (a .toml name, its folder existing).
    Raises ConfigError if the file exists (unless force) or the name is not .toml."""
    path = Path(path)
    if path.suffix != ".toml":
        raise ConfigError(str(path), "init", "the file name must end in .toml")
    if path.is_dir():
        raise ConfigError(str(path), "init", "is a folder, not a file name")
    if path.exists() and not force:
        raise ConfigError(str(path), "init", "the file exists; pass --force to overwrite it")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ConfigError(str(path), "init", "its folder does not exist")
    check_output_folder(folder, str(path), "init")
    write_text_atomically(path, starter_toml(path.name))
    return path
