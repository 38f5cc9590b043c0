"""``crawlergrip export``: write a design as a model another tool can open.

``crawlergrip export --design paper|FILE --format mjcf --out hand.xml [--object SPEC]``
writes the planar MuJoCo model the second engine simulates (:func:`planar_sim.mujoco_world.mjcf`):
the palm on a vertical slide, the two fingers with their joint ranges and parallel-link
stoppers, the crawler belt on its slide joint, the ground, and the object when one is given,
with every contact pair and its friction. It adds a motor on each finger joint, on the belt
and on the palm (``ctrl`` in N m and N), so the model moves in MuJoCo's viewer
(``python -m mujoco.viewer --mjcf hand.xml``) or in a user's own scene; the tendon's coupling
(eq. 1, the slider and the springs) is not in the file: crawlergrip computes those torques
every step (:mod:`tendon_model`). The file is written atomically, and when the ``mujoco``
package is installed it is loaded back with ``mujoco.MjModel.from_xml_path`` first.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from analysis.cli import add_design_argument, describe

__all__ = ["register", "run", "FORMATS"]

#: Formats ``--format`` takes, with the suffix each file must have.
FORMATS = {"mjcf": ".xml"}

_ACTUATORS = """<actuator>
<motor name="MP1" joint="MP1" gear="1"/>
<motor name="IP1" joint="IP1" gear="1"/>
<motor name="MP2" joint="MP2" gear="1"/>
<motor name="IP2" joint="IP2" gear="1"/>
{belt}<motor name="palm_z" joint="palm_z" gear="1"/>
</actuator>
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``export`` subcommand."""
    p = sub.add_parser(
        "export", help="write the design as a MuJoCo (MJCF) model", description=describe(__doc__)
    )
    add_design_argument(p)
    p.add_argument("--format", default="mjcf", metavar="{mjcf}", help="file format (default mjcf)")
    p.add_argument("--out", required=True, metavar="FILE", help="the file to write (.xml for mjcf)")
    p.add_argument(
        "--object",
        dest="obj",
        default=None,
        help="also place this object under the hand (box:WxT, cyl:D, poly:..., mm); default none",
    )
    p.set_defaults(func=run)


def mjcf_text(design, obj=None) -> str:
    """The exported MJCF: :func:`planar_sim.mujoco_world.mjcf` with motors on the joints.

    Parameters
    ----------
    design : GripperDesign
    obj : ObjectSpec or None

    Returns
    -------
    str
    """
    from planar_sim.mujoco_world import mjcf

    text = mjcf(design, obj)
    belt = '<motor name="belt" joint="belt" gear="1"/>\n' if 'joint name="belt"' in text else ""
    note = (
        "<!-- crawlergrip export: the planar hand of this design (SI units, the x-z plane). The tendon's "
        "coupling (eq. 1, slider, springs) is not modelled here: drive the motors with those torques. -->\n"
    )
    return note + text.replace("</mujoco>", _ACTUATORS.format(belt=belt) + "</mujoco>")


def run(args: argparse.Namespace) -> int:
    """Write the model; exit 0, or 2 with one line for a bad format, path, design or object."""
    from analysis.cli._output import check_output_file
    from planar_sim.objects import check_fits
    from tendon_model.design import named_design
    from tendon_model.errors import ArgumentError, UnknownKeyError
    from tendon_model.io import atomic_write_text

    fmt = str(args.format).strip().lower()
    if fmt not in FORMATS:
        raise UnknownKeyError("export format", args.format, list(FORMATS))
    out = Path(args.out)
    if out.suffix.lower() != FORMATS[fmt]:
        raise ArgumentError("--out", args.out, f"suffix {FORMATS[fmt]} for --format {fmt}")
    check_output_file(out, "--out")
    design = named_design(args.design)
    obj = check_fits(design, args.obj) if args.obj else None
    text = mjcf_text(design, obj)
    import importlib.util

    if importlib.util.find_spec("mujoco") is not None:
        import mujoco

        mujoco.MjModel.from_xml_string(text)  # what is written loads
    atomic_write_text(out, text)
    print(f"{fmt} model written to {out}", file=sys.stderr)
    return 0
